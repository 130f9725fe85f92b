// `hopstab list`: models with their parameters, and analyses, from the registries.
#include <cmath>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "analyses/analysis.hpp"
#include "commands.hpp"
#include "common/errors.hpp"
#include "models/registry.hpp"

namespace hopstab::cli {

int List(const std::vector<std::string>& args) {
  if (!args.empty()) throw ConfigError("", args[0], "hopstab list takes no arguments");
  std::cout << "models:\n";
  for (const models::ModelEntry& m : models::ModelRegistry()) {
    std::cout << "  " << m.name << ": " << m.doc << "\n";
    std::cout << "    section state:";
    for (const auto& c : m.state) std::cout << " " << c.name << " [" << c.unit << "]";
    std::cout << "\n";
    for (const ParamSpec& p : m.params) {
      std::string dflt;
      if (!p.choices.empty()) dflt = p.choices[0];
      else if (std::isnan(p.default_value)) dflt = p.alternative.empty() ? "required" : "or " + p.alternative;
      else {
        std::ostringstream s;
        s << p.default_value;
        dflt = s.str();
      }
      std::cout << "    " << std::left << std::setw(16) << p.key << std::setw(8) << p.unit
                << " default " << std::setw(12) << dflt << " range " << std::setw(22)
                << p.RangeText() << " " << p.doc << "\n";
    }
  }
  std::cout << "analyses:\n";
  for (const analyses::AnalysisEntry& a : analyses::AnalysisRegistry())
    std::cout << "  " << std::left << std::setw(16) << a.name << a.doc << "\n";
  return kExitOk;
}

}  // namespace hopstab::cli
