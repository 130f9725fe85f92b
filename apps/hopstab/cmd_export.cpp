// `hopstab export FILE.h5 [--format csv|json] [-o OUT]`: a result file as a tidy table, one
// row per grid point: its index, its grid coordinates in the units the job wrote them in,
// every scalar field (SI, the field's units) and the status name. Array fields (histories,
// Jacobians) are left out: they are not one value per point (h5py / xarray read them).
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "commands.hpp"
#include "common/errors.hpp"
#include "common/status.hpp"
#include "io/side_files.hpp"
#include "jobs/sweep_state.hpp"
#include "number_text.hpp"

namespace hopstab::cli {
namespace fs = std::filesystem;
namespace {

// The column of an axis: its name, with the written unit appended when that is not the SI
// unit the key is stored in (theta_td_deg: STYLE.md's "unit in the name").
std::string AxisColumn(const io::AxisLayout& a) {
  if (a.written_unit.empty() || a.written_unit == a.units || !a.labels.empty()) return a.name;
  std::string u;
  for (char c : a.written_unit)
    u += c == '/' ? std::string("_per_")
                  : (std::isalnum((unsigned char)c) ? std::string(1, c) : "_");
  return a.name + "_" + u;
}

struct Table {
  std::vector<std::string> columns;
  std::vector<bool> numeric;
  std::vector<std::vector<std::string>> rows;  // "" = missing (NaN)
};

Table Build(const io::ResultLayout& L, const io::ResultData& D) {
  Table t;
  t.columns.push_back("point");
  t.numeric.push_back(true);
  for (const io::AxisLayout& a : L.axes) {
    t.columns.push_back(AxisColumn(a));
    t.numeric.push_back(a.labels.empty());
  }
  std::vector<size_t> scalar;
  for (size_t f = 0; f < L.fields.size(); ++f)
    if (L.fields[f].size() == 1 && !L.fields[f].run_dependent) {
      scalar.push_back(f);
      t.columns.push_back(L.fields[f].name);
      t.numeric.push_back(true);
    }
  t.columns.push_back("status");
  t.numeric.push_back(false);
  const bool cartesian = L.grid_mode == "cartesian";
  for (std::uint64_t i = 0; i < L.points(); ++i) {
    std::vector<std::string> r = {std::to_string(i)};
    // Row-major over the axes (the last varies fastest) in cartesian mode; one value per
    // point otherwise.
    std::uint64_t rest = i;
    std::vector<std::uint64_t> at(L.axes.size(), i);
    if (cartesian)
      for (size_t k = L.axes.size(); k-- > 0;) {
        at[k] = rest % L.shape[k];
        rest /= L.shape[k];
      }
    for (size_t k = 0; k < L.axes.size(); ++k) {
      const io::AxisLayout& a = L.axes[k];
      if (at[k] >= a.values.size()) {  // a damaged layout: say nothing rather than guess
        r.push_back("");
        continue;
      }
      const double v = a.values[at[k]];
      if (!a.labels.empty())
        r.push_back(at[k] < a.labels.size() ? a.labels[at[k]] : "");
      else
        r.push_back(WrittenText(v, a.written_factor));
    }
    for (size_t f : scalar) {
      const double v = D.fields[f][i];
      r.push_back(std::isfinite(v) ? ShortestText(v) : "");
    }
    r.push_back(OutcomeName(Outcome(D.status[i])));
    t.rows.push_back(std::move(r));
  }
  return t;
}

std::string CsvCell(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string JsonString(const std::string& s) {
  std::string q = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\')
      q += std::string("\\") + c;
    else if ((unsigned char)c < 0x20) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", c);
      q += b;
    } else
      q += c;
  }
  return q + "\"";
}

void WriteCsv(const Table& t, std::ostream& out) {
  for (size_t c = 0; c < t.columns.size(); ++c) out << (c ? "," : "") << CsvCell(t.columns[c]);
  out << "\n";
  for (const auto& r : t.rows) {
    for (size_t c = 0; c < r.size(); ++c) out << (c ? "," : "") << CsvCell(r[c]);
    out << "\n";
  }
}

// Records (pandas.read_json(orient="records")): missing numbers (failed points) are null.
void WriteJson(const Table& t, std::ostream& out) {
  out << "[";
  for (size_t i = 0; i < t.rows.size(); ++i) {
    out << (i ? ",\n " : "\n ") << "{";
    for (size_t c = 0; c < t.columns.size(); ++c) {
      const std::string& v = t.rows[i][c];
      out << (c ? ", " : "") << JsonString(t.columns[c]) << ": "
          << (t.numeric[c] ? (v.empty() ? "null" : v) : JsonString(v));
    }
    out << "}";
  }
  out << "\n]\n";
}

}  // namespace

void ExportOptions(Options& o) {
  o.visible.add_options()("format,f", po::value<std::string>()->default_value("csv"),
                          "csv or json")("output,o", po::value<std::string>(),
                                         "write to this file (refused if it exists); "
                                         "default: standard output");
  o.hidden.add_options()("file", po::value<std::string>(), "result file");
  o.pos.add("file", 1);
}

int Export(const std::vector<std::string>& args) {
  po::variables_map vm;
  if (!Parse("export", args, &vm)) return kExitOk;
  if (!vm.count("file")) throw ConfigError("", "", "missing FILE.h5 (hopstab help export)");
  const std::string path = vm["file"].as<std::string>();
  const std::string format = vm["format"].as<std::string>();
  if (format != "csv" && format != "json")
    throw ConfigError("", "--format", "'" + format + "' is not allowed; one of {csv, json}");
  if (!fs::exists(path)) throw ConfigError(path, "", "no such file");
  io::ResultLayout L;
  io::ResultData D;
  jobs::LoadSweep(path, &L, &D, nullptr, nullptr);
  const Table t = Build(L, D);
  std::ostringstream text;
  (format == "csv" ? WriteCsv : WriteJson)(t, text);
  if (!vm.count("output")) {
    std::cout << text.str();
    return kExitOk;
  }
  const std::string out = vm["output"].as<std::string>();
  if (fs::exists(out)) throw OutputConflict(out + " exists; refusing to overwrite it");
  io::WriteWholeFile(out, text.str());  // whole or nothing, never through a planted name
  std::cerr << "exported " << t.rows.size() << " points of job " << L.job_name << " -> " << out
            << "\n";
  return kExitOk;
}

}  // namespace hopstab::cli
