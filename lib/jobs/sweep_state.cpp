#include "jobs/sweep_state.hpp"

#include <sys/mman.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <new>
#include <stdexcept>
#include <vector>

#include "common/errors.hpp"
#include "common/status.hpp"
#include "io/journal.hpp"
#include "jobs/journal_values.hpp"

namespace hopstab::jobs {
namespace fs = std::filesystem;

io::ResultLayout LayoutFor(const JobSpec& job, std::uint64_t shard_index,
                           std::uint64_t shard_count) {
  io::ResultLayout L;
  L.job_name = job.name;
  L.analysis = job.analysis->name;
  L.model = job.model->name();
  L.job_hash = job.hash;
  L.description = job.description;
  L.canonical = job.canonical;
  for (const IniSource& s : job.doc.sources) L.sources += "### " + s.path + "\n" + s.text + "\n";
  for (const std::string& o : job.doc.overrides) L.overrides += o + "\n";
  L.grid_mode = job.grid.mode == GridMode::kCartesian ? "cartesian"
                : job.grid.mode == GridMode::kZip     ? "zip"
                                                      : "random";
  L.shape = job.grid.Shape();
  for (const Axis& a : job.grid.axes) {
    io::AxisLayout ax;
    ax.key = a.key;
    ax.name = a.name;
    for (const Axis& b : job.grid.axes)
      if (&b != &a && b.name == a.name) ax.name = a.section + "_" + a.name;
    const ParamTable table = a.section == "model"        ? job.model->params
                             : a.section == "integrator" ? hybrid::IntegratorOptions::Table()
                                                         : job.analysis->params(*job.model);
    const ParamSpec* spec = FindParam(table, a.name);
    ax.units = spec ? spec->unit : "";
    ax.written_unit = a.unit;
    ax.written_factor = a.factor;
    ax.spec = a.spec;
    ax.values = a.values;
    ax.labels = a.labels;
    L.axes.push_back(std::move(ax));
  }
  auto probe = MakeModel(job, job.model_params);
  auto analysis = job.analysis->make(job.analysis_params, *probe, job.file);
  // Fields as declared, the run-dependent ones (stored under /timings) last: that is their
  // order in the file, so the payload order is the same in the journal, in memory and on
  // disk (RunJob reorders each point's payload from the analysis' order).
  for (const bool run_dependent : {false, true})
    for (const analyses::FieldSpec& f : analysis->Fields()) {
      if (f.run_dependent != run_dependent) continue;
      io::FieldLayout fl;
      fl.name = f.name;
      fl.units = f.units;
      fl.doc = f.doc;
      for (size_t d : f.shape) fl.shape.push_back(d);
      fl.dims = f.dims;
      fl.labels = f.labels;
      fl.run_dependent = f.run_dependent;
      L.fields.push_back(fl);
    }
  L.options["model"] = job.model_params.values();
  L.options["analysis"] = job.analysis_params.values();
  L.options["integrator"] = job.integrator_params.values();
  L.options["integrator"].erase("wall_time_max");  // a run-time knob: /provenance has it
  L.shard_index = shard_index;
  L.shard_count = shard_count;
  // An analysis whose fields cannot form one dataset is a programming error, not a bad job.
  if (const std::string bad = io::CheckLayout(L); !bad.empty())
    throw std::logic_error("analysis " + L.analysis + " on model " + L.model + ": " + bad);
  return L;
}

namespace {
// Large result arrays (a 1000 x 1000 map: 113 MB) are first touched by their NaN fill
// (EmptyData) or by the workers (ZeroedArray): with 4 kB pages that was one page fault per
// 4 kB, about 20 % of a short big run's whole time on this VM (perf). Transparent huge pages
// are "madvise" here, so ask for them on the untouched allocation (a hint: ignored where
// unsupported).
void AdviseHugePages(void* p, size_t bytes) {
  constexpr std::uintptr_t kHuge = std::uintptr_t(2) << 20;
  if (bytes < 2 * kHuge) return;
  const std::uintptr_t a = (reinterpret_cast<std::uintptr_t>(p) + kHuge - 1) & ~(kHuge - 1);
  const std::uintptr_t e = (reinterpret_cast<std::uintptr_t>(p) + bytes) & ~(kHuge - 1);
  if (e > a) madvise(reinterpret_cast<void*>(a), e - a, MADV_HUGEPAGE);
}
}  // namespace

std::vector<std::int8_t> EmptyStatus(const io::ResultLayout& L) {
  const std::uint64_t n = L.points();
  std::vector<std::int8_t> status(n, std::int8_t(Outcome::kPending));
  if (L.shard_count)
    for (std::uint64_t i = 0; i < n; ++i)
      if (!InShard(i, L.shard_index, L.shard_count)) status[i] = std::int8_t(Outcome::kNotInShard);
  return status;
}

ZeroedArray::ZeroedArray(std::uint64_t n) : bytes_(std::max<std::uint64_t>(1, n) * sizeof(double)) {
  // Anonymous memory reads as zeros by the kernel's guarantee, page by page as it is first
  // touched: no fill pass, and no indeterminate values for a copy to read.
  void* p = mmap(nullptr, bytes_, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (p == MAP_FAILED) throw std::bad_alloc();
  AdviseHugePages(p, bytes_);
  data_ = static_cast<double*>(p);
}

ZeroedArray::~ZeroedArray() {
  if (data_) munmap(data_, bytes_);
}

io::ResultData EmptyData(const io::ResultLayout& L) {
  io::ResultData D;
  const std::uint64_t n = L.points();
  D.status = EmptyStatus(L);
  for (const io::FieldLayout& f : L.fields) {
    std::vector<double>& v = D.fields.emplace_back();
    v.reserve(n * f.size());
    AdviseHugePages(v.data(), v.capacity() * sizeof(double));
    v.assign(n * f.size(), std::numeric_limits<double>::quiet_NaN());
  }
  return D;
}

void ApplyRecord(const io::ResultLayout& L, std::uint64_t index, std::int32_t status,
                 const double* payload, std::int8_t* status_array, double* const* fields) {
  status_array[index] = std::int8_t(status);
  const double* p = payload;
  for (size_t k = 0; k < L.fields.size(); ++k) {
    const std::uint64_t sz = L.fields[k].size();
    std::copy(p, p + sz, fields[k] + index * sz);
    p += sz;
  }
}

void ApplyRecord(const io::ResultLayout& L, std::uint64_t index, std::int32_t status,
                 const double* payload, io::ResultData* D) {
  D->status[index] = std::int8_t(status);
  const double* p = payload;
  for (size_t k = 0; k < L.fields.size(); ++k) {
    const std::uint64_t sz = L.fields[k].size();
    std::copy(p, p + sz, D->fields[k].begin() + std::ptrdiff_t(index * sz));
    p += sz;
  }
}

std::map<int, std::uint64_t> CountStatus(const std::vector<std::int8_t>& status) {
  std::map<int, std::uint64_t> c;
  for (std::int8_t s : status) ++c[s];
  return c;
}

bool LoadSweep(const std::string& path, io::ResultLayout* L, io::ResultData* D,
               io::Provenance* prov, std::uint64_t* journal_records) {
  OutputPaths paths(path);
  // The journal first, then the snapshot: a run may write a snapshot and drop the journal's
  // records it holds between the two reads. Read the other way round (old snapshot, then the
  // shortened journal) the points of the dropped records were lost and two `status` calls
  // during a run could count fewer points done the second time. Read this way the snapshot is
  // at least as new as the journal, and everything persisted when the journal was read is in
  // one of them, so counts never go backwards between calls.
  io::JournalHeader h;
  std::vector<std::uint64_t> index;
  std::vector<std::int32_t> status;
  std::vector<double> payloads;
  std::vector<JournalReference> refs;  // a journal of references: values resolved below
  const bool have_journal = fs::exists(paths.journal) &&
                            io::ReadJournal(paths.journal, &h, [&](const io::JournalRecord& r) {
                              if (!r.payload) {
                                refs.push_back({r.index, r.status, r.crc});
                                return;
                              }
                              index.push_back(r.index);
                              status.push_back(r.status);
                              payloads.insert(payloads.end(), r.payload, r.payload + h.payload);
                            });
  const ValuesFile values(paths.journal, h);  // before the snapshot: see ValuesFile
  const bool have_h5 = fs::exists(paths.h5);
  if (have_h5) io::ReadResultFile(paths.h5, L, D, prov, true);
  std::uint64_t n = 0;
  // Another job's journal, or records of another size than this file's fields (another
  // hopstab's or a damaged journal): applying one would read past its payload.
  if (have_h5 && have_journal && h.job_hash == L->job_hash && h.payload == L->payload() &&
      h.points == L->points()) {
    auto apply = [&](std::uint64_t i, std::int32_t st, const double* payload) {
      if (i >= L->points()) return;
      // A record the snapshot already holds (written since the journal was read) is not new.
      n += D->status[i] != st;
      ApplyRecord(*L, i, st, payload, D);
    };
    for (size_t k = 0; k < index.size(); ++k)
      apply(index[k], status[k], payloads.data() + k * h.payload);
    // The values of references, from the file they name (read now: it is at least as new as
    // the records, its values being written before them), applied as they are read.
    ResolveReferences(values, h, *L, std::move(refs), apply);
  }
  if (journal_records) *journal_records = n;
  return have_h5;
}

}  // namespace hopstab::jobs
