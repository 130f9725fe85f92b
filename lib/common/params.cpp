#include "common/params.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "common/errors.hpp"

namespace hopstab {
namespace {
std::string Num(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  std::ostringstream s;
  s.precision(12);
  s << v;
  return s.str();
}
}  // namespace

std::string ParamSpec::RangeText() const {
  if (!choices.empty()) {
    std::string s = "one of {";
    for (size_t i = 0; i < choices.size(); ++i) s += (i ? ", " : "") + choices[i];
    return s + "}";
  }
  if (text) return "text";
  std::string s = (min_inclusive && std::isfinite(min)) ? "[" : "(";
  s += Num(min) + ", " + Num(max);
  s += (max_inclusive && (std::isfinite(max) || inf_allowed)) ? "]" : ")";
  if (integer) s += " integer";
  if (!unit_from.empty()) return s + " (unit of " + unit_from + ")";
  if (!unit.empty() && unit != "1") s += " " + unit;
  return s;
}

std::string ParamSpec::Check(double v) const {
  const bool inf_ok = inf_allowed && std::isinf(v) && v > 0;
  if (!std::isfinite(v) && !inf_ok)
    return "must be a finite number" +
           std::string(std::isinf(v) && v > 0 && std::isinf(max)
                           ? " (inf is not a value of this key)"
                           : "") +
           ", got " + Num(v);
  if (!choices.empty()) {
    if (v < 0 || v >= double(choices.size()) || v != std::floor(v)) return "must be " + RangeText();
    return {};
  }
  if (integer && v != std::floor(v)) return "must be an integer, got " + Num(v);
  bool lo_ok = min_inclusive ? v >= min : v > min;
  bool hi_ok = max_inclusive ? v <= max : v < max;
  if (!lo_ok || !hi_ok) return "must be in " + RangeText() + ", got " + Num(v);
  return {};
}

std::string ParamSpec::DefaultText() const {
  if (text) return default_text.empty() ? "none" : default_text;
  if (!choices.empty()) {
    const auto i = size_t(std::isfinite(default_value) ? default_value : 0.0);
    return i < choices.size() ? choices[i] : choices[0];
  }
  if (std::isnan(default_value)) return alternative.empty() ? "required" : "or " + alternative;
  std::ostringstream s;
  s << default_value;
  return s.str();
}

const ParamSpec* FindParam(const ParamTable& table, const std::string& key) {
  for (const ParamSpec& p : table)
    if (p.key == key) return &p;
  return nullptr;
}

ParamSet ParamSet::Resolve(const ParamTable& table, const std::map<std::string, double>& given,
                           const std::string& file, const std::string& section) {
  ParamSet out;
  const std::string prefix = section.empty() ? "" : section + ".";
  for (const auto& [key, v] : given) {
    const ParamSpec* p = FindParam(table, key);
    if (!p) {
      std::string allowed;
      for (const ParamSpec& q : table) allowed += (allowed.empty() ? "" : ", ") + q.key;
      throw ConfigError(file, prefix + key, "unknown key; allowed keys: " + allowed);
    }
    std::string why = p->Check(v);
    if (!why.empty()) throw ConfigError(file, prefix + key, why);
    out.Set(key, v);
  }
  for (const ParamSpec& p : table) {
    if (out.Has(p.key)) continue;
    if (p.default_value == p.default_value) {
      out.values_[p.key] = p.default_value;
    } else if (!p.choices.empty()) {
      out.values_[p.key] = 0;
    } else if (!p.alternative.empty()) {
      out.values_[p.key] = std::numeric_limits<double>::quiet_NaN();
      if (!given.count(p.alternative))
        throw ConfigError(
            file, prefix + p.key,
            "missing: give one of " + prefix + p.key + " or " + prefix + p.alternative);
    } else {
      throw ConfigError(file, prefix + p.key, "missing required key (" + p.doc + ")");
    }
  }
  for (const ParamSpec& p : table)
    if (!p.alternative.empty() && given.count(p.key) && given.count(p.alternative) &&
        p.key < p.alternative)
      throw ConfigError(file, prefix + p.key,
                        "give only one of " + prefix + p.key + " and " + prefix + p.alternative);
  return out;
}

double ParamSet::Get(const std::string& key) const {
  auto it = values_.find(key);
  if (it == values_.end()) throw std::out_of_range("parameter not declared: " + key);
  return it->second;
}

}  // namespace hopstab
