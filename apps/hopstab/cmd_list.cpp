// `hopstab list`: models with their parameters, analyses and controllers, and which work
// together, all from the package, analysis and controller registries.
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "commands.hpp"
#include "common/errors.hpp"
#include "control/controller_registry.hpp"
#include "packages/registry.hpp"

namespace hopstab::cli {
namespace {

std::string DefaultText(const ParamSpec& p) {
  if (!p.choices.empty()) {
    const auto i = size_t(std::isfinite(p.default_value) ? p.default_value : 0.0);
    return i < p.choices.size() ? p.choices[i] : p.choices[0];
  }
  if (std::isnan(p.default_value)) return p.alternative.empty() ? "required" : "or " + p.alternative;
  std::ostringstream s;
  s << p.default_value;
  return s.str();
}

size_t Widest(const std::vector<std::string>& v, size_t at_least) {
  size_t w = at_least;
  for (const std::string& s : v) w = std::max(w, s.size());
  return w;
}

// Rows: analyses, then controllers; columns: models; "x" = works, "." = does not (the
// reason is what `hopstab validate` prints for such a job).
void PrintCompatibility() {
  const auto& ms = packages::Models();
  std::vector<std::string> rows;
  for (const auto& a : packages::Analyses()) rows.push_back(a.name);
  for (const auto& c : control::ControllerRegistry()) rows.push_back("controller " + c.name);
  const size_t w0 = Widest(rows, 8) + 2;
  std::cout << "compatibility (x: works; analyses, then controllers in the closed-loop "
               "analyses):\n  "
            << std::left << std::setw(int(w0)) << "";
  for (const auto& m : ms) std::cout << std::setw(int(m.name.size() + 2)) << m.name;
  std::cout << "\n";
  size_t r = 0;
  for (const auto& a : packages::Analyses()) {
    std::cout << "  " << std::setw(int(w0)) << rows[r++];
    for (const auto& m : ms)
      std::cout << std::setw(int(m.name.size() + 2))
                << (packages::Incompatibility(a, m).empty() ? "x" : ".");
    std::cout << "\n";
  }
  for (const auto& c : control::ControllerRegistry()) {
    std::cout << "  " << std::setw(int(w0)) << rows[r++];
    for (const auto& m : ms) std::cout << std::setw(int(m.name.size() + 2)) << (c.Applies(m) ? "x" : ".");
    std::cout << "\n";
  }
}

}  // namespace

int List(const std::vector<std::string>& args) {
  if (!args.empty()) throw ConfigError("", args[0], "hopstab list takes no arguments");
  std::cout << "models:\n";
  for (const models::ModelEntry& m : packages::Models()) {
    std::cout << "  " << m.name << ": " << m.doc << "\n";
    std::cout << "    section state:";
    for (const auto& c : m.state) std::cout << " " << c.name << " [" << c.unit << "]";
    std::cout << "\n";
    const std::vector<std::string> caps = m.capabilities().Names();
    if (!caps.empty()) {
      std::cout << "    capabilities:";
      for (const std::string& c : caps) std::cout << " " << c;
      std::cout << "\n";
    }
    std::vector<std::string> keys, units, dflts, ranges;
    for (const ParamSpec& p : m.params) {
      keys.push_back(p.key);
      units.push_back(p.unit);
      dflts.push_back(DefaultText(p));
      ranges.push_back(p.RangeText());
    }
    const int wk = int(Widest(keys, 8)) + 1, wu = int(Widest(units, 4)) + 1,
              wd = int(Widest(dflts, 8)) + 1, wr = int(Widest(ranges, 8)) + 1;
    for (size_t i = 0; i < m.params.size(); ++i)
      std::cout << "    " << std::left << std::setw(wk) << keys[i] << std::setw(wu) << units[i]
                << "default " << std::setw(wd) << dflts[i] << "range " << std::setw(wr)
                << ranges[i] << m.params[i].doc << "\n";
  }
  std::vector<std::string> names;
  for (const auto& a : packages::Analyses()) names.push_back(a.name);
  for (const auto& c : control::ControllerRegistry()) names.push_back(c.name);
  const int wn = int(Widest(names, 8)) + 2;
  std::cout << "analyses:\n";
  for (const analyses::AnalysisEntry& a : packages::Analyses())
    std::cout << "  " << std::left << std::setw(wn) << a.name << a.doc << "\n";
  std::cout << "controllers (analysis key controller):\n";
  for (const control::ControllerEntry& c : control::ControllerRegistry())
    std::cout << "  " << std::left << std::setw(wn) << c.name << c.doc << "\n";
  PrintCompatibility();
  return kExitOk;
}

}  // namespace hopstab::cli
