// Numbers with units, as job files write them: "110 deg", "5 cm", "2.5", "1e-8".
// Values are converted to SI (rad, m, s, kg); the table of accepted units is in units.cpp.
#pragma once

#include <optional>
#include <string>

namespace hopstab {

struct Quantity {
  double si_value;      // converted value
  std::string unit;     // unit as written ("" when none)
  double factor = 1.0;  // si_value = written value * factor
};

// Parses "number [unit]". Returns nullopt when the text is not a number or the unit is
// unknown; `error` then says which.
std::optional<Quantity> ParseQuantity(const std::string& text, std::string* error);
// Multiplier of a unit to SI, or nullopt if unknown ("" -> 1).
std::optional<double> UnitFactor(const std::string& unit);
// "deg, rad, m, cm, mm, s, ms, kg, g, N, kN/m, N/m, 1" for messages.
std::string KnownUnits();

std::string Trim(const std::string& s);

}  // namespace hopstab
