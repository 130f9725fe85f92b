#include "common/units.hpp"

#include <cmath>
#include <cstdlib>
#include <utility>

namespace hopstab {
namespace {
constexpr double kPi = 3.14159265358979323846;
const std::pair<const char*, double> kUnits[] = {
    {"", 1.0},        {"1", 1.0},         {"rad", 1.0},      {"deg", kPi / 180.0},
    {"m", 1.0},       {"cm", 0.01},       {"mm", 0.001},     {"s", 1.0},
    {"ms", 1e-3},     {"kg", 1.0},        {"g", 1e-3},       {"N", 1.0},
    {"N/m", 1.0},     {"kN/m", 1e3},      {"m/s", 1.0},      {"rad/s", 1.0},
    {"deg/s", kPi / 180.0}, {"kg*m^2", 1.0}, {"Hz", 1.0},    {"%", 0.01},
};
}  // namespace

std::string Trim(const std::string& s) {
  size_t a = s.find_first_not_of(" \t\r\n");
  if (a == std::string::npos) return {};
  size_t b = s.find_last_not_of(" \t\r\n");
  return s.substr(a, b - a + 1);
}

std::optional<double> UnitFactor(const std::string& unit) {
  for (const auto& [name, f] : kUnits)
    if (unit == name) return f;
  return std::nullopt;
}

std::string KnownUnits() {
  std::string s;
  for (const auto& [name, f] : kUnits) {
    (void)f;
    if (*name) s += (s.empty() ? "" : ", ") + std::string(name);
  }
  return s;
}

std::optional<Quantity> ParseQuantity(const std::string& text, std::string* error) {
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
  if (!std::isfinite(v)) {
    if (error) *error = "'" + t + "' is not a finite number";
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
