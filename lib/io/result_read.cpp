// Reading a result file back (ReadResultFile, io/result_file.hpp) without trusting it.
//
// A result file may be damaged (a disk or copy error, a bit flip), truncated, written by
// another program or crafted. The reader therefore
//   1. checks the file's seal (io/file_seal.hpp) before HDF5 sees any of it: every byte of a
//      sealed file is covered by its CRC, so damage is found here, not inside HDF5, whose
//      parsers can crash or loop on a corrupt object header or global heap;
//   2. checks every HDF5 call, every object's kind (hard-linked group or dataset: no soft or
//      external link is followed), every attribute's class and size, and every dataset's rank
//      and extent against the layout the file's own grid implies, before a byte is read into
//      a buffer (the buffer is then exactly the dataset's size);
//   3. bounds every count it loops over (links, attributes, list lengths), so a corrupt count
//      in an unsealed file cannot make it loop for ever;
//   4. reads the file in a child process first, since HDF5 itself can crash or hang on damaged
//      or crafted metadata (an unsealed file, or one crafted with a valid seal) before any check
//      of ours can run: a crash or hang there refuses the file instead of killing the command.
// Everything it refuses is a RuntimeFailure whose what() is one line naming the file.
#include <fcntl.h>
#include <hdf5.h>
#include <hdf5_hl.h>
#include <poll.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <iostream>
#include <limits>
#include <memory>
#include <new>
#include <string>
#include <vector>

#include "common/errors.hpp"
#include "io/file_seal.hpp"
#include "io/hdf5_cause.hpp"
#include "io/result_file.hpp"

namespace hopstab::io {
namespace {

constexpr const char* kFormat = "hopstab-result";
// Far above anything a hopstab file holds (a few dozen links or attributes per object), far
// below a count that would keep a loop busy: a larger count means the file is damaged.
constexpr hsize_t kMaxChildren = 1 << 16;
constexpr size_t kMaxNameBytes = 1 << 12;
constexpr hssize_t kMaxListEntries = 1 << 20;
constexpr size_t kMaxFixedStringBytes = size_t(1) << 28;
constexpr int kOpenAttempts = 5;
constexpr std::uint64_t kMaxChildDataBytes = std::uint64_t(256) << 20;

// RAII for HDF5 ids.
struct Id {
  hid_t id = -1;
  herr_t (*close)(hid_t) = nullptr;
  Id(hid_t i, herr_t (*c)(hid_t)) : id(i), close(c) {}
  ~Id() {
    if (id >= 0 && close) close(id);
  }
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  operator hid_t() const { return id; }
};

// HDF5 prints its error stack on every failed call unless told not to; the reader turns
// failures into one-line errors, so it silences the stack for its lifetime (exception-safe,
// unlike H5E_BEGIN_TRY / H5E_END_TRY, which a throw would skip).
class SilenceHdf5 {
 public:
  SilenceHdf5() {
    H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~SilenceHdf5() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }
  SilenceHdf5(const SilenceHdf5&) = delete;
  SilenceHdf5& operator=(const SilenceHdf5&) = delete;

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

class Reader {
 public:
  explicit Reader(std::string path) : path_(std::move(path)) {}

  // After a failed HDF5 call: a read the system refused is a ReadError, not damage.
  [[noreturn]] void Fail(const std::string& what) const {
    const std::string cause = Hdf5SystemCause();
    if (!cause.empty()) throw ReadError("cannot read " + path_ + ": " + cause);
    throw RuntimeFailure(path_ + " is damaged or not a hopstab result file: " + what);
  }
  hid_t Ok(hid_t id, const std::string& what) const {
    if (id < 0) Fail(what);
    return id;
  }
  void Ok(herr_t e, const char* what, const std::string& name) const {
    if (e < 0) Fail(std::string(what) + " " + name);
  }

  // A hard link `name` below `parent` to an object of `type`: true if present, false if absent
  // (and `required` false).
  bool Child(hid_t parent, const std::string& where, const std::string& name, H5O_type_t type,
             bool required) const {
    const htri_t e = H5Lexists(parent, name.c_str(), H5P_DEFAULT);
    if (e < 0) Fail("cannot look up " + where + name);
    if (e == 0) {
      if (required) Fail(where + name + " is missing");
      return false;
    }
    H5L_info_t li;
    if (H5Lget_info(parent, name.c_str(), &li, H5P_DEFAULT) < 0)
      Fail("cannot read link " + where + name);
    if (li.type != H5L_TYPE_HARD) Fail(where + name + " is a soft or external link");
    H5O_info_t oi;
    if (H5Oget_info_by_name(parent, name.c_str(), &oi, H5P_DEFAULT) < 0)
      Fail("cannot read object " + where + name);
    if (oi.type != type)
      Fail(where + name + " is not a " + (type == H5O_TYPE_GROUP ? "group" : "dataset"));
    return true;
  }
  hid_t OpenGroup(hid_t parent, const std::string& where, const std::string& name) const {
    Child(parent, where, name, H5O_TYPE_GROUP, true);
    return Ok(H5Gopen2(parent, name.c_str(), H5P_DEFAULT), "cannot open group " + where + name);
  }
  hid_t OpenDataset(hid_t parent, const std::string& where, const std::string& name) const {
    Child(parent, where, name, H5O_TYPE_DATASET, true);
    return Ok(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), "cannot open dataset " + where + name);
  }

  // Names of a group's links in creation order (the order axes and fields were written).
  std::vector<std::string> LinkNames(hid_t group, const std::string& where) const {
    H5G_info_t info;
    if (H5Gget_info(group, &info) < 0) Fail("cannot list " + where);
    if (info.nlinks > kMaxChildren)
      Fail(where + " claims " + std::to_string(info.nlinks) + " members");
    std::vector<std::string> names;
    for (hsize_t i = 0; i < info.nlinks; ++i) {
      const ssize_t n = H5Lget_name_by_idx(group, ".", H5_INDEX_CRT_ORDER, H5_ITER_INC, i, nullptr,
                                           0, H5P_DEFAULT);
      if (n < 0 || size_t(n) > kMaxNameBytes) Fail("cannot read the member names of " + where);
      std::string s(size_t(n) + 1, '\0');
      if (H5Lget_name_by_idx(group, ".", H5_INDEX_CRT_ORDER, H5_ITER_INC, i, s.data(), s.size(),
                             H5P_DEFAULT) != n)
        Fail("cannot read the member names of " + where);
      s.resize(size_t(n));
      names.push_back(std::move(s));
    }
    return names;
  }

  std::vector<std::string> AttrNames(hid_t obj, const std::string& where) const {
    H5O_info_t info;
    if (H5Oget_info(obj, &info) < 0) Fail("cannot read the attributes of " + where);
    if (info.num_attrs > kMaxChildren)
      Fail(where + " claims " + std::to_string(info.num_attrs) + " attributes");
    std::vector<std::string> names;
    for (hsize_t i = 0; i < info.num_attrs; ++i) {
      const ssize_t n =
          H5Aget_name_by_idx(obj, ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
      if (n < 0 || size_t(n) > kMaxNameBytes) Fail("cannot read the attribute names of " + where);
      std::string s(size_t(n) + 1, '\0');
      if (H5Aget_name_by_idx(obj, ".", H5_INDEX_NAME, H5_ITER_INC, i, s.data(), s.size(),
                             H5P_DEFAULT) != n)
        Fail("cannot read the attribute names of " + where);
      s.resize(size_t(n));
      names.push_back(std::move(s));
    }
    return names;
  }

  // Opens attribute `name` if present; checks its class and number of elements.
  hid_t OpenAttr(hid_t obj, const std::string& where, const char* name, H5T_class_t cls,
                 hssize_t* count) const {
    const htri_t e = H5Aexists(obj, name);
    if (e < 0) Fail("cannot look up attribute " + where + "@" + name);
    if (e == 0) return -1;
    const hid_t a =
        Ok(H5Aopen(obj, name, H5P_DEFAULT), "cannot open attribute " + where + "@" + name);
    Id type(H5Aget_type(a), H5Tclose);
    Id space(H5Aget_space(a), H5Sclose);
    const H5T_class_t c = type < 0 ? H5T_NO_CLASS : H5Tget_class(type);
    const hssize_t n = space < 0 ? -1 : H5Sget_simple_extent_npoints(space);
    const int rank = space < 0 ? -1 : H5Sget_simple_extent_ndims(space);
    const bool numeric = cls == H5T_FLOAT && (c == H5T_FLOAT || c == H5T_INTEGER);
    if (c != cls && !numeric) {
      H5Aclose(a);
      Fail("attribute " + where + "@" + name + " has the wrong type");
    }
    if (n < 0 || rank < 0 || rank > 1 || n > kMaxListEntries) {
      H5Aclose(a);
      Fail("attribute " + where + "@" + name + " has a bad shape");
    }
    *count = n;
    return a;
  }

  // Text from the file, as printable UTF-8: a damaged byte (or one a hostile file planted: a
  // terminal escape) would otherwise reach `inspect`'s output as it is. Invalid UTF-8 and C0
  // controls other than newline and tab are shown as \xNN.
  static std::string Printable(const std::string& s) {
    std::string out;
    out.reserve(s.size());
    auto escape = [&](unsigned char c) {
      static const char* hex = "0123456789abcdef";
      out += "\\x";
      out += hex[c >> 4];
      out += hex[c & 15];
    };
    for (size_t i = 0; i < s.size();) {
      const unsigned char c = static_cast<unsigned char>(s[i]);
      if (c < 0x80) {
        if (c < 0x20 && c != '\n' && c != '\t')
          escape(c);
        else if (c == 0x7f)
          escape(c);
        else
          out += char(c);
        ++i;
        continue;
      }
      // The length of a well-formed sequence starting with c (RFC 3629), or 0.
      const size_t len = c >= 0xc2 && c <= 0xdf   ? 2
                         : c >= 0xe0 && c <= 0xef ? 3
                         : c >= 0xf0 && c <= 0xf4 ? 4
                                                  : 0;
      bool ok = len > 0 && i + len <= s.size();
      for (size_t k = 1; ok && k < len; ++k)
        ok = (static_cast<unsigned char>(s[i + k]) & 0xc0) == 0x80;
      if (ok && len == 3) {  // no overlong forms, no surrogates
        const unsigned char d = static_cast<unsigned char>(s[i + 1]);
        ok = !(c == 0xe0 && d < 0xa0) && !(c == 0xed && d > 0x9f);
      }
      if (ok && len == 4) {
        const unsigned char d = static_cast<unsigned char>(s[i + 1]);
        ok = !(c == 0xf0 && d < 0x90) && !(c == 0xf4 && d > 0x8f);
      }
      if (ok) {
        out.append(s, i, len);
        i += len;
      } else {
        escape(c);
        ++i;
      }
    }
    return out;
  }

  std::string String(hid_t obj, const std::string& where, const char* name) const {
    hssize_t n = 0;
    Id a(OpenAttr(obj, where, name, H5T_STRING, &n), H5Aclose);
    if (a < 0) return {};
    const std::string at = where + "@" + name;
    if (n != 1) Fail("attribute " + at + " is not one string");
    Id ftype(Ok(H5Aget_type(a), "type of " + at), H5Tclose);
    const htri_t vlen = H5Tis_variable_str(ftype);
    if (vlen < 0) Fail("type of " + at);
    if (vlen > 0) {
      Id type(Ok(H5Tcopy(H5T_C_S1), "string type"), H5Tclose);
      Ok(H5Tset_size(type, H5T_VARIABLE), "string type for", at);
      const H5T_cset_t cset = H5Tget_cset(ftype);
      if (cset < 0) Fail("character set of " + at);
      Ok(H5Tset_cset(type, cset), "string type for", at);
      char* p = nullptr;
      Ok(H5Aread(a, type, &p), "cannot read", at);
      std::string s = p ? p : "";
      Id space(H5Aget_space(a), H5Sclose);
      if (space >= 0) H5Dvlen_reclaim(type, space, H5P_DEFAULT, &p);
      return Printable(s);
    }
    const size_t size = H5Tget_size(ftype);
    if (size == 0 || size > kMaxFixedStringBytes) Fail("attribute " + at + " has a bad size");
    std::string s(size, '\0');
    Ok(H5Aread(a, ftype, s.data()), "cannot read", at);
    return Printable(s.substr(0, s.find('\0')));
  }

  std::vector<std::string> StringList(hid_t obj, const std::string& where, const char* name) const {
    hssize_t n = 0;
    Id a(OpenAttr(obj, where, name, H5T_STRING, &n), H5Aclose);
    std::vector<std::string> out;
    if (a < 0 || n == 0) return out;
    const std::string at = where + "@" + name;
    Id ftype(Ok(H5Aget_type(a), "type of " + at), H5Tclose);
    if (H5Tis_variable_str(ftype) <= 0)
      Fail("attribute " + at + " is not a variable-length string list");
    Id type(Ok(H5Tcopy(H5T_C_S1), "string type"), H5Tclose);
    Ok(H5Tset_size(type, H5T_VARIABLE), "string type for", at);
    Id space(Ok(H5Aget_space(a), "space of " + at), H5Sclose);
    std::vector<char*> p(static_cast<size_t>(n), nullptr);
    Ok(H5Aread(a, type, p.data()), "cannot read", at);
    for (char* c : p) out.push_back(Printable(c ? c : ""));
    H5Dvlen_reclaim(type, space, H5P_DEFAULT, p.data());
    return out;
  }

  double Number(hid_t obj, const std::string& where, const char* name, double dflt) const {
    hssize_t n = 0;
    Id a(OpenAttr(obj, where, name, H5T_FLOAT, &n), H5Aclose);
    if (a < 0) return dflt;
    if (n != 1) Fail("attribute " + where + "@" + name + " is not one number");
    double v = 0;
    Ok(H5Aread(a, H5T_NATIVE_DOUBLE, &v), "cannot read", where + "@" + name);
    return v;
  }

  long long Integer(hid_t obj, const std::string& where, const char* name) const {
    hssize_t n = 0;
    Id a(OpenAttr(obj, where, name, H5T_INTEGER, &n), H5Aclose);
    if (a < 0) return 0;
    if (n != 1) Fail("attribute " + where + "@" + name + " is not one integer");
    long long v = 0;
    Ok(H5Aread(a, H5T_NATIVE_LLONG, &v), "cannot read", where + "@" + name);
    return v;
  }

  // The extent of a dataset whose elements are of class `cls`.
  std::vector<hsize_t> Extent(hid_t d, const std::string& name, H5T_class_t cls) const {
    Id type(Ok(H5Dget_type(d), "cannot read the type of " + name), H5Tclose);
    if (H5Tget_class(type) != cls)
      Fail(name + " holds " + (cls == H5T_FLOAT ? "no floating-point numbers" : "no integers"));
    Id space(Ok(H5Dget_space(d), "cannot read the extent of " + name), H5Sclose);
    if (H5Sget_simple_extent_type(space) != H5S_SIMPLE) Fail(name + " is not an array");
    const int rank = H5Sget_simple_extent_ndims(space);
    if (rank < 1 || rank > H5S_MAX_RANK) Fail(name + " has rank " + std::to_string(rank));
    std::vector<hsize_t> dims(size_t(rank), 0);
    if (H5Sget_simple_extent_dims(space, dims.data(), nullptr) != rank)
      Fail("cannot read the extent of " + name);
    return dims;
  }

  // Product of `dims`, refusing an overflow of 64 bits.
  std::uint64_t Count(const std::vector<std::uint64_t>& dims, const std::string& name) const {
    std::uint64_t n = 1;
    for (std::uint64_t d : dims)
      if (d != 0 && n > std::numeric_limits<std::uint64_t>::max() / d)
        Fail(name + " declares more than 2^64 elements");
      else
        n *= d;
    return n;
  }

  template <class T>
  void Allocate(std::vector<T>* v, std::uint64_t n, const std::string& name) const {
    try {
      v->assign(size_t(n), T());
    } catch (const std::bad_alloc&) {
      Fail("cannot allocate " + std::to_string(n) + " elements for " + name);
    } catch (const std::length_error&) {
      Fail("cannot allocate " + std::to_string(n) + " elements for " + name);
    }
  }

  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

std::string Join(const std::vector<std::uint64_t>& v) {
  std::string s = "[";
  for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + std::to_string(v[i]);
  return s + "]";
}

std::uint64_t PhysicalMemory() {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  return pages > 0 && page > 0 ? std::uint64_t(pages) * std::uint64_t(page)
                               : std::numeric_limits<std::uint64_t>::max();
}

// The file whose seal checked out: its identity and size.
struct CheckedFile {
  dev_t dev = 0;
  ino_t ino = 0;
  std::uint64_t bytes = 0;
};

CheckedFile CheckFile(const Reader& r) {
  const int fd = ::open(r.path().c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw RuntimeFailure("cannot open " + r.path() + ": " + std::strerror(errno));
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st;
  if (fstat(fd, &st) != 0)
    throw RuntimeFailure("cannot stat " + r.path() + ": " + std::strerror(errno));
  if (!S_ISREG(st.st_mode)) throw RuntimeFailure(r.path() + " is not a regular file");
  VerifySeal(fd, r.path());
  return {st.st_dev, st.st_ino, std::uint64_t(st.st_size)};
}

// Opens `path` with HDF5. With `expect`, makes sure HDF5 opened the very file (inode) whose
// seal was checked, and returns -1 if not: during a run the snapshot is replaced by rename at
// any moment.
hid_t OpenHdf5(const Reader& r, const CheckedFile* expect) {
  Id fapl(r.Ok(H5Pcreate(H5P_FILE_ACCESS), "file access list"), H5Pclose);
  r.Ok(H5Pset_fapl_sec2(fapl), "sec2 driver", "");
  // Strong close: whatever the reader leaves open on an error is closed with the file.
  r.Ok(H5Pset_fclose_degree(fapl, H5F_CLOSE_STRONG), "close degree", "");
  const hid_t f = H5Fopen(r.path().c_str(), H5F_ACC_RDONLY, fapl);
  if (f < 0) r.Fail("HDF5 cannot open it");
  if (!expect) return f;
  void* handle = nullptr;
  struct stat st;
  if (H5Fget_vfd_handle(f, fapl, &handle) >= 0 && handle &&
      fstat(*static_cast<int*>(handle), &st) == 0 && st.st_dev == expect->dev &&
      st.st_ino == expect->ino)
    return f;
  H5Fclose(f);
  return -1;
}

// Reads the file into L / D / P, checking everything. Returns false (nothing read) if the file
// is no longer the one `checked` describes.
// Reads a field's values and drops them, through a buffer of at most about 4 MB: the child
// read (PreReadInChild) only has to get through every H5Dread, and materialising a big file's
// fields there as well as in the parent doubled a resume's set-up (1000 x 1000 map: 113 MB
// NaN-filled and first touched twice). A dataset whose rows along its first dimension exceed
// the buffer is read whole, as before.
void ReadAndDrop(const Reader& r, hid_t d, const std::vector<hsize_t>& dims,
                 const std::string& name) {
  constexpr hsize_t kBuffer = hsize_t(4) << 20;
  hsize_t row = sizeof(double);
  for (size_t i = 1; i < dims.size(); ++i) row *= dims[i];
  std::vector<double> buf;
  if (dims.empty() || row > kBuffer) {
    hsize_t n = 1;
    for (hsize_t x : dims) n *= x;
    r.Allocate(&buf, n, name);
    r.Ok(H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()), "cannot read",
         name);
    return;
  }
  const hsize_t rows = std::max<hsize_t>(1, kBuffer / row);
  buf.resize(size_t(rows * row / sizeof(double)));
  Id file_space(r.Ok(H5Dget_space(d), "space of " + name), H5Sclose);
  std::vector<hsize_t> start(dims.size(), 0), count = dims;
  for (hsize_t first = 0; first < dims[0]; first += rows) {
    start[0] = first;
    count[0] = std::min(rows, dims[0] - first);
    r.Ok(H5Sselect_hyperslab(file_space, H5S_SELECT_SET, start.data(), nullptr, count.data(),
                             nullptr),
         "cannot select", name);
    Id mem_space(r.Ok(H5Screate_simple(int(count.size()), count.data(), nullptr), "memory space"),
                 H5Sclose);
    r.Ok(H5Dread(d, H5T_NATIVE_DOUBLE, mem_space, file_space, H5P_DEFAULT, buf.data()),
         "cannot read", name);
  }
}

bool ReadChecked(const std::string& path, ResultLayout* L, ResultData* D, Provenance* P,
                 bool with_data, const CheckedFile* checked, bool keep_data = true) {
  const Reader r(path);
  Id f(OpenHdf5(r, checked), H5Fclose);
  if (f < 0) return false;

  if (r.String(f, "/", "format") != kFormat) r.Fail("no format = \"hopstab-result\" attribute");
  const long long version = r.Integer(f, "/", "format_version");
  if (version < 1 || version > kResultFormatVersion)
    r.Fail("format_version " + std::to_string(version) + " (this hopstab reads 1 to " +
           std::to_string(kResultFormatVersion) + ")");
  L->job_name = r.String(f, "/", "job_name");
  L->analysis = r.String(f, "/", "analysis");
  L->model = r.String(f, "/", "model");
  L->job_hash = r.String(f, "/", "job_hash");
  L->description = r.String(f, "/", "description");
  L->grid_mode = r.String(f, "/", "grid_mode");
  if (L->grid_mode != "cartesian" && L->grid_mode != "zip" && L->grid_mode != "random")
    r.Fail("grid_mode \"" + L->grid_mode + "\" (allowed: cartesian, zip, random)");
  const long long si = r.Integer(f, "/", "shard_index"), sc = r.Integer(f, "/", "shard_count");
  if (sc < 0 || si < 0 || (sc == 0 ? si != 0 : si < 1 || si > sc))
    r.Fail("shard " + std::to_string(si) + "/" + std::to_string(sc));
  L->shard_index = std::uint64_t(si);
  L->shard_count = std::uint64_t(sc);
  {
    Id job(r.OpenGroup(f, "/", "job"), H5Gclose);
    L->canonical = r.String(job, "/job", "canonical");
    const std::string h = r.String(job, "/job", "hash");
    if (h != L->job_hash) r.Fail("/job@hash " + h + " differs from the job_hash " + L->job_hash);
  }

  // The grid axes; their lengths fix the grid's shape.
  {
    Id grid(r.OpenGroup(f, "/", "grid"), H5Gclose);
    L->axes.clear();
    for (const std::string& n : r.LinkNames(grid, "/grid")) {
      const std::string name = "/grid/" + n;
      Id d(r.OpenDataset(grid, "/grid/", n), H5Dclose);
      const std::vector<hsize_t> dims = r.Extent(d, name, H5T_FLOAT);
      if (dims.size() != 1) r.Fail(name + " is not one-dimensional");
      if (n == "index") continue;
      AxisLayout ax;
      ax.name = n;
      ax.units = r.String(d, name, "units");
      ax.key = r.String(d, name, "key");
      ax.spec = r.String(d, name, "spec");
      ax.written_unit = r.String(d, name, "written_unit");
      ax.written_factor = r.Number(d, name, "written_factor", 1.0);
      ax.labels = r.StringList(d, name, "labels");
      if (dims[0] == 0 || dims[0] > PhysicalMemory() / 8)
        r.Fail(name + " has " + std::to_string(dims[0]) + " values");
      r.Allocate(&ax.values, dims[0], name);
      r.Ok(H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, ax.values.data()),
           "cannot read", name);
      L->axes.push_back(std::move(ax));
    }
  }

  Id results(r.OpenGroup(f, "/", "results"), H5Gclose);
  Id st(r.OpenDataset(results, "/results/", "status"), H5Dclose);
  {
    const std::vector<hsize_t> gdims = r.Extent(st, "/results/status", H5T_INTEGER);
    L->shape.assign(gdims.begin(), gdims.end());
  }
  // The status' extent must be the grid the axes span: the data buffers are sized from it.
  std::vector<std::uint64_t> expect;
  if (L->grid_mode == "cartesian") {
    for (const AxisLayout& a : L->axes) expect.push_back(a.values.size());
    if (expect.empty()) expect.push_back(1);
  } else {
    expect.push_back(L->axes.empty() ? L->shape[0] : L->axes[0].values.size());
    for (const AxisLayout& a : L->axes)
      if (a.values.size() != expect[0])
        r.Fail("/grid/" + a.name + " has " + std::to_string(a.values.size()) + " values, the " +
               L->grid_mode + " grid " + std::to_string(expect[0]));
  }
  if (L->shape != expect)
    r.Fail("/results/status has shape " + Join(L->shape) + ", the grid axes give " + Join(expect));
  const std::uint64_t points = r.Count(L->shape, "/results/status");
  if (points == 0) r.Fail("the grid has no points");

  L->fields.clear();
  if (D) *D = ResultData{};
  std::vector<std::unique_ptr<Id>> field_ids;
  std::vector<std::string> field_paths;
  std::uint64_t bytes = points;  // status
  // Fields of /results and the run-dependent ones of /timings (docs/SCHEMA.md). Dimension
  // scales (grid coordinates, trailing dimensions) and a zip / random grid's [point] axis
  // variables live beside the fields and are not fields.
  auto scan = [&](hid_t group, const std::string& gname, bool run_dependent) {
    for (const std::string& n : r.LinkNames(group, "/" + gname)) {
      if (n == "status") continue;
      bool axis = false;
      for (const AxisLayout& ax : L->axes) axis = axis || ax.name == n;
      if (axis) continue;
      const std::string name = "/" + gname + "/" + n;
      auto d = std::make_unique<Id>(r.OpenDataset(group, "/" + gname + "/", n), H5Dclose);
      const htri_t scale = H5DSis_scale(*d);
      if (scale < 0) r.Fail("cannot read " + name);
      if (scale > 0) continue;
      const std::vector<hsize_t> dims = r.Extent(*d, name, H5T_FLOAT);
      if (dims.size() < L->shape.size() ||
          !std::equal(L->shape.begin(), L->shape.end(), dims.begin()))
        r.Fail(name + " has shape " + Join({dims.begin(), dims.end()}) +
               ", its leading dimensions must be the grid's " + Join(L->shape));
      FieldLayout fl;
      fl.name = n;
      fl.units = r.String(*d, name, "units");
      fl.doc = r.String(*d, name, "doc");
      fl.run_dependent = run_dependent;
      fl.shape.assign(dims.begin() + std::ptrdiff_t(L->shape.size()), dims.end());
      // Trailing dimension names and labels: the scale last attached to each (the group's
      // own coordinate), so a merge or resume writes them as the run did.
      for (size_t i = L->shape.size(); i < dims.size(); ++i) {
        fl.dims.emplace_back();
        fl.labels.emplace_back();
        hid_t last = -1;
        auto visit = [](hid_t, unsigned, hid_t sc, void* out) -> herr_t {
          hid_t* l = static_cast<hid_t*>(out);
          if (*l >= 0) H5Oclose(*l);
          *l = H5Oopen(sc, ".", H5P_DEFAULT);  // the iteration closes `sc` after the call
          return 0;
        };
        if (H5DSiterate_scales(*d, unsigned(i), nullptr, visit, &last) < 0 || last < 0) continue;
        Id sc(last, H5Oclose);
        char buf[512] = {0};
        if (H5Iget_name(sc, buf, sizeof buf - 1) > 0) {
          const std::string path = buf;
          fl.dims.back() = path.substr(path.rfind('/') + 1);
        }
        fl.labels.back() = r.StringList(sc, name + " dimension " + std::to_string(i), "labels");
      }
      const std::uint64_t per_point = r.Count(fl.shape, name);
      if (per_point > std::numeric_limits<std::uint64_t>::max() / 8 / points)
        r.Fail(name + " declares more than 2^64 bytes");
      bytes += 8 * points * per_point;
      if (bytes < 8 * points * per_point) r.Fail(name + " declares more than 2^64 bytes");
      L->fields.push_back(std::move(fl));
      field_ids.push_back(std::move(d));
      field_paths.push_back(name);
    }
  };
  scan(results, "results", false);
  if (r.Child(f, "/", "timings", H5O_TYPE_GROUP, false)) {
    Id timings(r.OpenGroup(f, "/", "timings"), H5Gclose);
    scan(timings, "timings", true);
  }
  if (with_data && D) {
    // Refuse what cannot be held rather than let the kernel kill us half-way through filling
    // pages: a file that claims more data than this machine has memory is not loaded.
    if (bytes > PhysicalMemory())
      r.Fail("it declares " + std::to_string(bytes) +
             " bytes of results, more than this "
             "machine's " +
             std::to_string(PhysicalMemory()) + " bytes of memory");
    r.Allocate(&D->status, points, "/results/status");
    r.Ok(H5Dread(st, H5T_NATIVE_INT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, D->status.data()),
         "cannot read", "/results/status");
    D->fields.resize(L->fields.size());
    for (size_t k = 0; k < L->fields.size(); ++k) {
      if (!keep_data) {
        std::vector<hsize_t> dims(L->shape.begin(), L->shape.end());
        for (std::uint64_t x : L->fields[k].shape) dims.push_back(hsize_t(x));
        ReadAndDrop(r, *field_ids[k], dims, field_paths[k]);
        continue;
      }
      r.Allocate(&D->fields[k], points * L->fields[k].size(), field_paths[k]);
      r.Ok(H5Dread(*field_ids[k], H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT,
                   D->fields[k].data()),
           "cannot read", field_paths[k]);
    }
  }
  field_ids.clear();

  L->options.clear();
  if (r.Child(f, "/", "options", H5O_TYPE_GROUP, false)) {
    Id opts(r.OpenGroup(f, "/", "options"), H5Gclose);
    for (const std::string& g : r.LinkNames(opts, "/options")) {
      const std::string where = "/options/" + g;
      Id grp(r.OpenGroup(opts, "/options/", g), H5Gclose);
      for (const std::string& a : r.AttrNames(grp, where))
        L->options[g][a] = r.Number(grp, where, a.c_str(), NAN);
    }
  }
  if (P && r.Child(f, "/", "provenance", H5O_TYPE_GROUP, false)) {
    Id prov(r.OpenGroup(f, "/", "provenance"), H5Gclose);
    L->sources = r.String(prov, "/provenance", "job_sources");
    L->overrides = r.String(prov, "/provenance", "job_overrides");
    for (const std::string& a : r.AttrNames(prov, "/provenance")) {
      Id at(r.Ok(H5Aopen(prov, a.c_str(), H5P_DEFAULT), "cannot open /provenance@" + a), H5Aclose);
      Id t(r.Ok(H5Aget_type(at), "cannot read the type of /provenance@" + a), H5Tclose);
      if (H5Tget_class(t) == H5T_STRING)
        P->text[a] = r.String(prov, "/provenance", a.c_str());
      else
        P->numbers[a] = r.Number(prov, "/provenance", a.c_str(), NAN);
    }
  }
  return true;
}

// Reads the file once in a child process first. HDF5 1.10 is not hardened against damaged or
// crafted metadata: a corrupt attribute or link message can crash it (SIGSEGV inside
// H5Aget_name_by_idx, found by tests/fuzz/result_file_fuzz.cpp within seconds on unsealed
// files) or make it loop, and no check of ours can come before its parser. The seal rules out
// accidental damage, not a file crafted with a valid seal, nor an unsealed one. Only the child
// can crash or hang; the parent then refuses the file, and reads it itself only once the child
// has read it cleanly. The child reads the data too unless that is large (its memory comes on
// top of the parent's).
void PreReadInChild(const std::string& path, bool with_data, std::uint64_t bytes) {
  const Reader r(path);
  const double size_mb = double(bytes) / 1e6;
  with_data = with_data && bytes <= kMaxChildDataBytes;
  // A clean read of a hopstab file's metadata takes milliseconds and its data goes at
  // hundreds of MB/s; HDF5 looping on a damaged file (seen in 5 of 300 flipped unsealed
  // files, docs/RELIABILITY.md) never ends. 5 s plus 10 MB/s of what the child reads is
  // generous even on a loaded machine or a network file system.
  const double read_mb = with_data ? size_mb : std::min(size_mb, 1.0);
  const int timeout_ms = int(std::min(3600.0, 5.0 + read_mb / 10.0) * 1000);
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0)
    throw RuntimeFailure("cannot read " + path + ": pipe: " + std::strerror(errno));
  std::cout.flush();
  std::cerr.flush();
  const pid_t pid = fork();
  if (pid < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    throw RuntimeFailure("cannot read " + path + ": fork: " + std::strerror(errno));
  }
  if (pid == 0) {
    // Die of a crash as the signal it is, whatever handlers the parent installed.
    for (int sig : {SIGSEGV, SIGBUS, SIGABRT, SIGFPE, SIGILL, SIGINT, SIGTERM})
      signal(sig, SIG_DFL);
    ::close(fds[0]);
    int code = 0;  // 1: refused, 2: a read the system refused (ReadError)
    std::string msg;
    try {
      ResultLayout L;
      ResultData D;
      Provenance P;
      ReadChecked(path, &L, &D, &P, with_data, nullptr, /*keep_data=*/false);
    } catch (const ReadError& e) {
      msg = e.what();
      code = 2;
    } catch (const std::exception& e) {
      msg = e.what();
      code = 1;
    }
    for (size_t off = 0; off < msg.size();) {
      const ssize_t n = ::write(fds[1], msg.data() + off, msg.size() - off);
      if (n <= 0) break;
      off += size_t(n);
    }
    _exit(code);  // no exit-time clean-up of the copied HDF5 state or streams
  }
  ::close(fds[1]);
  std::string msg;
  bool timed_out = false;
  const auto t0 = std::chrono::steady_clock::now();
  for (;;) {
    const int left = timeout_ms - int(std::chrono::duration_cast<std::chrono::milliseconds>(
                                          std::chrono::steady_clock::now() - t0)
                                          .count());
    struct pollfd p = {fds[0], POLLIN, 0};
    const int pr = left > 0 ? poll(&p, 1, left) : 0;
    if (pr < 0 && errno == EINTR) continue;
    if (pr <= 0) {
      timed_out = true;
      break;
    }
    char buf[4096];
    const ssize_t n = ::read(fds[0], buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    msg.append(buf, size_t(n));
  }
  ::close(fds[0]);
  if (timed_out) kill(pid, SIGKILL);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (timed_out) r.Fail("reading it did not finish in " + std::to_string(timeout_ms / 1000) + " s");
  if (WIFSIGNALED(status))
    r.Fail("HDF5 crashed reading it (signal " + std::to_string(WTERMSIG(status)) +
           "; the file is damaged or crafted)");
  if (WIFEXITED(status) && WEXITSTATUS(status) == 2) throw ReadError(msg);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw RuntimeFailure(msg.empty() ? path + " cannot be read" : msg);
}

std::atomic<bool> g_child_guard{true};
}  // namespace

void SetChildReadGuard(bool on) { g_child_guard.store(on); }

void ReadResultFile(const std::string& path, ResultLayout* L, ResultData* D, Provenance* P,
                    bool with_data) {
  SilenceHdf5 quiet;
  const Reader r(path);
  for (int attempt = 0; attempt < kOpenAttempts; ++attempt) {
    const CheckedFile checked = CheckFile(r);
    if (g_child_guard.load()) PreReadInChild(path, with_data && D, checked.bytes);
    if (ReadChecked(path, L, D, P, with_data, &checked)) return;
  }
  r.Fail("it was replaced " + std::to_string(kOpenAttempts) + " times while being read");
}

}  // namespace hopstab::io
