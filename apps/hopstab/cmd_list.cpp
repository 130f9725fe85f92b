// `hopstab list`: models with their parameters, analyses and controllers, and which work
// together; `hopstab list NAME [MODEL]`: every key an analysis, model or controller accepts;
// `hopstab list --markdown`: the job-file reference (docs/JOBFILE.md). All from the package,
// analysis, controller, integrator and [job] tables.
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "commands.hpp"
#include "common/errors.hpp"
#include "common/units.hpp"
#include "control/controller_registry.hpp"
#include "hybrid/options.hpp"
#include "jobs/job_spec.hpp"
#include "packages/registry.hpp"

namespace hopstab::cli {
namespace {

size_t Widest(const std::vector<std::string>& v, size_t at_least) {
  size_t w = at_least;
  for (const std::string& s : v) w = std::max(w, s.size());
  return w;
}

// key, unit, default, range, doc: one aligned row per key.
void PrintKeys(const ParamTable& t, const std::string& indent) {
  std::vector<std::string> keys, units, dflts, ranges;
  for (const ParamSpec& p : t) {
    keys.push_back(p.key);
    units.push_back(p.UnitText());
    dflts.push_back(p.DefaultText());
    ranges.push_back(p.RangeText());
  }
  const int wk = int(Widest(keys, 8)) + 1, wu = int(Widest(units, 4)) + 1,
            wd = int(Widest(dflts, 8)) + 1, wr = int(Widest(ranges, 8)) + 1;
  for (size_t i = 0; i < t.size(); ++i)
    std::cout << indent << std::left << std::setw(wk) << keys[i] << std::setw(wu) << units[i]
              << "default " << std::setw(wd) << dflts[i] << "range " << std::setw(wr) << ranges[i]
              << t[i].doc << "\n";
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
  for (const auto& m : ms) std::cout << std::setw(int(m.name().size() + 2)) << m.name();
  std::cout << "\n";
  size_t r = 0;
  for (const auto& a : packages::Analyses()) {
    std::cout << "  " << std::setw(int(w0)) << rows[r++];
    for (const auto& m : ms)
      std::cout << std::setw(int(m.name().size() + 2))
                << (packages::Incompatibility(a, m).empty() ? "x" : ".");
    std::cout << "\n";
  }
  for (const auto& c : control::ControllerRegistry()) {
    std::cout << "  " << std::setw(int(w0)) << rows[r++];
    for (const auto& m : ms)
      std::cout << std::setw(int(m.name().size() + 2)) << (c.Applies(m) ? "x" : ".");
    std::cout << "\n";
  }
}

void PrintOverview() {
  std::cout << "models:\n";
  for (const models::ModelEntry& m : packages::Models()) {
    std::cout << "  " << m.name() << ": " << m.doc() << "\n";
    std::cout << "    section state:";
    for (const auto& c : m.state()) std::cout << " " << c.name << " [" << c.unit << "]";
    std::cout << "\n";
    const std::vector<std::string> caps = m.capabilities().Names();
    if (!caps.empty()) {
      std::cout << "    capabilities:";
      for (const std::string& c : caps) std::cout << " " << c;
      std::cout << "\n";
    }
    PrintKeys(m.params, "    ");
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
  std::cout << "(hopstab list NAME [MODEL]: every key of an analysis, model or controller)\n";
}

void PrintCommonSections() {
  std::cout << "[integrator] keys (every job):\n";
  PrintKeys(hybrid::IntegratorOptions::Table(), "  ");
  std::cout << "[job] keys (every job):\n";
  PrintKeys(jobs::JobKeys(), "  ");
}

const models::ModelEntry* ModelOrThrow(const std::string& name) {
  const models::ModelEntry* m = packages::FindModel(name);
  if (!m) {
    std::string names;
    for (const auto& e : packages::Models()) names += (names.empty() ? "" : ", ") + e.name();
    throw ConfigError("", "list", "'" + name + "' is not a model; one of {" + names + "}");
  }
  return m;
}

int ListAnalysis(const analyses::AnalysisEntry& a, const models::ModelEntry* only) {
  std::cout << "analysis " << a.name << ": " << a.doc << "\n";
  std::cout << "works with models: {" << packages::ModelsFor(a) << "}\n";
  if (only && !packages::Incompatibility(a, *only).empty())
    throw ConfigError("", "list",
                      "analysis " + a.name + " does not work with model " + only->name() + " (" +
                          packages::Incompatibility(a, *only) + "); models that qualify: {" +
                          packages::ModelsFor(a) + "}");
  for (const models::ModelEntry& m : packages::Models()) {
    if (only && only != &m) continue;
    if (!packages::Incompatibility(a, m).empty()) continue;
    std::cout << "[analysis] keys with model " << m.name() << ":\n";
    PrintKeys(a.params(m), "  ");
  }
  PrintCommonSections();
  return kExitOk;
}

int ListModel(const models::ModelEntry& m) {
  std::cout << "model " << m.name() << ": " << m.doc() << "\n";
  std::cout << "section state (the [analysis] initial-state keys):";
  for (const auto& c : m.state()) std::cout << " " << c.name << " [" << c.unit << "]";
  std::cout << "\n";
  std::cout << "analyses:";
  for (const auto& a : packages::Analyses())
    if (packages::Incompatibility(a, m).empty()) std::cout << " " << a.name;
  std::cout << "\ncontrollers:";
  for (const auto& c : control::ControllerRegistry())
    if (c.Applies(m)) std::cout << " " << c.name;
  std::cout << "\n[model] keys (name = " << m.name() << "):\n";
  PrintKeys(m.params, "  ");
  PrintCommonSections();
  return kExitOk;
}

int ListController(const control::ControllerEntry& c, const models::ModelEntry* only) {
  std::cout << "controller " << c.name << " ([analysis] controller = " << c.name
            << " in response, robustness, convergence, recovery): " << c.doc << "\n";
  bool any = false;
  for (const models::ModelEntry& m : packages::Models()) {
    if ((only && only != &m) || !c.Applies(m)) continue;
    any = true;
    std::cout << "[analysis] keys it adds with model " << m.name() << ":\n";
    PrintKeys(c.params(m), "  ");
  }
  if (!any)
    throw ConfigError("", "list",
                      "controller " + c.name + " does not apply to model " +
                          (only ? only->name() : std::string("any model")));
  return kExitOk;
}

// ---- the job-file reference (docs/JOBFILE.md) -------------------------------------------

std::string Cell(const std::string& s) {
  std::string o;
  for (char c : s) o += c == '|' ? std::string("\\|") : std::string(1, c);
  return o;
}

// Units a key may be written in (its dimension's units); every table unit must have a
// dimension: an unknown one is a bug in a table, refused here so the reference test fails.
std::string WrittenUnits(const ParamSpec& p) {
  if (p.text || !p.choices.empty() || p.unit.empty()) return "";
  if (!p.unit_from.empty()) return "those of the " + p.unit_from + " component";
  const auto d = DimensionOf(p.unit);
  if (!d)
    throw std::logic_error("key " + p.key + ": unit '" + p.unit +
                           "' has no dimension (lib/common/units.cpp)");
  std::string s;
  for (const std::string& u : UnitsOfDimension(*d, p.unit)) s += (s.empty() ? "" : ", ") + u;
  return s;
}

void MarkdownKeys(std::ostream& out, const ParamTable& t) {
  out << "| key | unit | default | range | written units | meaning |\n";
  out << "|---|---|---|---|---|---|\n";
  for (const ParamSpec& p : t)
    out << "| `" << p.key << "` | " << Cell(p.UnitText()) << " | " << Cell(p.DefaultText()) << " | "
        << Cell(p.RangeText()) << " | " << Cell(WrittenUnits(p)) << " | " << Cell(p.doc) << " |\n";
  out << "\n";
}

std::string Reference() {
  std::ostringstream out;
  out << "# Job-file reference\n\n"
         "<!-- generated by `hopstab list --markdown` from the parameter tables; do not edit.\n"
         "     tests/cli/test_cli_discover.py fails when this page is not current. -->\n\n"
         "A job file is INI text with the sections `[job]`, `[model]`, `[grid]`, `[analysis]`\n"
         "and `[integrator]` (`include = PATH` reads another file first; `--set "
         "section.key=value`\noverrides). Numbers may carry a unit (`110 deg`, `5 cm`, `3 "
         "km/h`): it must have the\nkey's dimension (the *written units* column lists common "
         "ones), and a plain number is in the\nkey's SI unit. `inf` is a value only where the "
         "range ends in `inf]`. The same tables answer\n`hopstab list NAME`; "
         "`hopstab validate JOB --print` shows a job with every default filled in.\n\n";
  out << "## [job]\n\n";
  MarkdownKeys(out, jobs::JobKeys());
  out << "## [grid]\n\n"
         "`mode = cartesian | zip | random` (default cartesian); `samples = N` (random mode).\n"
         "Every other key is an axis over a `[model]`, `[analysis]` or `[integrator]` key: "
         "`model.KEY = linspace(a, b, n) UNIT`,\n`analysis.KEY = v1, v2, v3 UNIT`, "
         "`integrator.rtol = 1e-6, 1e-8, 1e-10`, `model.KEY = uniform(a, b) UNIT`\n(random "
         "mode), or a list of choice words for an enumerated key. Axis values are checked "
         "against the\nkey's range and dimension. The last axis varies fastest (the "
         "`stability` analysis' warm starts and\nboundaries run along it; with `boundaries = "
         "2` also along the second-to-last).\n\n";
  out << "## [integrator]\n\n";
  MarkdownKeys(out, hybrid::IntegratorOptions::Table());
  out << "## [model]\n\n`name` is one of the models below; the other keys are the model's.\n\n";
  for (const models::ModelEntry& m : packages::Models()) {
    out << "### model " << m.name() << "\n\n" << m.doc() << ". Section state:";
    for (const auto& c : m.state()) out << " `" << c.name << "` [" << c.unit << "]";
    out << ".\n\n";
    MarkdownKeys(out, m.params);
  }
  out << "## [analysis]\n\nThe keys depend on the analysis (`[job] analysis`) and the model.\n\n";
  for (const analyses::AnalysisEntry& a : packages::Analyses()) {
    out << "### analysis " << a.name << "\n\n" << a.doc << ".\n\n";
    for (const models::ModelEntry& m : packages::Models()) {
      if (!packages::Incompatibility(a, m).empty()) continue;
      out << "#### " << a.name << " with model " << m.name() << "\n\n";
      MarkdownKeys(out, a.params(m));
    }
  }
  out << "## Controllers\n\n`[analysis] controller = NAME` in the closed-loop analyses; each "
         "controller's keys (included\nin the analysis tables above):\n\n";
  for (const control::ControllerEntry& c : control::ControllerRegistry()) {
    out << "### controller " << c.name << "\n\n" << c.doc << ".\n\n";
    for (const models::ModelEntry& m : packages::Models()) {
      if (!c.Applies(m)) continue;
      out << "#### " << c.name << " with model " << m.name() << "\n\n";
      MarkdownKeys(out, c.params(m));
    }
  }
  return out.str();
}

}  // namespace

void ListOptions(Options& o) {
  o.visible.add_options()("markdown", "print the job-file reference (docs/JOBFILE.md)");
  o.hidden.add_options()("names", po::value<std::vector<std::string>>(), "names");
  o.pos.add("names", -1);
}

int List(const std::vector<std::string>& args) {
  po::variables_map vm;
  if (!Parse("list", args, &vm)) return kExitOk;
  const std::vector<std::string> names =
      vm.count("names") ? vm["names"].as<std::vector<std::string>>() : std::vector<std::string>{};
  if (vm.count("markdown")) {
    if (!names.empty()) throw ConfigError("", "list", "--markdown takes no names");
    std::cout << Reference();
    return kExitOk;
  }
  if (names.empty()) {
    PrintOverview();
    return kExitOk;
  }
  if (names.size() > 2)
    throw ConfigError("", "list", "usage: hopstab list [ANALYSIS|MODEL|CONTROLLER [MODEL]]");
  const models::ModelEntry* only = names.size() == 2 ? ModelOrThrow(names[1]) : nullptr;
  if (const analyses::AnalysisEntry* a = packages::FindAnalysis(names[0]))
    return ListAnalysis(*a, only);
  if (const control::ControllerEntry* c = control::FindController(names[0]))
    return ListController(*c, only);
  if (const models::ModelEntry* m = packages::FindModel(names[0])) {
    if (only) throw ConfigError("", "list", "a model takes no second name");
    return ListModel(*m);
  }
  std::string all;
  for (const auto& a : packages::Analyses()) all += (all.empty() ? "" : ", ") + a.name;
  for (const auto& m : packages::Models()) all += ", " + m.name();
  for (const auto& c : control::ControllerRegistry()) all += ", " + c.name;
  throw ConfigError(
      "", "list",
      "'" + names[0] + "' is not an analysis, model or controller; one of {" + all + "}");
}

}  // namespace hopstab::cli
