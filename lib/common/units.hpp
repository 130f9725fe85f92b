// Numbers with units, as job files write them: "110 deg", "5 cm", "2.5", "1e-8", "3 km/h".
// Values are converted to SI (rad, m, s, kg), and every unit has a physical dimension: the
// SI unit string of a ParamSpec is its dimension carrier (docs/CONTRACTS.md), so a written
// unit is accepted for a key only when DimensionOf(written) == DimensionOf(spec.unit).
//
// A unit is a product of named units with integer powers, optionally divided by more
// ("kg m^2", "kg*m^2", "N s/m", "m/s^2", "N/sqrt(W)"); the named units and their SI factors
// are in units.cpp. The plane angle is its own base dimension (as in Boost.Units), so an
// angle written where a dimensionless ratio is expected (slip's gamma = 20 deg) is refused.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

namespace hopstab {

// Exponents of the base dimensions, doubled so that square roots stay integers.
struct Dimension {
  enum Base { kMass, kLength, kTime, kAngle, kCount };
  std::array<int, kCount> twice{};  // 2 x exponent of kg, m, s, rad
  bool operator==(const Dimension& o) const { return twice == o.twice; }
  bool operator!=(const Dimension& o) const { return !(*this == o); }
  bool dimensionless() const { return *this == Dimension{}; }
};

struct Quantity {
  double si_value;      // converted value
  std::string unit;     // unit as written ("" when none)
  double factor = 1.0;  // si_value = written value * factor
};

// Parses "number [unit]". Returns nullopt when the text is not a number or the unit is
// unknown; `error` then says which. "inf" (with or without a unit) is accepted only with
// `allow_inf` (keys whose range includes +inf, e.g. "inf = unlimited"); NaN never.
std::optional<Quantity> ParseQuantity(const std::string& text, std::string* error,
                                      bool allow_inf = false);
// Multiplier of a unit to SI, or nullopt if unknown ("" -> 1).
std::optional<double> UnitFactor(const std::string& unit);
// The physical dimension of a unit, or nullopt if the unit is unknown ("" and "1" ->
// dimensionless).
std::optional<Dimension> DimensionOf(const std::string& unit);
// "length", "velocity", ... or the SI base form ("kg m^2 s^-3") for messages.
std::string DimensionName(const Dimension& d);
// Units a job file may write for a quantity of dimension `d`, from the catalogue of common
// units, `si_unit` first (e.g. "m, cm, mm, km" for "m"); for messages and `hopstab list`.
std::vector<std::string> UnitsOfDimension(const Dimension& d, const std::string& si_unit);
// Empty when a value written with `written` fits a key whose SI unit is `si_unit` (no unit
// written, or the same dimension); else the message "unit 'deg' (angle) does not fit ...".
std::string UnitMismatch(const std::string& written, const std::string& si_unit);
// "deg, rad, m, cm, mm, s, ms, kg, g, N, kN/m, N/m, 1" for messages.
std::string KnownUnits();

std::string Trim(const std::string& s);

}  // namespace hopstab
