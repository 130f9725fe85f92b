#include "resolved_job.hpp"

#include <cmath>
#include <cstdio>
#include <set>
#include <sstream>

#include "common/units.hpp"
#include "hybrid/options.hpp"
#include "number_text.hpp"

namespace hopstab::cli {
namespace {

// "value unit" of a resolved value the job did not write (SI, in the key's unit).
std::string SiText(const ParamSpec& p, double v) {
  if (!p.choices.empty()) return p.choices[size_t(v)];
  if (std::isnan(v)) return "";  // the other key of a required pair was given
  std::string s = ShortestText(v);
  if (!p.unit.empty() && p.unit != "1") s += " " + p.unit;
  return s;
}

void Section(std::ostream& out, const jobs::JobSpec& job, const std::string& section,
             const ParamTable& table, const ParamSet& values, const std::set<std::string>& axes) {
  out << "\n[" << section << "]\n";
  if (section == "model") out << "name = " << job.model->name() << "\n";
  for (const ParamSpec& p : table) {
    if (axes.count(p.key)) {
      out << "# " << p.key << ": a grid axis (see [grid])\n";
      continue;
    }
    const jobs::IniEntry* e = job.doc.Find(section, p.key);
    if (e) {
      out << p.key << " = " << Trim(e->value) << "  # " << e->file << "\n";
    } else {
      const std::string v = SiText(p, values.Get(p.key));
      if (v.empty())
        out << "# " << p.key << ": not given (" << p.alternative << " is)\n";
      else
        out << p.key << " = " << v << "  # default\n";
    }
  }
}
}  // namespace

std::string ResolvedJobText(const jobs::JobSpec& job) {
  std::ostringstream out;
  out << "# " << job.file << " as resolved (includes and --set applied, defaults filled in);"
      << " job hash " << job.hash << "\n";
  for (const jobs::IniSource& s : job.doc.sources) out << "# read: " << s.path << "\n";
  for (const std::string& o : job.doc.overrides) out << "# --set " << o << "\n";
  out << "[job]\n";
  out << "name = " << job.name << "\n";
  out << "analysis = " << job.analysis->name << "\n";
  if (!job.description.empty()) out << "description = " << job.description << "\n";
  out << "seed = " << job.seed << "\n";
  out << "max_points = " << job.max_points << "\n";
  out << "max_result_bytes = " << job.max_result_bytes << "\n";
  out << "output = " << job.output << "\n";
  out << "journal_sync_seconds = " << ShortestText(job.journal_sync_seconds) << " s\n";
  out << "snapshot_seconds = " << ShortestText(job.snapshot_seconds) << " s\n";
  out << "chunk = " << job.chunk << "\n";
  std::set<std::string> m_axes, a_axes, i_axes;
  for (const jobs::Axis& a : job.grid.axes)
    (a.section == "model" ? m_axes : a.section == "analysis" ? a_axes : i_axes).insert(a.name);
  Section(out, job, "model", job.model->params, job.model_params, m_axes);
  Section(out, job, "analysis", job.analysis->params(*job.model), job.analysis_params, a_axes);
  Section(out, job, "integrator", hybrid::IntegratorOptions::Table(), job.integrator_params,
          i_axes);
  out << "\n[grid]\n";
  out << "mode = "
      << (job.grid.mode == jobs::GridMode::kCartesian ? "cartesian"
          : job.grid.mode == jobs::GridMode::kZip     ? "zip"
                                                      : "random")
      << "\n";
  if (job.grid.mode == jobs::GridMode::kRandom) out << "samples = " << job.grid.samples << "\n";
  for (const jobs::Axis& a : job.grid.axes)
    out << a.key << " = " << a.spec << "  # " << a.values.size() << " values\n";
  return out.str();
}

}  // namespace hopstab::cli
