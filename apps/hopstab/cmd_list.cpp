// `hopstab list`: models with their parameters, analyses and controllers, from the registries.
#include <cmath>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "analyses/analysis.hpp"
#include "commands.hpp"
#include "common/errors.hpp"
#include "control/controller_registry.hpp"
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
  std::cout << "controllers (analysis key controller; models they apply to):\n";
  for (const control::ControllerEntry& c : control::ControllerRegistry()) {
    std::string models;
    for (const models::ModelEntry& m : models::ModelRegistry())
      if (c.applies(m.name)) models += (models.empty() ? "" : ",") + m.name;
    std::cout << "  " << std::left << std::setw(16) << c.name << c.doc << " [" << models << "]\n";
  }
  return kExitOk;
}

}  // namespace hopstab::cli
