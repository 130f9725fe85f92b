#include "io/result_file.hpp"

#include <fcntl.h>
#include <hdf5.h>
#include <hdf5_hl.h>
#include <sys/resource.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <stdexcept>

#include "common/errors.hpp"
#include "common/status.hpp"
#include "io/file_seal.hpp"
#include "io/hdf5_cause.hpp"
#include "io/side_files.hpp"

namespace hopstab::io {
namespace {
namespace fs = std::filesystem;

constexpr const char* kFormat = "hopstab-result";

// The system's reason for the HDF5 call that has just failed, as " (reason)", or "".
std::string SystemCause() {
  const std::string cause = Hdf5SystemCause();
  return cause.empty() ? "" : " (" + cause + ")";
}

// The first failed close of a handle on this thread since CloseWritten began its write.
// Closing a dataset writes the raw data HDF5 still buffers for it (a small dataset's whole
// data sits in its sieve buffer until then), so a full disk may first show there; a file whose
// statuses or coordinates were never written must not be sealed and installed.
thread_local std::string t_close_failure;

// RAII for HDF5 ids. A failed close is kept for CloseWritten (a destructor cannot throw).
struct Id {
  hid_t id = -1;
  herr_t (*close)(hid_t) = nullptr;
  Id(hid_t i, herr_t (*c)(hid_t)) : id(i), close(c) {}
  ~Id() {
    if (id < 0 || !close) return;
    std::string name;
    if (H5Iget_type(id) == H5I_DATASET) {
      char buf[256] = "";
      if (H5Iget_name(id, buf, sizeof buf) > 0) name = buf;
    }
    if (close(id) < 0 && t_close_failure.empty())
      t_close_failure = "HDF5 error: close " + (name.empty() ? std::string("an object") : name) +
                        " (its buffered data could not be written)" + SystemCause();
  }
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  operator hid_t() const { return id; }
};

void Check(herr_t e, const std::string& what) {
  if (e < 0) throw RuntimeFailure("HDF5 error: " + what + SystemCause());
}
hid_t CheckId(hid_t id, const std::string& what) {
  if (id < 0) throw RuntimeFailure("HDF5 error: " + what + SystemCause());
  return id;
}

void StringAttr(hid_t obj, const char* name, const std::string& v) {
  Id type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type, H5T_VARIABLE);
  H5Tset_cset(type, H5T_CSET_UTF8);
  Id space(H5Screate(H5S_SCALAR), H5Sclose);
  Id a(CheckId(H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT), name), H5Aclose);
  const char* p = v.c_str();
  Check(H5Awrite(a, type, &p), name);
}
void DoubleAttr(hid_t obj, const char* name, double v) {
  Id space(H5Screate(H5S_SCALAR), H5Sclose);
  Id a(CheckId(H5Acreate2(obj, name, H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT), name),
       H5Aclose);
  Check(H5Awrite(a, H5T_NATIVE_DOUBLE, &v), name);
}
void IntAttr(hid_t obj, const char* name, long long v) {
  Id space(H5Screate(H5S_SCALAR), H5Sclose);
  Id a(CheckId(H5Acreate2(obj, name, H5T_STD_I64LE, space, H5P_DEFAULT, H5P_DEFAULT), name),
       H5Aclose);
  Check(H5Awrite(a, H5T_NATIVE_LLONG, &v), name);
}
void StringListAttr(hid_t obj, const char* name, const std::vector<std::string>& v) {
  Id type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type, H5T_VARIABLE);
  hsize_t n = v.size();
  Id space(H5Screate_simple(1, &n, nullptr), H5Sclose);
  Id a(CheckId(H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT), name), H5Aclose);
  std::vector<const char*> p;
  for (const auto& s : v) p.push_back(s.c_str());
  Check(H5Awrite(a, type, p.data()), name);
}
void IntListAttr(hid_t obj, const char* name, const std::vector<long long>& v) {
  hsize_t n = v.size();
  Id space(H5Screate_simple(1, &n, nullptr), H5Sclose);
  Id a(CheckId(H5Acreate2(obj, name, H5T_STD_I64LE, space, H5P_DEFAULT, H5P_DEFAULT), name),
       H5Aclose);
  Check(H5Awrite(a, H5T_NATIVE_LLONG, v.data()), name);
}

hid_t CreateGroup(hid_t parent, const char* name) {
  // Track creation order so readers list axes and fields in the order they were written.
  Id gcpl(H5Pcreate(H5P_GROUP_CREATE), H5Pclose);
  H5Pset_link_creation_order(gcpl, H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED);
  return CheckId(H5Gcreate2(parent, name, H5P_DEFAULT, gcpl, H5P_DEFAULT), name);
}

// Creates a dataset with a fill value (what a reader sees where nothing was written) and
// writes `data` unless it is null: an all-pending snapshot then allocates no storage at all.
// `allocate_only`: the storage is allocated now, contiguous and unwritten (not even the fill),
// for a ResultImage to write in place (its offset: H5Dget_offset).
hid_t WriteDataset(hid_t loc, const std::string& name, hid_t file_type, hid_t mem_type,
                   const std::vector<hsize_t>& dims, const void* data, const void* fill,
                   bool allocate_only = false) {
  Id space(H5Screate_simple(int(dims.size()), dims.data(), nullptr), H5Sclose);
  Id dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  if (fill) Check(H5Pset_fill_value(dcpl, mem_type, fill), "fill value " + name);
  if (allocate_only) {
    Check(H5Pset_layout(dcpl, H5D_CONTIGUOUS), "layout " + name);
    Check(H5Pset_alloc_time(dcpl, H5D_ALLOC_TIME_EARLY), "allocation time " + name);
    Check(H5Pset_fill_time(dcpl, H5D_FILL_TIME_NEVER), "fill time " + name);
  }
  hid_t d = CheckId(H5Dcreate2(loc, name.c_str(), file_type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT),
                    name);
  if (data && H5Dwrite(d, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0) {
    const std::string cause = SystemCause();
    H5Dclose(d);
    throw RuntimeFailure("HDF5 error: write " + name + cause);
  }
  return d;
}

// What WriteContent writes: the whole file, or a ResultImage's skeleton (io/result_image.hpp):
// every field dataset allocated and left unwritten, its raw-data offset noted in
// `field_offsets`, and no /provenance (CompleteSkeleton adds it).
struct Content {
  bool skeleton = false;
  std::vector<std::uint64_t>* field_offsets = nullptr;
};

void WriteContent(hid_t f, const ResultLayout& L, const ResultData& D, const Provenance& P,
                  const Content& what);
void WriteProvenance(hid_t f, const ResultLayout& L, const Provenance& P);

// The coordinates of one field group (/results or /timings), written into the group itself:
// the grid's dimension scales (cartesian: one per axis, with its values; zip / random: the
// scale `point` = 0..n-1 and each axis as a [point] variable named in every field's
// `coordinates` attribute, the CF way xarray reads), and one 0..n-1 scale per trailing
// dimension of the group's fields (with the dimension's `labels` where it has them).
class GroupCoordinates {
 public:
  GroupCoordinates(hid_t group, const ResultLayout& L,
                   const std::vector<const FieldLayout*>& fields) {
    const bool cartesian = L.grid_mode == "cartesian" && !L.axes.empty();
    if (L.shape.empty()) return;
    if (cartesian) {
      for (const AxisLayout& ax : L.axes) grid_.push_back(Axis(group, ax, -1));
    } else {
      const hid_t point = IndexScale(group, "point", L.points(), {});
      StringAttr(point, "doc", "grid point index (a zip or random grid has one dimension)");
      grid_.push_back(point);
      for (const AxisLayout& ax : L.axes) {
        Axis(group, ax, point);
        coordinates_ += (coordinates_.empty() ? "" : " ") + ax.name;
      }
    }
    for (const FieldLayout* fl : fields)
      for (size_t k = 0; k < fl->shape.size(); ++k) {
        const std::string name = TrailingDimName(*fl, k);
        if (trailing_.count(name)) continue;
        const std::vector<std::string> none;
        const auto& labels = k < fl->labels.size() ? fl->labels[k] : none;
        trailing_[name] = IndexScale(group, name, fl->shape[k], labels);
      }
  }
  // Attaches the group's scales to a field (null: the status dataset, grid dims only).
  void Attach(hid_t d, const FieldLayout* fl) const {
    for (size_t i = 0; i < grid_.size(); ++i)
      Check(H5DSattach_scale(d, grid_[i], unsigned(i)), "attach scale");
    if (fl)
      for (size_t k = 0; k < fl->shape.size(); ++k)
        Check(
            H5DSattach_scale(d, trailing_.at(TrailingDimName(*fl, k)), unsigned(grid_.size() + k)),
            "attach scale " + TrailingDimName(*fl, k));
    if (!coordinates_.empty()) StringAttr(d, "coordinates", coordinates_);
  }

 private:
  // A grid axis: its own dimension scale (point < 0) or a variable along `point`.
  hid_t Axis(hid_t group, const AxisLayout& ax, hid_t point) {
    const hid_t d = Keep(WriteDataset(group, ax.name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE,
                                      {hsize_t(ax.values.size())}, ax.values.data(), nullptr));
    StringAttr(d, "units", ax.units);
    StringAttr(d, "key", ax.key);
    if (!ax.labels.empty()) StringListAttr(d, "labels", ax.labels);
    if (point < 0)
      Check(H5DSset_scale(d, ax.name.c_str()), "set scale " + ax.name);
    else
      Check(H5DSattach_scale(d, point, 0), "attach scale point to " + ax.name);
    return d;
  }
  hid_t IndexScale(hid_t group, const std::string& name, std::uint64_t n,
                   const std::vector<std::string>& labels) {
    std::vector<long long> idx(n);
    for (std::uint64_t i = 0; i < n; ++i) idx[i] = (long long)i;
    const hid_t d = Keep(WriteDataset(group, name, H5T_STD_I64LE, H5T_NATIVE_LLONG, {hsize_t(n)},
                                      idx.data(), nullptr));
    StringAttr(d, "units", "1");
    if (!labels.empty()) StringListAttr(d, "labels", labels);
    Check(H5DSset_scale(d, name.c_str()), "set scale " + name);
    return d;
  }
  hid_t Keep(hid_t d) {
    keep_.emplace_back(new Id(d, H5Dclose));
    return d;
  }
  std::vector<hid_t> grid_;
  std::map<std::string, hid_t> trailing_;
  std::string coordinates_;
  std::vector<std::unique_ptr<Id>> keep_;
};

// Set when HDF5 could not close a file it was writing (an I/O error during its final flush):
// the library still holds that file, and its exit-time clean-up would crash on it.
bool g_hdf5_file_left_open = false;

bool AnyComputed(const ResultData& D) {
  for (std::int8_t st : D.status)
    if (!NeverComputed(Outcome(st))) return true;
  return false;
}

// Writes the HDF5 file at `path` through the sec2 (POSIX) driver, straight from the result
// arrays: no in-memory image, so a write needs no memory beyond the arrays themselves.
hid_t FileAccess() {
  const hid_t fapl = CheckId(H5Pcreate(H5P_FILE_ACCESS), "file access list");
  if (H5Pset_fapl_sec2(fapl) < 0 ||
      // Strong close: a failed write must not leave datasets or groups holding the file open.
      H5Pset_fclose_degree(fapl, H5F_CLOSE_STRONG) < 0) {
    H5Pclose(fapl);
    throw RuntimeFailure("HDF5 error: file access list");
  }
  return fapl;
}

// Flushes and closes `f` (after `write` ran on it, closing every handle it opened), keeping
// the first failure, a failed close of one of those handles included.
void CloseWritten(hid_t f, const std::function<void()>& write) {
  std::string failure;
  t_close_failure.clear();
  try {
    write();
    if (!t_close_failure.empty()) throw RuntimeFailure(t_close_failure);
    Check(H5Fflush(f, H5F_SCOPE_GLOBAL), "flush");
  } catch (const RuntimeFailure& e) {
    failure = e.what();
  }
  if (H5Fclose(f) < 0) {
    g_hdf5_file_left_open = true;
    if (failure.empty()) failure = "HDF5 error: close" + SystemCause();
  }
  if (!failure.empty()) throw RuntimeFailure(failure);
}

void WriteHdf5(const std::string& path, const ResultLayout& L, const ResultData& D,
               const Provenance& P, const Content& what) {
  Id fapl(FileAccess(), H5Pclose);
  Id fcpl(H5Pcreate(H5P_FILE_CREATE), H5Pclose);
  H5Pset_link_creation_order(fcpl, H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED);
  // The user block holds the file's seal (io/file_seal.hpp), written once HDF5 has closed it.
  Check(H5Pset_userblock(fcpl, kSealBytes), "user block");
  const hid_t f = CheckId(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, fcpl, fapl), "create " + path);
  CloseWritten(f, [&] { WriteContent(f, L, D, P, what); });
}

void WriteContent(hid_t f, const ResultLayout& L, const ResultData& D, const Provenance& P,
                  const Content& what) {
  StringAttr(f, "format", kFormat);
  IntAttr(f, "format_version", kResultFormatVersion);
  StringAttr(f, "job_name", L.job_name);
  StringAttr(f, "analysis", L.analysis);
  StringAttr(f, "model", L.model);
  StringAttr(f, "job_hash", L.job_hash);
  StringAttr(f, "description", L.description);
  StringAttr(f, "grid_mode", L.grid_mode);
  IntAttr(f, "shard_index", (long long)L.shard_index);
  IntAttr(f, "shard_count", (long long)L.shard_count);

  {
    Id job(CreateGroup(f, "job"), H5Gclose);
    StringAttr(job, "canonical", L.canonical);
    StringAttr(job, "hash", L.job_hash);
  }

  std::vector<hsize_t> gshape(L.shape.begin(), L.shape.end());
  const std::uint64_t np = L.points();

  // Grid axes, as dimension scales.
  Id grid(CreateGroup(f, "grid"), H5Gclose);
  std::vector<hid_t> scales;  // per result dim 0..rank-1: scales to attach
  std::vector<int> scale_dim;
  std::vector<std::unique_ptr<Id>> keep;
  if (L.grid_mode != "cartesian" || L.axes.empty()) {
    std::vector<double> idx(np);
    for (std::uint64_t i = 0; i < np; ++i) idx[i] = double(i);
    hid_t d = WriteDataset(grid, "index", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {hsize_t(np)},
                           idx.data(), nullptr);
    keep.emplace_back(new Id(d, H5Dclose));
    StringAttr(d, "units", "1");
    StringAttr(d, "key", "index");
    Check(H5DSset_scale(d, "index"), "set scale index");
    scales.push_back(d);
    scale_dim.push_back(0);
  }
  for (size_t a = 0; a < L.axes.size(); ++a) {
    const AxisLayout& ax = L.axes[a];
    hid_t d = WriteDataset(grid, ax.name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE,
                           {hsize_t(ax.values.size())}, ax.values.data(), nullptr);
    keep.emplace_back(new Id(d, H5Dclose));
    StringAttr(d, "units", ax.units);
    StringAttr(d, "key", ax.key);
    StringAttr(d, "spec", ax.spec);
    StringAttr(d, "written_unit", ax.written_unit);
    if (!ax.labels.empty()) StringListAttr(d, "labels", ax.labels);
    DoubleAttr(d, "written_factor", ax.written_factor);
    Check(H5DSset_scale(d, ax.name.c_str()), "set scale " + ax.name);
    scales.push_back(d);
    scale_dim.push_back(L.grid_mode == "cartesian" ? int(a) : 0);
  }

  // /results (and /timings for run-dependent fields) carry their own coordinates, so each
  // opens in xarray as one dataset (docs/CONTRACTS.md "Result files"). The /grid scales are
  // attached first (h5py readers take dims[d][0]), the group's own last (netCDF readers take
  // the last scale of a dimension).
  const bool any_computed = !what.skeleton && AnyComputed(D);
  if (any_computed && D.fields.size() != L.fields.size())
    throw std::logic_error("result data of " + L.analysis + " holds no field arrays");
  auto write_fields = [&](hid_t group, bool run_dependent) {
    std::vector<const FieldLayout*> fields;
    for (const FieldLayout& fl : L.fields)
      if (fl.run_dependent == run_dependent) fields.push_back(&fl);
    const GroupCoordinates coords(group, L, fields);
    auto attach = [&](hid_t d, const FieldLayout* fl) {
      for (size_t i = 0; i < scales.size(); ++i)
        Check(H5DSattach_scale(d, scales[i], unsigned(scale_dim[i])), "attach scale");
      coords.Attach(d, fl);
    };
    if (!run_dependent) {
      const std::int8_t pending = std::int8_t(Outcome::kPending);
      hid_t d = WriteDataset(group, "status", H5T_STD_I8LE, H5T_NATIVE_INT8, gshape,
                             D.status.data(), &pending);
      Id keep_d(d, H5Dclose);
      StringAttr(d, "units", "1");
      StringAttr(d, "doc", "per-point outcome code; see reason_codes / reason_names");
      std::vector<long long> codes;
      std::vector<std::string> names, docs;
      for (Outcome o : AllOutcomes()) {
        codes.push_back(int(o));
        names.push_back(OutcomeName(o));
        docs.push_back(OutcomeDescription(o));
      }
      IntListAttr(d, "reason_codes", codes);
      StringListAttr(d, "reason_names", names);
      StringListAttr(d, "reason_descriptions", docs);
      attach(d, nullptr);
    }
    for (size_t k = 0; k < L.fields.size(); ++k) {
      const FieldLayout& fl = L.fields[k];
      if (fl.run_dependent != run_dependent) continue;
      std::vector<hsize_t> dims = gshape;
      for (auto s : fl.shape) dims.push_back(hsize_t(s));
      const double nan = std::numeric_limits<double>::quiet_NaN();
      // Nothing computed yet (a sweep's first snapshot): leave the fields to their NaN fill.
      hid_t d = WriteDataset(group, fl.name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, dims,
                             any_computed ? D.fields[k].data() : nullptr, &nan, what.skeleton);
      Id keep_d(d, H5Dclose);
      if (what.field_offsets) {
        const haddr_t at = H5Dget_offset(d);
        if (at == HADDR_UNDEF && L.points() * fl.size() > 0)
          throw RuntimeFailure("HDF5 error: no storage for " + fl.name);
        (*what.field_offsets)[k] = at == HADDR_UNDEF ? 0 : std::uint64_t(at);
      }
      StringAttr(d, "units", fl.units);
      StringAttr(d, "doc", fl.doc);
      attach(d, &fl);
    }
  };
  {
    Id results(CreateGroup(f, "results"), H5Gclose);
    write_fields(results, false);
  }
  bool any_timings = false;
  for (const FieldLayout& fl : L.fields) any_timings |= fl.run_dependent;
  if (any_timings) {
    Id timings(CreateGroup(f, "timings"), H5Gclose);
    StringAttr(timings, "doc",
               "run-dependent values (timings, CPU time): not part of the result's identity");
    write_fields(timings, true);
  }

  {
    Id opts(CreateGroup(f, "options"), H5Gclose);
    for (const auto& [group, values] : L.options) {
      Id g(CreateGroup(opts, group.c_str()), H5Gclose);
      for (const auto& [k, v] : values) DoubleAttr(g, k.c_str(), v);
    }
  }
  if (!what.skeleton) WriteProvenance(f, L, P);
}

void WriteProvenance(hid_t f, const ResultLayout& L, const Provenance& P) {
  Id prov(CreateGroup(f, "provenance"), H5Gclose);
  for (const auto& [k, v] : P.text) StringAttr(prov, k.c_str(), v);
  for (const auto& [k, v] : P.numbers) DoubleAttr(prov, k.c_str(), v);
  // The job as read: paths and runtime knobs (--set job.snapshot_seconds, ...) vary between
  // runs of one job, so they are provenance, not part of the result's identity.
  StringAttr(prov, "job_sources", L.sources);
  StringAttr(prov, "job_overrides", L.overrides);
}

}  // namespace

std::string TrailingDimName(const FieldLayout& f, size_t k) {
  return k < f.dims.size() && !f.dims[k].empty() ? f.dims[k] : f.name + "_d" + std::to_string(k);
}

std::string CheckLayout(const ResultLayout& L) {
  // One meaning per name: xarray merges a group's variables into one dataset, so a dimension
  // has one length (and labels) in every field, and no field, axis or dimension share a name.
  std::map<std::string, std::string> what;  // name -> "axis", "field", "dimension <n>"
  auto claim = [&](const std::string& name, const std::string& kind) -> std::string {
    auto [it, fresh] = what.emplace(name, kind);
    if (fresh || it->second == kind) return {};
    return "'" + name + "' is both " + it->second + " and " + kind;
  };
  std::string e = claim("status", "the status dataset");
  if (L.grid_mode != "cartesian" || L.axes.empty())
    e = e.empty() ? claim("point", "the point dimension") : e;
  for (const AxisLayout& ax : L.axes)
    if (e.empty()) e = claim(ax.name, "a grid axis");
  for (const FieldLayout& f : L.fields)
    if (e.empty()) e = claim(f.name, "a field");
  for (const FieldLayout& f : L.fields) {
    if (!e.empty()) break;
    if (!f.dims.empty() && f.dims.size() != f.shape.size())
      return "field '" + f.name + "' names " + std::to_string(f.dims.size()) +
             " dimensions for a shape of " + std::to_string(f.shape.size());
    if (!f.labels.empty() && f.labels.size() != f.shape.size())
      return "field '" + f.name + "' has labels for " + std::to_string(f.labels.size()) +
             " of its " + std::to_string(f.shape.size()) + " dimensions";
    for (size_t k = 0; k < f.shape.size() && e.empty(); ++k) {
      std::string kind = "dimension of length " + std::to_string(f.shape[k]);
      if (k < f.labels.size() && !f.labels[k].empty()) {
        if (f.labels[k].size() != f.shape[k])
          return "field '" + f.name + "' dimension " + std::to_string(k) + ": " +
                 std::to_string(f.labels[k].size()) + " labels for length " +
                 std::to_string(f.shape[k]);
        kind += " labelled";
        for (const std::string& l : f.labels[k]) kind += " " + l;
      }
      e = claim(TrailingDimName(f, k), kind);
    }
  }
  return e;
}

std::string Hdf5Version() {
  unsigned maj, min, rel;
  H5get_libversion(&maj, &min, &rel);
  return "HDF5 " + std::to_string(maj) + "." + std::to_string(min) + "." + std::to_string(rel);
}

bool IsHdf5File(const std::string& path) {
  if (!fs::exists(path)) return false;
  htri_t r;
  std::string cause;
  H5E_BEGIN_TRY {
    r = H5Fis_hdf5(path.c_str());
    if (r < 0) cause = Hdf5SystemCause();
  }
  H5E_END_TRY;
  // A read the system refused (EIO) says nothing about what the file is.
  if (!cause.empty()) throw ReadError("cannot read " + path + ": " + cause);
  return r > 0;
}

std::uint64_t EstimateFileBytes(const ResultLayout& L, const ResultData& D, const Provenance& P) {
  return EstimateBytes(L, AnyComputed(D), P);
}

std::uint64_t EstimateBytes(const ResultLayout& L, bool with_fields, const Provenance& P) {
  // The raw data exactly, then generously for HDF5's metadata: object headers, B-trees and
  // heaps of the groups, dimension-scale references and every attribute's text.
  std::uint64_t raw = L.points();  // status
  if (with_fields)
    raw = AddOrThrow(raw, MulOrThrow(8 * L.points(), L.payload(), "file size"), "file size");
  std::uint64_t text = L.canonical.size() + L.sources.size() + L.overrides.size() +
                       L.description.size() + L.job_name.size();
  std::uint64_t objects = 8 + L.fields.size() + L.axes.size();
  raw += kSealBytes;
  for (const AxisLayout& ax : L.axes) {
    raw += 8 * ax.values.size();
    text += ax.spec.size() + ax.key.size() + ax.units.size() + ax.written_unit.size();
    for (const std::string& l : ax.labels) text += l.size() + 16;
  }
  // The coordinates of /results (and /timings): the axes again, the point scale of a zip or
  // random grid, a 0..n-1 scale per trailing dimension, a `coordinates` attribute per field.
  const std::uint64_t groups =
      1 + std::any_of(L.fields.begin(), L.fields.end(),
                      [](const FieldLayout& f) { return f.run_dependent; });
  objects += groups * (2 + L.axes.size());
  for (const AxisLayout& ax : L.axes) raw += groups * 8 * ax.values.size();
  if (L.grid_mode != "cartesian" || L.axes.empty()) raw += groups * 8 * L.points();
  for (const FieldLayout& fl : L.fields) {
    text += fl.doc.size() + fl.units.size() + fl.name.size();
    for (size_t k = 0; k < fl.shape.size(); ++k) {
      raw += 8 * fl.shape[k];
      objects += 1;
      text += TrailingDimName(fl, k).size();
      if (k < fl.labels.size())
        for (const std::string& l : fl.labels[k]) text += l.size() + 16;
    }
    for (const AxisLayout& ax : L.axes) text += ax.name.size() + 1;
  }
  for (const auto& [group, values] : L.options) objects += 1 + values.size() / 4;
  for (const auto& [k, v] : P.text) text += k.size() + v.size();
  return raw + 2 * text + 2048 * objects + 32768;
}

void CheckSpaceFor(const std::string& path, std::uint64_t need, bool obey_test_switch) {
  const std::string tmp_pattern = path + ".tmp.*";
  const std::string dir = fs::absolute(path).parent_path().string();
  // Tests unset the check to reach HDF5's own failure path (tests/cli/test_resume.py).
  const bool check = !obey_test_switch || std::getenv("HOPSTAB_TEST_NO_SPACE_CHECK") == nullptr;
  if (!check) return;
  struct statvfs vfs;
  if (statvfs(dir.c_str(), &vfs) == 0) {
    const std::uint64_t avail = std::uint64_t(vfs.f_bavail) * std::uint64_t(vfs.f_frsize);
    if (avail < need)
      throw RuntimeFailure("cannot write " + tmp_pattern +
                           ": not enough space on the device (disk full: " + std::to_string(avail) +
                           " bytes free, up to " + std::to_string(need) + " needed); " + path +
                           " is unchanged");
  }
  struct rlimit fsize;
  if (getrlimit(RLIMIT_FSIZE, &fsize) == 0 && fsize.rlim_cur != RLIM_INFINITY &&
      std::uint64_t(fsize.rlim_cur) < need)
    throw RuntimeFailure("cannot write " + tmp_pattern +
                         ": file too large for this process's file-size "
                         "limit (ulimit -f: " +
                         std::to_string(fsize.rlim_cur) + " bytes, up to " + std::to_string(need) +
                         " needed); " + path + " is unchanged");
}

void InstallFile(const std::string& tmp, const std::string& path,
                 const std::vector<KnownCrc>& known, bool keep_on_failure) {
  auto drop = [&] {
    if (!keep_on_failure) std::remove(tmp.c_str());
  };
  try {
    SealFile(tmp, known);
  } catch (const RuntimeFailure& e) {
    drop();
    throw RuntimeFailure(std::string(e.what()) + " while writing " + tmp +
                         " (disk full or not writable?); " + path + " is unchanged");
  }
  int fd = ::open(tmp.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0 || fsync(fd) != 0) {
    const std::string why = std::strerror(errno);
    if (fd >= 0) ::close(fd);
    drop();
    throw RuntimeFailure("cannot sync " + tmp + " (" + why + "); " + path + " is unchanged");
  }
  ::close(fd);
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    drop();
    throw RuntimeFailure("cannot rename " + tmp + " to " + path + ": " + why);
  }
  // The rename on disk too: a caller drops the journal once the file holds its points. A
  // failure here leaves the new file in place and the journal whole (both hold the points).
  SyncFolderOf(path);
}

void WriteResultFile(const std::string& path, const ResultLayout& layout, const ResultData& data,
                     const Provenance& prov) {
  if (const std::string bad = CheckLayout(layout); !bad.empty())
    throw std::logic_error("result layout of " + layout.analysis + ": " + bad);
  // A full disk is found here, before HDF5 writes anything: HDF5 itself does not recover
  // cleanly from a write that fails inside the library (docs/RELIABILITY.md). The check is
  // advisory (another process may fill the disk meanwhile); a later failure is still caught.
  CheckSpaceFor(path, EstimateFileBytes(layout, data, prov), true);
  // A name of our own (O_EXCL): never another writer's temporary, never a planted symlink.
  const std::string tmp = CreateUniqueTemp(path + ".tmp");
  try {
    H5E_BEGIN_TRY { WriteHdf5(tmp, layout, data, prov, {}); }
    H5E_END_TRY;
  } catch (const RuntimeFailure& e) {
    std::remove(tmp.c_str());
    throw RuntimeFailure(std::string(e.what()) + " while writing " + tmp +
                         " (disk full or not writable?); " + path + " is unchanged");
  }
  InstallFile(tmp, path);
}

std::vector<std::uint64_t> CreateSkeleton(const std::string& tmp, const ResultLayout& layout,
                                          const std::vector<std::int8_t>& status) {
  if (const std::string bad = CheckLayout(layout); !bad.empty())
    throw std::logic_error("result layout of " + layout.analysis + ": " + bad);
  ResultData d;
  d.status = status;
  std::vector<std::uint64_t> offsets(layout.fields.size(), 0);
  Content what;
  what.skeleton = true;
  what.field_offsets = &offsets;
  H5E_BEGIN_TRY { WriteHdf5(tmp, layout, d, {}, what); }
  H5E_END_TRY;
  return offsets;
}

void CompleteSkeleton(const std::string& tmp, const ResultLayout& layout,
                      const std::vector<std::int8_t>& status, const Provenance& prov) {
  H5E_BEGIN_TRY {
    Id fapl(FileAccess(), H5Pclose);
    const hid_t f = CheckId(H5Fopen(tmp.c_str(), H5F_ACC_RDWR, fapl), "open " + tmp);
    CloseWritten(f, [&] {
      Id d(CheckId(H5Dopen2(f, "/results/status", H5P_DEFAULT), "open status"), H5Dclose);
      Check(H5Dwrite(d, H5T_NATIVE_INT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, status.data()), "status");
      WriteProvenance(f, layout, prov);
    });
  }
  H5E_END_TRY;
}

bool Hdf5FileLeftOpen() { return g_hdf5_file_left_open; }

// ReadResultFile: io/result_read.cpp.

}  // namespace hopstab::io
