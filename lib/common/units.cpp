#include "common/units.hpp"

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <utility>

namespace hopstab {
namespace {
constexpr double kPi = 3.14159265358979323846;

// A named unit: SI factor and dimension as (kg, m, s, rad) exponents.
struct Named {
  const char* name;
  double factor;
  int kg, m, s, rad;
};
const Named kNamed[] = {
    {"kg", 1.0, 1, 0, 0, 0},   {"g", 1e-3, 1, 0, 0, 0},  {"m", 1.0, 0, 1, 0, 0},
    {"cm", 1e-2, 0, 1, 0, 0},  {"mm", 1e-3, 0, 1, 0, 0}, {"km", 1e3, 0, 1, 0, 0},
    {"s", 1.0, 0, 0, 1, 0},    {"ms", 1e-3, 0, 0, 1, 0}, {"min", 60.0, 0, 0, 1, 0},
    {"h", 3600.0, 0, 0, 1, 0}, {"rad", 1.0, 0, 0, 0, 1}, {"deg", kPi / 180.0, 0, 0, 0, 1},
    {"N", 1.0, 1, 1, -2, 0},   {"kN", 1e3, 1, 1, -2, 0}, {"J", 1.0, 1, 2, -2, 0},
    {"W", 1.0, 1, 2, -3, 0},   {"Hz", 1.0, 0, 0, -1, 0}, {"1", 1.0, 0, 0, 0, 0},
    {"%", 1e-2, 0, 0, 0, 0},
};

// Units offered in messages, per dimension (a unit is listed when its dimension matches).
const char* const kCatalogue[] = {"1",    "%",    "kg",    "g",     "m",   "cm",    "mm",
                                  "km",   "s",    "ms",    "min",   "rad", "deg",   "m/s",
                                  "cm/s", "km/h", "rad/s", "deg/s", "Hz",  "m/s^2", "N",
                                  "kN",   "N/m",  "kN/m",  "N s/m", "J",   "W",     "kg m^2"};

struct Parsed {
  double factor = 1.0;
  Dimension dim;
};

void Accumulate(Parsed& into, const Parsed& u, int twice_power) {
  into.factor *= std::pow(u.factor, twice_power / 2.0);
  for (int b = 0; b < Dimension::kCount; ++b) into.dim.twice[b] += u.dim.twice[b] * twice_power / 2;
}

std::optional<Parsed> ParseUnit(const std::string& text, int depth);

// One factor: NAME, NAME^INT or sqrt(UNIT).
std::optional<Parsed> ParseFactor(const std::string& f, int depth) {
  if (f.rfind("sqrt(", 0) == 0 && f.size() > 6 && f.back() == ')') {
    auto inner = ParseUnit(f.substr(5, f.size() - 6), depth + 1);
    if (!inner) return std::nullopt;
    Parsed out;
    out.factor = std::sqrt(inner->factor);
    for (int b = 0; b < Dimension::kCount; ++b) {
      if (inner->dim.twice[b] % 2) return std::nullopt;  // a fourth root: not a unit we use
      out.dim.twice[b] = inner->dim.twice[b] / 2;
    }
    return out;
  }
  std::string name = f;
  int power = 1;
  const size_t caret = f.find('^');
  if (caret != std::string::npos) {
    name = f.substr(0, caret);
    const std::string p = f.substr(caret + 1);
    char* end = nullptr;
    const long v = std::strtol(p.c_str(), &end, 10);
    if (p.empty() || *end != '\0' || v < -9 || v > 9 || v == 0) return std::nullopt;
    power = int(v);
  }
  for (const Named& n : kNamed)
    if (name == n.name) {
      Parsed u;
      u.factor = n.factor;
      u.dim.twice = {2 * n.kg, 2 * n.m, 2 * n.s, 2 * n.rad};
      Parsed out;
      Accumulate(out, u, 2 * power);
      return out;
    }
  return std::nullopt;
}

// A product of factors separated by blanks or '*'.
std::optional<Parsed> ParseProduct(const std::string& text, int depth) {
  Parsed out;
  std::string cur;
  int parens = 0, factors = 0;
  auto flush = [&]() -> bool {
    if (cur.empty()) return true;
    auto f = ParseFactor(cur, depth);
    cur.clear();
    if (!f) return false;
    Accumulate(out, *f, 2);
    ++factors;
    return true;
  };
  for (char c : text) {
    if (c == '(') ++parens;
    if (c == ')') --parens;
    if (parens == 0 && (c == ' ' || c == '\t' || c == '*')) {
      if (!flush()) return std::nullopt;
    } else {
      cur += c;
    }
  }
  if (!flush() || factors == 0 || parens != 0) return std::nullopt;
  return out;
}

// PRODUCT [/ PRODUCT]...: everything after a '/' is in the denominator ("N s/m", "m/s^2").
std::optional<Parsed> ParseUnit(const std::string& text, int depth) {
  if (depth > 4) return std::nullopt;
  std::vector<std::string> parts;
  std::string cur;
  int parens = 0;
  for (char c : text) {
    if (c == '(') ++parens;
    if (c == ')') --parens;
    if (c == '/' && parens == 0) {
      parts.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  parts.push_back(cur);
  Parsed out;
  for (size_t i = 0; i < parts.size(); ++i) {
    auto p = ParseProduct(Trim(parts[i]), depth);
    if (!p) return std::nullopt;
    Accumulate(out, *p, i == 0 ? 2 : -2);
  }
  return out;
}

std::optional<Parsed> Parse(const std::string& unit) {
  const std::string u = Trim(unit);
  if (u.empty()) return Parsed{};
  return ParseUnit(u, 0);
}

std::string Power(const char* base, int twice) {
  if (twice == 2) return base;
  std::string s = std::string(base) + "^";
  if (twice % 2) return s + std::to_string(twice) + "/2";
  return s + std::to_string(twice / 2);
}
}  // namespace

std::string Trim(const std::string& s) {
  size_t a = s.find_first_not_of(" \t\r\n");
  if (a == std::string::npos) return {};
  size_t b = s.find_last_not_of(" \t\r\n");
  return s.substr(a, b - a + 1);
}

std::optional<double> UnitFactor(const std::string& unit) {
  auto p = Parse(unit);
  if (!p) return std::nullopt;
  return p->factor;
}

std::optional<Dimension> DimensionOf(const std::string& unit) {
  auto p = Parse(unit);
  if (!p) return std::nullopt;
  return p->dim;
}

std::string DimensionName(const Dimension& d) {
  static const std::pair<const char*, const char*> kNames[] = {
      {"1", "dimensionless"},
      {"kg", "mass"},
      {"m", "length"},
      {"s", "time"},
      {"rad", "angle"},
      {"m/s", "velocity"},
      {"rad/s", "angular velocity"},
      {"m/s^2", "acceleration"},
      {"N", "force"},
      {"N/m", "stiffness"},
      {"N s/m", "damping"},
      {"kg m^2", "moment of inertia"},
      {"J", "energy"},
      {"W", "power"},
      {"Hz", "frequency"},
  };
  for (const auto& [unit, name] : kNames)
    if (*DimensionOf(unit) == d) return name;
  static const char* const kBase[] = {"kg", "m", "s", "rad"};
  std::string s;
  for (int b = 0; b < Dimension::kCount; ++b)
    if (d.twice[b]) s += (s.empty() ? "" : " ") + Power(kBase[b], d.twice[b]);
  return s;
}

std::vector<std::string> UnitsOfDimension(const Dimension& d, const std::string& si_unit) {
  std::vector<std::string> out;
  if (!si_unit.empty()) out.push_back(si_unit);
  for (const char* u : kCatalogue)
    if (*DimensionOf(u) == d && u != si_unit) out.push_back(u);
  return out;
}

std::string UnitMismatch(const std::string& written, const std::string& si_unit) {
  if (Trim(written).empty()) return {};
  const auto w = DimensionOf(written);
  const auto k = DimensionOf(si_unit);
  if (!w) return "unknown unit '" + written + "'; known: " + KnownUnits();
  if (!k || *w == *k) return {};  // a key without a dimension ("" for words) takes anything
  std::string allowed;
  for (const std::string& u : UnitsOfDimension(*k, si_unit))
    allowed += (allowed.empty() ? "" : ", ") + u;
  return "unit '" + written + "' (" + DimensionName(*w) + ") does not fit this key of unit " +
         si_unit + " (" + DimensionName(*k) + "); units allowed: " + allowed +
         " (or a plain number in " + si_unit + ")";
}

std::string KnownUnits() {
  std::string s;
  for (const Named& n : kNamed) s += (s.empty() ? "" : ", ") + std::string(n.name);
  return s + "; products and quotients of them (N s/m, km/h, m/s^2, kg m^2)";
}

std::optional<Quantity> ParseQuantity(const std::string& text, std::string* error, bool allow_inf) {
  std::string t = Trim(text);
  if (t.empty()) {
    if (error) *error = "empty value, expected a number";
    return std::nullopt;
  }
  const char* begin = t.c_str();
  char* end = nullptr;
  double v = std::strtod(begin, &end);
  if (end == begin) {
    if (error) *error = "'" + t + "' is not a number";
    return std::nullopt;
  }
  std::string unit = Trim(std::string(end));
  if (!std::isfinite(v) && !(allow_inf && v > 0 && std::isinf(v))) {
    if (error)
      *error = "'" + t + "' is not a finite number" +
               (std::isinf(v) && v > 0 ? " (this key does not take inf)" : "");
    return std::nullopt;
  }
  auto f = UnitFactor(unit);
  if (!f) {
    if (error) *error = "unknown unit '" + unit + "' in '" + t + "'; known: " + KnownUnits();
    return std::nullopt;
  }
  return Quantity{v * *f, unit, *f};
}

}  // namespace hopstab
