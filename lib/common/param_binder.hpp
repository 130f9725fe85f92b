// A declarative parameter spec: each row is a ParamSpec (key, SI unit, range, doc) bound to
// the member of the struct it sets (a model's parameters, an analysis' or the engine's
// options). The job table, the defaults, the validation, `hopstab list` and FromParams all
// come from these rows, so a parameter is declared once: its default is the struct member's
// initializer (read from a default-constructed struct), never a second number in a table.
//
//   static const ParamSpecBinder<SlipParams> s = [] {
//     ParamSpecBinder<SlipParams> b;
//     b.Real(&SlipParams::mass, "mass", "kg", "point mass M").Above(0);
//     ...
//     return b;
//   }();
//
// Keys that do not map one-to-one onto a member (a stiffness given as gamma or k, a length
// given as a fraction of l0) are declared with Derived() and resolved in Derive().
#pragma once

#include <deque>
#include <functional>
#include <string>
#include <type_traits>
#include <vector>

#include "common/params.hpp"

namespace hopstab {

template <class P>
class ParamSpecBinder {
 public:
  using DeriveFn = std::function<void(P&, const ParamSet&, const std::string& file)>;

  // A real-valued parameter stored in `member` (SI units).
  ParamSpec& Real(double P::*member, std::string key, std::string unit, std::string doc) {
    return Add(
        ParamSpec::Real(std::move(key), std::move(unit), std::move(doc)).Default(defaults_.*member),
        [member](P& p, double v) { p.*member = v; });
  }
  // An integer parameter (counts, caps).
  ParamSpec& Count(int P::*member, std::string key, std::string doc) {
    return Add(ParamSpec::Real(std::move(key), "1", std::move(doc))
                   .Default(double(defaults_.*member))
                   .Integer(),
               [member](P& p, double v) { p.*member = int(v); });
  }
  // An enumerated parameter; the member holds the index of the chosen word.
  ParamSpec& Choice(int P::*member, std::string key, std::vector<std::string> words,
                    std::string doc) {
    return Add(ParamSpec::Real(std::move(key), "", std::move(doc))
                   .Default(double(defaults_.*member))
                   .Choices(std::move(words)),
               [member](P& p, double v) { p.*member = int(v); });
  }
  // An enumerated parameter stored as an enum whose values are the words' indices.
  template <class E, class = std::enable_if_t<std::is_enum_v<E>>>
  ParamSpec& Choice(E P::*member, std::string key, std::vector<std::string> words,
                    std::string doc) {
    return Add(ParamSpec::Real(std::move(key), "", std::move(doc))
                   .Default(double(int(defaults_.*member)))
                   .Choices(std::move(words)),
               [member](P& p, double v) { p.*member = E(int(v)); });
  }
  // A two-word choice stored as a bool: words[1] means true.
  ParamSpec& Choice(bool P::*member, std::string key, std::vector<std::string> words,
                    std::string doc) {
    return Add(ParamSpec::Real(std::move(key), "", std::move(doc))
                   .Default(defaults_.*member ? 1.0 : 0.0)
                   .Choices(std::move(words)),
               [member](P& p, double v) { p.*member = v != 0.0; });
  }
  // A 0 / 1 switch stored as a bool.
  ParamSpec& Flag(bool P::*member, std::string key, std::string doc) {
    return Add(ParamSpec::Real(std::move(key), "1", std::move(doc))
                   .Default(defaults_.*member ? 1.0 : 0.0)
                   .AtLeast(0)
                   .AtMost(1)
                   .Integer(),
               [member](P& p, double v) { p.*member = v != 0.0; });
  }
  // A key read by Derive() (no member of its own); its default is given here.
  ParamSpec& Derived(std::string key, std::string unit, std::string doc) {
    return Add(ParamSpec::Real(std::move(key), std::move(unit), std::move(doc)), nullptr);
  }
  // Resolves derived members and cross-checks (throw ConfigError(file, "model.KEY", ...)).
  void Derive(DeriveFn f) { derive_.push_back(std::move(f)); }

  ParamTable Table() const {
    ParamTable t;
    for (const Row& r : rows_) t.push_back(r.spec);
    return t;
  }
  // The struct for resolved values (every key of Table() present).
  P Make(const ParamSet& values, const std::string& file) const {
    P p = defaults_;
    for (const Row& r : rows_)
      if (r.set) r.set(p, values.Get(r.spec.key));
    for (const DeriveFn& f : derive_) f(p, values, file);
    return p;
  }

 private:
  struct Row {
    ParamSpec spec;
    std::function<void(P&, double)> set;
  };
  ParamSpec& Add(ParamSpec spec, std::function<void(P&, double)> set) {
    rows_.push_back({std::move(spec), std::move(set)});
    return rows_.back().spec;  // a deque keeps references valid as it grows
  }

  P defaults_{};
  std::deque<Row> rows_;
  std::vector<DeriveFn> derive_;
};

}  // namespace hopstab
