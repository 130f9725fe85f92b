#include "jobs/job_spec.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <set>
#include <sstream>

#include "common/checked.hpp"
#include "common/errors.hpp"
#include "common/units.hpp"
#include "packages/registry.hpp"

namespace hopstab::jobs {
namespace fs = std::filesystem;

namespace {

const std::set<std::string> kSections = {"job", "model", "grid", "analysis", "integrator"};
std::string Num17(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

// The SI units a value of `spec` may be written against: its own unit, or, for a key in the
// unit of a chosen state component (ParamSpec::unit_from), the unit of each component the
// job chooses ([section] value, a [grid] list of choices, or the default).
std::vector<std::string> UnitsFor(const ParamSpec& spec, const ParamTable& table, const IniDoc& doc,
                                  const std::string& section,
                                  const std::vector<models::Component>& state) {
  if (spec.unit_from.empty()) return {spec.unit};
  const ParamSpec* choice = FindParam(table, spec.unit_from);
  if (!choice || choice->choices.empty()) return {spec.unit};
  std::vector<std::string> words;
  if (const IniEntry* e = doc.Find(section, spec.unit_from)) {
    words.push_back(Trim(e->value));
  } else if (const IniEntry* g = doc.Find("grid", section + "." + spec.unit_from)) {
    std::istringstream in(g->value);
    for (std::string w; std::getline(in, w, ',');) words.push_back(Trim(w));
  } else {
    words.push_back(choice->DefaultText());
  }
  std::vector<std::string> units;
  for (const std::string& w : words)
    for (const models::Component& c : state)
      if (c.name == w) units.push_back(c.unit);
  if (units.empty()) units.push_back(spec.unit);  // a bad word: its own check reports it
  return units;
}

// Empty when a value written in `unit` fits every unit in `allowed`, else why not.
std::string UnitProblem(const std::string& unit, const ParamSpec& spec,
                        const std::vector<std::string>& allowed) {
  for (const std::string& si : allowed) {
    std::string bad = UnitMismatch(unit, si);
    if (!bad.empty())
      return spec.unit_from.empty()
                 ? bad
                 : bad + "; this key is in the unit of the " + spec.unit_from + " component";
  }
  return {};
}

// A value for `spec` from text: a number with an optional unit, or one of its choices.
// `units`: the SI units the written unit must fit (UnitsFor).
double ParseValue(const ParamSpec& spec, const IniEntry& e, const std::string& where,
                  const std::vector<std::string>& units) {
  if (!spec.choices.empty()) {
    for (size_t i = 0; i < spec.choices.size(); ++i)
      if (e.value == spec.choices[i]) return double(i);
    throw ConfigError(e.file, where, "'" + e.value + "' is not allowed; " + spec.RangeText());
  }
  std::string err;
  auto q = ParseQuantity(e.value, &err, spec.inf_allowed);
  if (!q) throw ConfigError(e.file, where, err + " (expected " + spec.RangeText() + ")");
  // The written unit must have the key's dimension (l0 = 100 deg is not a length).
  const std::string bad = UnitProblem(q->unit, spec, units);
  if (!bad.empty()) throw ConfigError(e.file, where, bad);
  return q->si_value;
}

std::uint64_t PositiveInteger(const IniEntry& e, const std::string& where, double lo, double hi) {
  std::string err;
  auto q = ParseQuantity(e.value, &err);
  if (!q || !q->unit.empty() || q->si_value != std::floor(q->si_value) || q->si_value < lo ||
      q->si_value > hi)
    throw ConfigError(
        e.file, where,
        "'" + e.value + "' must be an integer in [" + Num17(lo) + ", " + Num17(hi) + "]");
  return static_cast<std::uint64_t>(q->si_value);
}

// A [job] time in seconds (a unit of time may be written).
double PositiveSeconds(const IniEntry& e, const std::string& where) {
  std::string err;
  auto q = ParseQuantity(e.value, &err);
  if (!q || !(q->si_value > 0))
    throw ConfigError(e.file, where, "'" + e.value + "' must be a number > 0 (seconds)");
  const std::string bad = UnitMismatch(q->unit, "s");
  if (!bad.empty()) throw ConfigError(e.file, where, bad);
  return q->si_value;
}

// An enumerated key's axis: a list of its choice names ("numerical, approximate"), stored as
// the choice indices (the key's ParamSet value) with the names as labels.
Axis ChoiceAxis(const IniEntry& e, const ParamSpec& spec, GridMode mode) {
  const std::string where = "grid." + e.key;
  std::string allowed;
  for (const std::string& c : spec.choices) allowed += (allowed.empty() ? "" : ", ") + c;
  if (mode == GridMode::kRandom)
    throw ConfigError(e.file, where,
                      "an enumerated key cannot be a random axis; list some of {" + allowed +
                          "} in a cartesian or zip grid");
  Axis a;
  a.key = e.key;
  a.section = e.key.substr(0, e.key.find('.'));
  a.name = e.key.substr(e.key.find('.') + 1);
  a.spec = Trim(e.value);
  std::string item;
  std::istringstream in(a.spec);
  while (std::getline(in, item, ',')) {
    item = Trim(item);
    size_t i = 0;
    while (i < spec.choices.size() && spec.choices[i] != item) ++i;
    if (i == spec.choices.size())
      throw ConfigError(e.file, where,
                        "'" + item + "' is not allowed; a list of some of {" + allowed + "}");
    a.values.push_back(double(i));
    a.labels.push_back(item);
  }
  if (a.values.empty())
    throw ConfigError(e.file, where, "empty list; a list of some of {" + allowed + "}");
  return a;
}

// Resolves one section against its table; `skip` keys are handled by the caller.
ParamSet ResolveSection(const IniDoc& doc, const std::string& section, const ParamTable& table,
                        const std::set<std::string>& skip,
                        const std::map<std::string, double>& axis_first, const std::string& file,
                        const std::vector<models::Component>& state) {
  std::map<std::string, double> given;
  std::string last_file = file;
  for (const IniEntry* e : doc.Section(section)) {
    if (skip.count(e->key)) continue;
    const ParamSpec* spec = FindParam(table, e->key);
    const std::string where = section + "." + e->key;
    if (!spec) {
      std::string allowed;
      for (const ParamSpec& p : table) allowed += (allowed.empty() ? "" : ", ") + p.key;
      throw ConfigError(e->file, where, "unknown key; allowed keys: " + allowed);
    }
    given[e->key] = ParseValue(*spec, *e, where, UnitsFor(*spec, table, doc, section, state));
    std::string why = spec->Check(given[e->key]);
    if (!why.empty()) throw ConfigError(e->file, where, why);
    last_file = e->file;
  }
  // Grid axes supply values too (the first value stands in for the check of required keys).
  for (const auto& [k, v] : axis_first)
    if (!given.count(k)) given[k] = v;
  return ParamSet::Resolve(table, given, file, section);
}

}  // namespace

const ParamTable& JobKeys() {
  static const ParamTable t = [] {
    const JobSpec d;
    ParamTable k;
    k.push_back(ParamSpec::Text("analysis", "the analysis each grid point runs (hopstab list)",
                                "required"));
    k.push_back(ParamSpec::Text("name", "the job's name: the default output and the identity",
                                "the job file's stem"));
    k.push_back(ParamSpec::Text("description", "free text, stored in the result file", ""));
    k.push_back(ParamSpec::Real("seed", "1", "seed of random grids and per-point randomness")
                    .Default(double(d.seed))
                    .AtLeast(0)
                    .AtMost(1.8e19)
                    .Integer());
    k.push_back(ParamSpec::Real("max_points", "1", "refuse grids with more points than this")
                    .Default(double(d.max_points))
                    .AtLeast(1)
                    .AtMost(1e12)
                    .Integer());
    k.push_back(ParamSpec::Real("max_result_bytes", "1",
                                "refuse jobs whose result arrays (held in memory by a run, "
                                "about the file's size) need more bytes than this")
                    .Default(double(d.max_result_bytes))
                    .AtLeast(1)
                    .AtMost(1.8e19)
                    .Integer());
    k.push_back(ParamSpec::Text("output", "result file (--output overrides)", "results/<name>.h5"));
    k.push_back(
        ParamSpec::Real("journal_sync_seconds", "s", "fsync the crash journal at most this often")
            .Default(d.journal_sync_seconds)
            .Above(0));
    k.push_back(
        ParamSpec::Real("snapshot_seconds", "s", "rewrite the HDF5 snapshot at most this often")
            .Default(d.snapshot_seconds)
            .Above(0));
    k.push_back(ParamSpec::Real("chunk", "1",
                                "points per scheduling chunk (not written: 64, or 8 grid lines "
                                "for stability's boundaries = 2, yet at most 1/8 of each "
                                "thread's share of the points)")
                    .Default(double(d.chunk))
                    .AtLeast(1)
                    .AtMost(1e6)
                    .Integer());
    return k;
  }();
  return t;
}

std::string BytesText(std::uint64_t bytes) {
  const char* units[] = {"bytes", "kB", "MB", "GB", "TB", "PB", "EB"};
  double v = double(bytes);
  int u = 0;
  while (v >= 1000 && u < 6) v /= 1000, ++u;
  char b[48];
  if (u == 0)
    std::snprintf(b, sizeof b, "%llu bytes", static_cast<unsigned long long>(bytes));
  else
    std::snprintf(b, sizeof b, "%.3g %s", v, units[u]);
  return b;
}

void CheckResultSize(JobSpec* job, const std::vector<analyses::FieldSpec>& fields,
                     const std::string& file) {
  const std::string key = "job.max_result_bytes";
  const std::uint64_t points = job->grid.Size();
  // Per point: the payload doubles (every field's values; histories are fields), checked.
  std::uint64_t payload = 0, largest = 0;
  std::string largest_name;
  bool fits = true;
  for (const analyses::FieldSpec& f : fields) {
    std::uint64_t n = 1;
    for (size_t d : f.shape) fits = fits && MulFits(n, d, &n);
    fits = fits && AddFits(payload, n, &payload);
    if (n > largest || largest_name.empty()) largest = n, largest_name = f.name;
  }
  const std::string field_text = "; the largest field is " + largest_name + ", " +
                                 (fits ? std::to_string(largest) : std::string("more than 2^64")) +
                                 " values per point";
  // Grid values: the axes of a cartesian grid, one value per point and axis otherwise.
  std::uint64_t grid_values = 0;
  for (const Axis& a : job->grid.axes) {
    std::uint64_t n = job->grid.mode == GridMode::kCartesian ? a.Count() : points;
    fits = fits && AddFits(grid_values, n, &grid_values);
  }
  std::uint64_t per_point = 0, bytes = 0, axis_bytes = 0;
  fits = fits && MulFits(payload, 8, &per_point) && AddFits(per_point, 1, &per_point) &&
         MulFits(points, per_point, &bytes) && MulFits(grid_values, 8, &axis_bytes) &&
         AddFits(bytes, axis_bytes, &bytes);
  const std::string how = std::to_string(points) + " points x (" +
                          (fits ? std::to_string(payload) : std::string("?")) +
                          " doubles + 1 status byte)" + field_text;
  if (!fits)
    throw ConfigError(file, key,
                      "the result arrays would need more than 2^64 bytes (" + how +
                          "); make the grid or the per-point histories smaller");
  job->payload_doubles = payload;
  job->result_bytes = bytes;
  if (bytes > job->max_result_bytes)
    throw ConfigError(
        file, key,
        "the result arrays would need " + BytesText(bytes) + " (" + how +
            "), more than job.max_result_bytes = " + std::to_string(job->max_result_bytes) +
            "; make the grid or the per-point histories smaller, or raise "
            "job.max_result_bytes");
  // The journal header counts a record's doubles in 32 bits (io/journal.hpp).
  if (payload > UINT32_MAX)
    throw ConfigError(file, key,
                      std::to_string(payload) + " doubles per point" + field_text +
                          ": more than a journal record holds (" + std::to_string(UINT32_MAX) +
                          ")");
  // A raised cap still cannot exceed the memory the machine has: a run holds the arrays and,
  // while an interval snapshot is written, a copy of them (jobs/store.hpp), so twice them.
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  std::uint64_t phys = 0;
  if (pages > 0 && page > 0 && MulFits(std::uint64_t(pages), std::uint64_t(page), &phys) &&
      bytes > phys / 2)
    throw ConfigError(file, key,
                      "the result arrays would need " + BytesText(bytes) + " (" + how +
                          "), twice that while a snapshot is written, more than this machine's " +
                          BytesText(phys) +
                          " of memory; make the grid or the per-point histories smaller");
}

std::string Fnv1a64Hex(const std::string& text) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char c : text) {
    h ^= c;
    h *= 0x100000001b3ull;
  }
  char b[17];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(h));
  return b;
}

std::vector<std::string> DiffCanonical(const std::string& a, const std::string& b) {
  auto lines = [](const std::string& s) {
    std::set<std::string> out;
    std::istringstream in(s);
    std::string l;
    while (std::getline(in, l)) out.insert(l);
    return out;
  };
  std::set<std::string> la = lines(a), lb = lines(b);
  std::vector<std::string> d;
  for (const std::string& l : la)
    if (!lb.count(l)) d.push_back("- " + l);
  for (const std::string& l : lb)
    if (!la.count(l)) d.push_back("+ " + l);
  return d;
}

JobSpec LoadJob(const std::string& path, const std::vector<std::string>& overrides) {
  JobSpec job;
  job.file = path;
  job.doc = ReadIni(path);
  for (const std::string& o : overrides) ApplyOverride(job.doc, o);
  const IniDoc& doc = job.doc;

  for (const IniEntry& e : doc.entries)
    if (!kSections.count(e.section))
      throw ConfigError(e.file, e.section + "." + e.key,
                        "unknown section [" + e.section +
                            "]; allowed: [job], [model], [grid], [analysis], [integrator]");

  // [job]
  for (const IniEntry* e : doc.Section("job"))
    if (!FindParam(JobKeys(), e->key)) {
      std::string allowed;
      for (const ParamSpec& p : JobKeys()) allowed += (allowed.empty() ? "" : ", ") + p.key;
      throw ConfigError(e->file, "job." + e->key, "unknown key; allowed keys: " + allowed);
    }
  const IniEntry* an = doc.Find("job", "analysis");
  if (!an) throw ConfigError(path, "job.analysis", "missing required key");
  job.analysis = packages::FindAnalysis(an->value);
  if (!job.analysis) {
    std::string names;
    for (const auto& a : packages::Analyses()) names += (names.empty() ? "" : ", ") + a.name;
    throw ConfigError(an->file, "job.analysis",
                      "'" + an->value + "' is not an analysis; one of {" + names + "}");
  }
  const IniEntry* nm = doc.Find("job", "name");
  job.name = nm ? nm->value : fs::path(path).stem().string();
  if (job.name.empty() || job.name.find('/') != std::string::npos)
    throw ConfigError(nm ? nm->file : path, "job.name", "must be a non-empty name without '/'");
  if (const IniEntry* e = doc.Find("job", "description")) job.description = e->value;
  if (const IniEntry* e = doc.Find("job", "seed"))
    job.seed = PositiveInteger(*e, "job.seed", 0, 1.8e19);
  if (const IniEntry* e = doc.Find("job", "max_points"))
    job.max_points = PositiveInteger(*e, "job.max_points", 1, 1e12);
  if (const IniEntry* e = doc.Find("job", "max_result_bytes"))
    job.max_result_bytes = PositiveInteger(*e, "job.max_result_bytes", 1, 1.8e19);
  if (const IniEntry* e = doc.Find("job", "chunk")) {
    job.chunk = PositiveInteger(*e, "job.chunk", 1, 1e6);
    job.chunk_given = true;
  }
  if (const IniEntry* e = doc.Find("job", "journal_sync_seconds"))
    job.journal_sync_seconds = PositiveSeconds(*e, "job.journal_sync_seconds");
  if (const IniEntry* e = doc.Find("job", "snapshot_seconds"))
    job.snapshot_seconds = PositiveSeconds(*e, "job.snapshot_seconds");
  job.output = "results/" + job.name + ".h5";
  if (const IniEntry* e = doc.Find("job", "output")) {
    if (e->value.empty())
      throw ConfigError(e->file, "job.output",
                        "empty; give a file name (default results/<name>.h5)");
    job.output = e->value;
  }

  // [model]
  const IniEntry* mn = doc.Find("model", "name");
  if (!mn) throw ConfigError(path, "model.name", "missing required key (the model kind)");
  job.model = packages::FindModel(mn->value);
  if (!job.model) {
    std::string names;
    for (const auto& m : packages::Models()) names += (names.empty() ? "" : ", ") + m.name();
    throw ConfigError(mn->file, "model.name",
                      "'" + mn->value + "' is not a model; one of {" + names + "}");
  }
  // The pairing, from what the analysis declares it needs (capabilities, standard outputs,
  // its owning package) against what the model declares.
  const std::string why = packages::Incompatibility(*job.analysis, *job.model);
  if (!why.empty())
    throw ConfigError(an->file, "job.analysis",
                      "analysis " + job.analysis->name + " does not work with model " +
                          job.model->name() + " (" + why + "); models that qualify: {" +
                          packages::ModelsFor(*job.analysis) + "}");

  // [grid]
  const IniEntry* gm = doc.Find("grid", "mode");
  job.grid.mode = gm ? ParseGridMode(gm->file, gm->value) : GridMode::kCartesian;
  job.grid.seed = job.seed;
  const ParamTable analysis_table = job.analysis->params(*job.model);
  std::map<std::string, double> model_first, analysis_first, integrator_first;
  // The table an axis' key belongs to ([integrator] keys are axes too: a tolerance study).
  auto table_of = [&](const std::string& section) -> const ParamTable* {
    if (section == "model") return &job.model->params;
    if (section == "analysis") return &analysis_table;
    if (section == "integrator") return &hybrid::IntegratorOptions::Table();
    return nullptr;
  };
  for (const IniEntry* e : doc.Section("grid")) {
    if (e->key == "mode") continue;
    if (e->key == "samples") {
      if (job.grid.mode != GridMode::kRandom)
        throw ConfigError(e->file, "grid.samples", "only used with mode = random");
      job.grid.samples = PositiveInteger(*e, "grid.samples", 1, 1e12);
      continue;
    }
    // The key first (its spec says whether the axis lists numbers or choice names).
    const size_t dot = e->key.find('.');
    const std::string section = dot == std::string::npos ? "" : e->key.substr(0, dot);
    const std::string name = dot == std::string::npos ? "" : e->key.substr(dot + 1);
    const ParamTable* table = table_of(section);
    const ParamSpec* spec = table ? FindParam(*table, name) : nullptr;
    const bool enumerated = spec && !spec->choices.empty();
    // Counted, not materialised: a linspace's values are allocated only once the whole job's
    // size has been checked (below), so linspace(a, b, 1e9) costs nothing before its refusal.
    Axis a = enumerated
                 ? ChoiceAxis(*e, *spec, job.grid.mode)
                 : ParseAxis(e->file, e->key, e->value, job.grid.mode, job.max_points, false);
    if (!spec || a.name == "name")
      throw ConfigError(e->file, "grid." + e->key,
                        "'" + a.section + "." + a.name + "' is not a key of [" + a.section + "]");
    const std::string bad_unit =
        enumerated
            ? ""
            : UnitProblem(a.unit, *spec, UnitsFor(*spec, *table, doc, section, job.model->state()));
    if (!bad_unit.empty()) throw ConfigError(e->file, "grid." + e->key, bad_unit);
    // The end points now (they stand in for the key below); every value once materialised.
    if (a.lazy_n)
      for (double v : {a.First(), a.Last()}) {
        std::string why = spec->Check(v);
        if (!why.empty()) throw ConfigError(e->file, "grid." + e->key, "axis value " + why);
      }
    for (double v : a.values) {
      std::string why = spec->Check(v);
      if (!why.empty()) throw ConfigError(e->file, "grid." + e->key, "axis value " + why);
    }
    if (job.grid.mode == GridMode::kRandom) {
      for (double v : {a.lo, a.hi}) {
        std::string why = spec->Check(v);
        if (!why.empty()) throw ConfigError(e->file, "grid." + e->key, "uniform bound " + why);
      }
    }
    for (const Axis& b : job.grid.axes)
      if (b.key == a.key) throw ConfigError(e->file, "grid." + e->key, "duplicate axis");
    const double first = job.grid.mode == GridMode::kRandom ? a.lo : a.First();
    (a.section == "model"      ? model_first
     : a.section == "analysis" ? analysis_first
                               : integrator_first)[a.name] = first;
    job.grid.axes.push_back(std::move(a));
  }
  if (job.grid.mode == GridMode::kRandom && job.grid.samples == 0)
    throw ConfigError(path, "grid.samples", "random mode needs samples = N (N >= 1)");
  if (job.grid.mode == GridMode::kZip)
    for (const Axis& a : job.grid.axes)
      if (a.Count() != job.grid.axes.front().Count())
        throw ConfigError(path, "grid." + a.key, "zip mode needs lists of equal length");
  if (job.grid.mode != GridMode::kCartesian && job.grid.axes.empty())
    throw ConfigError(path, "grid.mode", "zip and random modes need at least one axis");
  try {
    job.grid.Size();
  } catch (const ConfigError&) {
    throw ConfigError(path, "grid", "the axes' lengths multiply to more than 2^64 points");
  }
  if (job.grid.Size() == 0) throw ConfigError(path, "grid", "the grid is empty");
  if (job.grid.Size() > job.max_points)
    throw ConfigError(path, "grid",
                      "the grid has " + std::to_string(job.grid.Size()) +
                          " points, more than job.max_points = " + std::to_string(job.max_points));

  // [model], [analysis], [integrator] against their tables.
  job.model_params = ResolveSection(doc, "model", job.model->params, {"name"}, model_first, path,
                                    job.model->state());
  job.analysis_params =
      ResolveSection(doc, "analysis", analysis_table, {}, analysis_first, path, job.model->state());
  job.integrator_params = ResolveSection(doc, "integrator", hybrid::IntegratorOptions::Table(), {},
                                         integrator_first, path, job.model->state());
  job.integrator = hybrid::IntegratorOptions::FromParams(job.integrator_params);

  // The model and analysis must accept the base point (catches invalid combinations now).
  std::unique_ptr<models::Model> probe = MakeModel(job, job.model_params);
  const std::unique_ptr<analyses::Analysis> base =
      job.analysis->make(job.analysis_params, *probe, path);
  // The size of the result before any of it exists (the grid's values included): refused here
  // with exit 2, not as std::bad_alloc hours into a run. Then the values are materialised.
  CheckResultSize(&job, base->Fields(), path);
  for (Axis& a : job.grid.axes) {
    if (!a.lazy_n) continue;
    a.Materialise();
    const ParamSpec* spec = FindParam(*table_of(a.section), a.name);
    for (double v : a.values)
      if (std::string why = spec->Check(v); !why.empty())
        throw ConfigError(path, "grid." + a.key, "axis value " + why);
  }
  job.grid.Expand();
  if (job.analysis->check_grid) {
    // What the analysis may need of the grid's fastest axis (stability's boundaries).
    analyses::FastAxis fast;
    fast.cartesian = job.grid.mode == GridMode::kCartesian;
    auto numeric = [&](const Axis& a) {
      const ParamSpec* spec =
          a.section == "integrator" ? nullptr : FindParam(*table_of(a.section), a.name);
      return spec && spec->choices.empty() && !spec->integer;
    };
    const auto& axes = job.grid.axes;
    if (!axes.empty()) {
      fast.key = axes.back().key;
      fast.numeric = numeric(axes.back());
    }
    if (axes.size() >= 2) {
      fast.cross_key = axes[axes.size() - 2].key;
      fast.cross_numeric = numeric(axes[axes.size() - 2]);
    }
    job.analysis->check_grid(job.analysis_params, fast, path);
  }
  // An analysis is built once per job and its fields are laid out from the [analysis] values,
  // so no [analysis] axis value may need larger fields (a longer history, say) than those: an
  // analysis that supports such an axis treats the [analysis] value as the capacity.
  auto fits = [](const std::vector<analyses::FieldSpec>& f,
                 const std::vector<analyses::FieldSpec>& cap) {
    if (f.size() != cap.size()) return false;
    for (size_t k = 0; k < f.size(); ++k) {
      if (f[k].name != cap[k].name || f[k].shape.size() != cap[k].shape.size()) return false;
      for (size_t d = 0; d < f[k].shape.size(); ++d)
        if (f[k].shape[d] > cap[k].shape[d]) return false;
    }
    return true;
  };
  for (const Axis& a : job.grid.axes) {
    if (a.section != "analysis") continue;
    // A numeric axis at its extremes (field sizes grow with a length key: two builds per axis
    // at load, whatever its length); an enumerated one at every choice it lists.
    std::vector<double> values = {a.lo, a.hi};
    if (!a.labels.empty())
      values = a.values;
    else if (job.grid.mode != GridMode::kRandom)
      values = {*std::min_element(a.values.begin(), a.values.end()),
                *std::max_element(a.values.begin(), a.values.end())};
    for (double v : values) {
      ParamSet p = job.analysis_params;
      p.Set(a.name, v);
      if (!fits(job.analysis->make(p, *probe, path)->Fields(), base->Fields()))
        throw ConfigError(path, "grid." + a.key,
                          "value " + Num17(v) +
                              " needs larger result fields than the [analysis] "
                              "value " +
                              Num17(job.analysis_params.Get(a.name)) +
                              " lays out (once per job); set [analysis] " + a.name +
                              " to at least the largest axis value, or run one job per value");
    }
  }

  // Identity.
  std::vector<std::string> lines;
  lines.push_back("job.name = " + job.name);
  lines.push_back("job.analysis = " + job.analysis->name);
  lines.push_back("job.seed = " + std::to_string(job.seed));
  lines.push_back("model.name = " + job.model->name());
  auto add = [&](const std::string& sec, const ParamSet& ps,
                 const std::set<std::string>& axis_keys) {
    for (const auto& [k, v] : ps.values())
      if (!axis_keys.count(k)) lines.push_back(sec + "." + k + " = " + Num17(v));
  };
  std::set<std::string> m_axes, a_axes, i_axes;
  for (const Axis& a : job.grid.axes)
    (a.section == "model" ? m_axes : a.section == "analysis" ? a_axes : i_axes).insert(a.name);
  add("model", job.model_params, m_axes);
  add("analysis", job.analysis_params, a_axes);
  // wall_time_max decides whether a point is computed, never what it computes: a run-time
  // knob (raise it and --retry-failed to compute what it cut), like [job] chunk.
  i_axes.insert("wall_time_max");
  add("integrator", job.integrator_params, i_axes);
  lines.push_back("grid.mode = " + std::string(job.grid.mode == GridMode::kCartesian ? "cartesian"
                                               : job.grid.mode == GridMode::kZip     ? "zip"
                                                                                     : "random"));
  if (job.grid.mode == GridMode::kRandom)
    lines.push_back("grid.samples = " + std::to_string(job.grid.samples));
  for (size_t i = 0; i < job.grid.axes.size(); ++i)
    lines.push_back("grid.axis" + std::to_string(i) + " = " + job.grid.axes[i].key + " = " +
                    job.grid.axes[i].spec);
  std::sort(lines.begin(), lines.end());
  for (const std::string& l : lines) job.canonical += l + "\n";
  job.hash = Fnv1a64Hex(job.canonical);
  return job;
}

std::unique_ptr<models::Model> MakeModel(const JobSpec& job, const ParamSet& model_params) {
  return job.model->make(model_params, job.integrator, job.file);
}

std::unique_ptr<models::Model> MakeModel(const JobSpec& job, const ParamSet& model_params,
                                         const hybrid::IntegratorOptions& integrator) {
  return job.model->make(model_params, integrator, job.file);
}

}  // namespace hopstab::jobs
