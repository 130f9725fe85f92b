// Parameters declared once in a table (STYLE.md rule 3): key, unit, default, valid range and a
// one-line doc. The table drives job parsing, validation messages, `hopstab list` and the
// attributes written to HDF5.
#pragma once

#include <limits>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace hopstab {

struct ParamSpec {
  std::string key;   // as written in the job file, e.g. "gamma"
  std::string unit;  // SI unit of the stored value ("kg", "rad", "1" for dimensionless)
  // Default value; NaN means required (or, with `alternative`, one of the pair is required).
  double default_value = std::numeric_limits<double>::quiet_NaN();
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_inclusive = true;
  bool max_inclusive = true;
  std::string doc;
  // For enumerated parameters: the allowed words; the stored value is the index.
  std::vector<std::string> choices = {};
  // Integer-valued parameter (counts, seeds, caps).
  bool integer = false;
  // For a required pair (e.g. gamma or k): the other key. Exactly one of the two must be
  // given; the one not given stays NaN.
  std::string alternative = {};
  // +inf is a value of the key ("inf = unlimited"): set by AtMost(inf). Other keys whose
  // range is unbounded above refuse inf (a mass or a length of inf means nothing).
  bool inf_allowed = false;
  // A text key (the [job] name, output, ...): documented by the same tables, not a number.
  bool text = false;
  std::string default_text = {};  // what a text key defaults to, for the reference
  // A value in the unit of a section-state component chosen by another key of the same
  // table (robustness' delta_start is in the unit of the `perturb` component): the name of
  // that choice key. `unit` is then only the stored placeholder; the dimension check uses
  // the chosen component's unit.
  std::string unit_from = {};

  // Named construction, so a row reads as what it says instead of positional booleans:
  //   ParamSpec::Real("l0", "m", "leg rest length").Default(1.0).Above(0)
  static ParamSpec Real(std::string key, std::string unit, std::string doc) {
    ParamSpec p;
    p.key = std::move(key);
    p.unit = std::move(unit);
    p.doc = std::move(doc);
    return p;
  }
  ParamSpec& Default(double v) {
    default_value = v;
    return *this;
  }
  ParamSpec& Above(double lo) {
    min = lo;
    min_inclusive = false;
    return *this;
  }
  ParamSpec& AtLeast(double lo) {
    min = lo;
    min_inclusive = true;
    return *this;
  }
  ParamSpec& Below(double hi) {
    max = hi;
    max_inclusive = false;
    return *this;
  }
  ParamSpec& AtMost(double hi) {
    max = hi;
    max_inclusive = true;
    inf_allowed = hi == std::numeric_limits<double>::infinity();
    return *this;
  }
  // A text key with its default described in words ("the file's stem").
  static ParamSpec Text(std::string key, std::string doc, std::string default_text) {
    ParamSpec p = Real(std::move(key), "", std::move(doc));
    p.text = true;
    p.default_text = std::move(default_text);
    return p;
  }
  ParamSpec& UnitOf(std::string choice_key) {
    unit_from = std::move(choice_key);
    return *this;
  }
  // The unit column of `hopstab list` and the reference.
  std::string UnitText() const { return unit_from.empty() ? unit : "unit of " + unit_from; }
  ParamSpec& Integer() {
    integer = true;
    return *this;
  }
  ParamSpec& Choices(std::vector<std::string> words) {
    choices = std::move(words);
    return *this;
  }
  // Required, or (with `other`) one of a required pair such as gamma / k.
  ParamSpec& Required() {
    default_value = std::numeric_limits<double>::quiet_NaN();
    return *this;
  }
  ParamSpec& OrElse(std::string other) {
    Required();
    alternative = std::move(other);
    return *this;
  }

  bool required() const { return default_value != default_value && choices.empty() && !text; }
  // The default as the reference prints it: the number, the choice word, "required", ...
  std::string DefaultText() const;
  // "(0, inf) kg" style description of the valid range, for messages and `hopstab list`.
  std::string RangeText() const;
  // Empty when `v` is allowed, else what is wrong ("must be > 0, got -1").
  std::string Check(double v) const;
};

using ParamTable = std::vector<ParamSpec>;

// Values for one table: every key resolved (explicit or default), plus which were explicit.
class ParamSet {
 public:
  ParamSet() = default;
  // Fills in defaults; throws ConfigError(file, section.key) for unknown keys, bad values and
  // missing required ones. `given` maps key -> numeric value (already unit-converted).
  static ParamSet Resolve(const ParamTable& table, const std::map<std::string, double>& given,
                          const std::string& file, const std::string& section);

  double Get(const std::string& key) const;  // throws std::out_of_range on an unknown key
  bool Has(const std::string& key) const { return values_.count(key) != 0; }
  bool IsExplicit(const std::string& key) const { return explicit_.count(key) != 0; }
  void Set(const std::string& key, double v) {
    values_[key] = v;
    explicit_.insert(key);
  }
  const std::map<std::string, double>& values() const { return values_; }

 private:
  std::map<std::string, double> values_;
  std::set<std::string> explicit_;
};

const ParamSpec* FindParam(const ParamTable& table, const std::string& key);

}  // namespace hopstab
