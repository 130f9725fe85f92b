#include "jobs/store.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <sstream>

#include "common/errors.hpp"
#include "common/status.hpp"
#include "io/side_files.hpp"
#include "jobs/job_spec.hpp"
#include "jobs/journal_values.hpp"
#include "jobs/sweep_state.hpp"

namespace hopstab::jobs {
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

// The output's folder must exist (created if we can) and really be writable (access() says
// yes to root on read-only or virtual file systems). A probe file of a name no one can
// predict (io::CreateUniqueTemp: O_EXCL|O_NOFOLLOW) gets one byte, written and fsync'd.
// Not writable (EACCES, EROFS, EPERM, no such folder, ...): an output conflict, exit 4,
// thrown here; the device failing (EIO): exit 3, thrown here. No space (ENOSPC, EDQUOT,
// EFBIG): returned as the reason, so that the caller can still leave a complete result
// untouched (exit 0) and otherwise fail with exit 3.
std::string CheckWritableFolder(const std::string& output, const std::string& job_file) {
  const fs::path dir = fs::absolute(output).parent_path();
  std::error_code ec;
  fs::create_directories(dir, ec);
  int err = 0;
  std::string probe;
  if (!fs::is_directory(dir, ec)) {
    err = ENOTDIR;
  } else {
    try {
      probe = io::CreateUniqueTemp((dir / ".hopstab-write-test").string());
    } catch (const io::CreateError& e) {
      err = e.error;
    }
  }
  if (!probe.empty()) {
    const int fd = ::open(probe.c_str(), O_WRONLY | O_NOFOLLOW | O_CLOEXEC);
    if (fd < 0) {
      err = errno;
    } else {
      const char x = 'x';
      ssize_t w;
      do w = ::write(fd, &x, 1);
      while (w < 0 && errno == EINTR);
      if (w != 1)
        err = w < 0 ? errno : ENOSPC;
      else if (::fsync(fd) != 0)
        err = errno;
      if (::close(fd) != 0 && !err) err = errno;
    }
    ::unlink(probe.c_str());
  }
  if (err == 0) return {};
  // The device failing (EIO) is an I/O failure of the run, not a folder one may not write.
  if (err == EIO)
    throw RuntimeFailure(job_file + ": job.output: cannot write in " + dir.string() + " (" +
                         std::strerror(err) + ")");
  if (io::IsNoSpace(err))
    return job_file + ": job.output: no space left in " + dir.string() + " (" + std::strerror(err) +
           "): free space there or choose another --output or [job] output";
  throw OutputConflict(job_file + ": job.output: output directory " + dir.string() +
                       " is not writable (" + std::strerror(err) +
                       "; choose another --output or [job] output)");
}

// The arrays of a file read back, in `to`'s field order (matched by name): a file written by
// another hopstab version may order or shape its fields differently for the same job.
io::ResultData AlignFields(const io::ResultLayout& to, const io::ResultLayout& from,
                           io::ResultData data, const std::string& output) {
  io::ResultData out;
  out.status = std::move(data.status);
  for (const io::FieldLayout& f : to.fields) {
    size_t k = 0;
    while (k < from.fields.size() && from.fields[k].name != f.name) ++k;
    if (k == from.fields.size() || from.fields[k].size() != f.size())
      throw OutputConflict(output + " holds this job from another hopstab version (field " +
                           f.name + (k == from.fields.size() ? " missing" : " has another shape") +
                           "); run again with --restart to recompute it");
    out.fields.push_back(std::move(data.fields[k]));
  }
  if (from.fields.size() != to.fields.size())
    throw OutputConflict(output + " holds this job from another hopstab version (" +
                         std::to_string(from.fields.size()) + " fields, this version " +
                         std::to_string(to.fields.size()) + "); run again with --restart");
  return out;
}

}  // namespace

ResultStore::~ResultStore() {
  StopThread();
  // Gone without Finish (an exception; a kill leaves it anyway): the file holding the values
  // of a journal of references stays for the next run to read.
  if (references_ && image_.active() && journal_.records() > 0) image_.Keep();
}

void ResultStore::Open(const std::string& output_as_given, const io::ResultLayout& layout,
                       const StoreOptions& opt, ProvenanceFn provenance) {
  const std::string output = io::RealOutputPath(output_as_given);  // a symlink's target
  const OutputPaths paths(output);
  output_ = output;
  journal_path_ = paths.journal;
  layout_ = layout;
  opt_ = opt;
  provenance_ = std::move(provenance);
  const std::string no_space = CheckWritableFolder(output, opt.job_file);
  try {
    lock_.Acquire(output);
  } catch (const io::CreateError& e) {
    // A new lock file on a full disk (or past an inode quota): no space, not a conflict.
    if (io::IsNoSpace(e.error))
      throw RuntimeFailure(opt.job_file + ": job.output: cannot create the lock of " + output +
                           " (" + e.what() + ")");
    throw OutputConflict(opt.job_file + ": job.output: cannot lock " + output + " (" + e.what() +
                         ")");
  } catch (const RuntimeFailure& e) {
    throw OutputConflict(opt.job_file + ": job.output: cannot lock " + output + " (" + e.what() +
                         ")");
  }
  std::error_code ec;
  // What a previous run of this job left: its snapshot, then the journal on top. The field
  // arrays are made below, once it is known whether they can live in the final file.
  data_ = {};
  data_.status = EmptyStatus(layout);
  bool loaded = false;
  if (fs::exists(paths.h5)) {
    if (!io::IsHdf5File(paths.h5))
      throw OutputConflict(output + " exists and is not an HDF5 file; refusing to overwrite it");
    io::ResultLayout old;
    io::ResultData old_data;
    try {
      io::ReadResultFile(paths.h5, &old, &old_data, &previous_, !opt.restart);
    } catch (const ReadError& e) {
      throw RuntimeFailure(std::string(e.what()) + "; nothing written");  // exit 3, not 4
    } catch (const RuntimeFailure& e) {
      throw OutputConflict(output + " exists but cannot be read as a hopstab result (" + e.what() +
                           "); refusing to overwrite it");
    }
    if (old.job_hash != layout.job_hash) {
      std::ostringstream m;
      m << output << " holds a different job (hash " << old.job_hash << ", this job "
        << layout.job_hash << "); nothing written. Differences (- file, + this job):";
      for (const std::string& d : DiffCanonical(old.canonical, layout.canonical)) m << "\n  " << d;
      throw OutputConflict(m.str());
    }
    if (old.shard_index != layout.shard_index || old.shard_count != layout.shard_count)
      throw OutputConflict(output + " holds shard " + std::to_string(old.shard_index) + "/" +
                           std::to_string(old.shard_count) + " of this job, not " +
                           std::to_string(layout.shard_index) + "/" +
                           std::to_string(layout.shard_count));
    if (!opt.restart) {
      data_ = AlignFields(layout, old, std::move(old_data), output);
      loaded = true;
    }
  }
  if (opt.restart) {
    fs::remove(paths.journal, ec);
    previous_ = {};
  }
  // Nothing to compute (a complete file and no journal beside it): the file is left as it is,
  // byte for byte, and nothing is written (on a full disk too: the rerun needs no space).
  if (!opt.restart && fs::exists(paths.h5) && !fs::exists(fs::symlink_status(paths.journal, ec))) {
    bool work = false;
    for (std::int8_t st : data_.status) {
      const Outcome o = Outcome(st);
      work = work || o == Outcome::kPending || (opt.retry_failed && IsFailure(o));
      if (work) break;
    }
    if (!work) {
      untouched_ = true;
      return;
    }
  }
  if (!no_space.empty()) throw RuntimeFailure(no_space);
  if (!opt.restart) ResolveLeftReferences();
  // Temporaries of a killed run of this output (snapshots, the file being written, the
  // progress file): with the lock held no live writer owns one. Only names of that exact
  // pattern, owned by this user; only once the run is known to go ahead (a refused run
  // changes nothing).
  io::RemoveStaleTemps(paths.h5 + ".tmp");
  io::RemoveStaleTemps(paths.progress + ".tmp");
  // A run killed while it rewrote the journal leaves its copy (Journal::DropBefore); the
  // journal itself is whole, so the copy goes.
  fs::remove(paths.journal + ".tmp", ec);
  // Snapshot first (a journal never exists without a snapshot beside it: nothing is computed
  // yet, so it needs no field arrays), then the fields, then the journal.
  if (!fs::exists(paths.h5) || opt.restart)
    io::WriteResultFile(paths.h5, layout, data_, provenance_("running"));
  MakeFields(loaded);
  io::JournalHeader jh{layout.job_hash, std::uint32_t(layout.payload()), layout.points()};
  if (references_) {
    jh.values_file = image_.name();
    jh.field_offsets = image_.offsets();
  }
  journal_.Open(paths.journal, jh, [&](const io::JournalRecord& r) {
    ApplyRecord(layout_, r.index, r.status, r.payload, data_.status.data(), fields_.data());
    ++replayed_;
  });
}

void ResultStore::MakeFields(bool loaded) {
  fields_.clear();
  arrays_.clear();
  pooled_ = references_ = false;
  field_size_.clear();
  field_start_.clear();
  std::uint64_t payload = 0;
  for (const io::FieldLayout& f : layout_.fields) {
    field_size_.push_back(f.size());
    field_start_.push_back(payload);
    payload += f.size();
  }
  std::string why;
  if (image_.Create(output_, layout_, data_.status, &why)) {
    // A fresh run (nothing loaded, no journal to replay) of points small enough for 4 MB
    // block buffers fills the file's blocks from the pool.
    std::error_code ec;
    if (!loaded && !fs::exists(fs::symlink_status(journal_path_, ec)) &&
        payload * io::ResultImage::kBlockPoints <= (std::uint64_t(4) << 20) / sizeof(double)) {
      pooled_ = true;
      // Strided shards would write point by point; a payload beyond the journal's limit is
      // not a journal of references.
      references_ = layout_.shard_count <= 1 && payload <= io::kMaxReferencePayload;
      image_.set_keep_on_failure(references_);
      block_buf_.reset(new std::atomic<double*>[image_.blocks()]);
      for (std::uint64_t b = 0; b < image_.blocks(); ++b) block_buf_[b].store(nullptr);
      fields_.assign(layout_.fields.size(), nullptr);
      return;
    }
    // The file is written block by block from arrays that need no NaN fill: a point that was
    // never computed gets its NaN where it is written out (ResultImage::WriteBlock, Snapshot).
    // Fresh arrays (zeros) are first touched by the workers that fill them.
    for (size_t k = 0; k < layout_.fields.size(); ++k) {
      if (loaded) {
        fields_.push_back(data_.fields[k].data());
        continue;
      }
      const std::uint64_t n = layout_.points() * layout_.fields[k].size();
      arrays_.push_back(std::make_unique<ZeroedArray>(n));
      fields_.push_back(arrays_.back()->get());
    }
    return;
  }
  // No room for the file beside the snapshot: NaN-filled arrays, the file written at the end.
  if (!loaded) data_.fields = EmptyData(layout_).fields;
  for (std::vector<double>& f : data_.fields) fields_.push_back(f.data());
}

double* ResultStore::BlockBuffer(std::uint64_t b) {
  double* have = block_buf_[b].load(std::memory_order_acquire);
  if (have) return have;
  double* fresh;
  {
    std::lock_guard<std::mutex> g(pool_mu_);
    if (pool_free_.empty()) {
      pool_all_.push_back(std::make_unique<double[]>(
          io::ResultImage::kBlockPoints * std::max<std::uint64_t>(1, layout_.payload())));
      pool_free_.push_back(pool_all_.back().get());
    }
    fresh = pool_free_.back();
    pool_free_.pop_back();
  }
  // Two workers may start the same block: one buffer is installed, the other goes back.
  if (block_buf_[b].compare_exchange_strong(have, fresh, std::memory_order_acq_rel)) return fresh;
  std::lock_guard<std::mutex> g(pool_mu_);
  pool_free_.push_back(fresh);
  return have;
}

void ResultStore::ScatterValues(std::uint64_t i, const double* payload) {
  constexpr std::uint64_t K = io::ResultImage::kBlockPoints;
  double* buf = pooled_ ? BlockBuffer(i / K) : nullptr;
  for (size_t k = 0; k < field_size_.size(); ++k) {
    double* to = buf ? buf + InBuffer(k, i % K) : fields_[k] + i * field_size_[k];
    std::copy_n(payload, field_size_[k], to);
    payload += field_size_[k];
  }
}

std::uint64_t ResultStore::InBuffer(size_t k, std::uint64_t j) const {
  return io::ResultImage::kBlockPoints * field_start_[k] + j * field_size_[k];
}

void ResultStore::FinishBlockFromPool(std::uint64_t b, bool write) {
  double* buf = block_buf_[b].load(std::memory_order_acquire);
  std::vector<const double*> values(field_size_.size(), nullptr);
  if (buf)
    for (size_t k = 0; k < values.size(); ++k) values[k] = buf + InBuffer(k, 0);
  const std::uint64_t base = b * io::ResultImage::kBlockPoints;
  if (write)
    image_.WriteBlock(b, values.data(), data_.status.data(), base);
  else
    image_.NoteBlock(b, values.data(), data_.status.data(), base);
  if (!buf) return;
  block_buf_[b].store(nullptr, std::memory_order_release);
  std::lock_guard<std::mutex> g(pool_mu_);
  pool_free_.push_back(buf);
}

void ResultStore::LeavePool() {
  constexpr std::uint64_t K = io::ResultImage::kBlockPoints;
  const std::uint64_t points = layout_.points();
  std::vector<std::unique_ptr<ZeroedArray>> arrays;
  for (std::uint64_t n : field_size_) arrays.push_back(std::make_unique<ZeroedArray>(points * n));
  for (std::uint64_t b = 0; b < image_.blocks(); ++b) {
    const std::uint64_t first = b * K, count = std::min(points, first + K) - first;
    const double* buf = block_buf_[b].load(std::memory_order_acquire);
    for (size_t k = 0; k < field_size_.size(); ++k) {
      double* to = arrays[k]->get() + first * field_size_[k];
      if (image_.written(b))
        image_.ReadBlock(b, k, to);
      else if (buf)
        std::copy_n(buf + InBuffer(k, 0), count * field_size_[k], to);
    }
  }
  arrays_ = std::move(arrays);
  for (size_t k = 0; k < arrays_.size(); ++k) fields_[k] = arrays_[k]->get();
  pooled_ = false;
  for (std::uint64_t b = 0; b < image_.blocks(); ++b) block_buf_[b].store(nullptr);
  std::lock_guard<std::mutex> g(pool_mu_);
  pool_free_.clear();
  pool_all_.clear();
}

void ResultStore::ResolveLeftReferences() {
  io::JournalHeader h;
  std::vector<JournalReference> refs;
  std::error_code ec;
  if (!fs::exists(fs::symlink_status(journal_path_, ec)) ||
      !io::ReadJournal(journal_path_, &h, [&](const io::JournalRecord& r) {
        if (r.payload == nullptr) refs.push_back({r.index, r.status, r.crc});
      }))
    return;
  // Another job's journal, or one of other records: Journal::Open refuses it below.
  if (!h.references() || h.job_hash != layout_.job_hash || h.payload != layout_.payload() ||
      h.points != layout_.points())
    return;
  // The values that match go into a journal of values written beside it, which then replaces
  // it (a rename: a kill leaves one or the other) and is replayed as any journal. Writing
  // them as a snapshot instead (113 MB for a 1000 x 1000 map) made a resume 0.5-0.7 s slower.
  const std::string tmp = journal_path_ + ".tmp";
  std::remove(tmp.c_str());
  io::JournalHeader values{h.job_hash, h.payload, h.points};
  {
    io::Journal j;
    j.Open(tmp, values, [](const io::JournalRecord&) {});
    std::vector<char> buf;
    auto flush = [&] {
      j.Append(buf);
      buf.clear();
    };
    ResolveReferences(ValuesFile(journal_path_, h), h, layout_, std::move(refs),
                      [&](std::uint64_t i, std::int32_t st, const double* payload) {
                        j.Encode(i, st, payload, &buf);
                        if (buf.size() >= (std::size_t(1) << 20)) flush();
                      });
    flush();
    j.Sync();
  }
  if (std::rename(tmp.c_str(), journal_path_.c_str()) != 0)
    throw RuntimeFailure("cannot rename " + tmp + " to " + journal_path_ + ": " +
                         std::strerror(errno));
  // The rename on disk too (the journal of references is gone once stale temporaries are).
  io::SyncFolderOf(journal_path_);
}

bool ResultStore::NeedsWork(std::int8_t status) const {
  const Outcome o = Outcome(status);
  return o == Outcome::kPending || (opt_.retry_failed && IsFailure(o));
}

void ResultStore::Start() {
  if (untouched_) return;  // nothing will be stored: no journal, no snapshots
  if (image_.active()) {
    // Per block of the file, the points still to be committed: at 0 the block is final.
    unfinished_.reset(new std::atomic<std::uint32_t>[image_.blocks()]);
    for (std::uint64_t b = 0; b < image_.blocks(); ++b) unfinished_[b].store(0);
    for (std::uint64_t i = 0; i < data_.status.size(); ++i)
      if (NeedsWork(data_.status[i])) unfinished_[i / io::ResultImage::kBlockPoints].fetch_add(1);
    // With references every point of a block with work is computed this run (a fresh run of
    // the whole grid) and written into place by its worker.
    placed_by_workers_.assign(image_.blocks(), 0);
    if (references_)
      for (std::uint64_t b = 0; b < image_.blocks(); ++b)
        placed_by_workers_[b] = unfinished_[b].load() > 0;
    blocks_ready_ = true;  // blocks with nothing to compute are written first
  }
  thread_stop_ = false;
  thread_ = std::thread([this] { Background(); });
}

bool ResultStore::Commit(FinishedPoints& p) {
  if (p.empty()) return true;
  if (failed()) {
    p.clear();
    return false;
  }
  const size_t n = layout_.payload();
  // Encoding needs no lock (it reads only the record size).
  p.scratch.clear();
  for (size_t k = 0; k < p.size(); ++k)
    journal_.Encode(p.index[k], p.status[k], p.payload.data() + k * n, &p.scratch);
  constexpr std::uint64_t K = io::ResultImage::kBlockPoints;
  try {
    // The values first, under a shared lock (points are disjoint). With references they also
    // go into the file, a run of consecutive points of one block at a time (one write per
    // field), from the block's buffer: before the records that point at them.
    std::shared_lock<std::shared_mutex> g(data_mu_);
    std::uint64_t run_first = 0, run_end = 0;
    auto place = [&] {
      if (references_ && run_end > run_first) {
        const double* buf = block_buf_[run_first / K].load(std::memory_order_acquire);
        for (size_t f = 0; f < field_size_.size(); ++f)
          image_.WritePoints(f, run_first, run_end - run_first, buf + InBuffer(f, run_first % K));
      }
      run_first = run_end;
    };
    for (size_t k = 0; k < p.size(); ++k) {
      const std::uint64_t i = p.index[k];
      if (i != run_end || i / K != run_first / K) {
        place();
        run_first = run_end = i;
      }
      ScatterValues(i, p.payload.data() + k * n);
      run_end = i + 1;
    }
    place();
  } catch (const RuntimeFailure& e) {
    // The file holding the journal's values cannot be written: the run fails, these points
    // unjournalled (computed again by a resume).
    Fail(e.what());
    ForgetValues(p);
    return false;
  }
  // Then the records, and the statuses with them, under the journal's mutex: an interval
  // snapshot (which takes it too) holds exactly the journalled points, and a batch the
  // journal refused (a full disk) leaves its points pending in memory, so that the run's
  // summary and final file count only what was stored.
  bool stored = false;
  {
    std::lock_guard<std::mutex> j(journal_mu_);
    if (!failed()) {
      try {
        try {
          journal_.Append(p.scratch);
        } catch (const RuntimeFailure&) {
          // A full disk: the file being written beside the sweep yields its space first
          // (Snapshot says why; not where it holds the journal's values); Append left the
          // journal a whole number of records.
          if (!DropImage()) throw;
          journal_.Append(p.scratch);
        }
        stored = true;
      } catch (const std::exception& e) {
        Fail(e.what());
      }
    }
    if (stored) {
      std::shared_lock<std::shared_mutex> g(data_mu_);
      // Counted per run of points in one block (a batch is mostly one or two blocks), then
      // taken off the block's count once, after the statuses (release): the store's thread
      // reads a block once its count is 0.
      bool block_done = false;
      std::uint64_t block = 0, counted = 0;
      auto settle = [&] {
        if (counted && unfinished_[block].fetch_sub(std::uint32_t(counted),
                                                    std::memory_order_acq_rel) == counted)
          block_done = true;
        counted = 0;
      };
      for (size_t k = 0; k < p.size(); ++k) {
        const std::uint64_t i = p.index[k];
        if (unfinished_ && i / K != block) {
          settle();
          block = i / K;
        }
        if (unfinished_ && NeedsWork(data_.status[i])) ++counted;
        data_.status[i] = std::int8_t(p.status[k]);
      }
      settle();
      appended_.fetch_add(p.size());
      if (block_done) {
        {
          std::lock_guard<std::mutex> t(thread_mu_);
          blocks_ready_ = true;
        }
        thread_cv_.notify_all();
      }
    }
  }
  if (!stored) ForgetValues(p);
  p.clear();
  return stored;
}

// What Commit scattered of a batch it could not journal goes back to NaN: those points keep
// their status (pending, or failed for a retry), whose values are NaN.
void ResultStore::ForgetValues(FinishedPoints& p) {
  std::shared_lock<std::shared_mutex> g(data_mu_);
  if (!pooled_) {  // a pooled block is written with NaN for every point still pending
    const std::vector<double> nan(layout_.payload(), std::numeric_limits<double>::quiet_NaN());
    for (std::uint64_t i : p.index) ScatterValues(i, nan.data());
  }
  p.clear();
}

void ResultStore::Background() {
  using Seconds = std::chrono::duration<double>;
  const auto sync_every =
      std::chrono::duration_cast<Clock::duration>(Seconds(opt_.journal_sync_seconds));
  const auto snap_every =
      std::chrono::duration_cast<Clock::duration>(Seconds(opt_.snapshot_seconds));
  auto next_sync = Clock::now() + sync_every, next_snap = Clock::now() + snap_every;
  while (true) {
    bool write_blocks = false;
    {
      std::unique_lock<std::mutex> g(thread_mu_);
      thread_cv_.wait_until(g, std::min(next_sync, next_snap),
                            [&] { return thread_stop_ || blocks_ready_; });
      if (thread_stop_) return;
      write_blocks = blocks_ready_;
      blocks_ready_ = false;
    }
    if (write_blocks) WriteFinishedBlocks();
    try {
      const auto now = Clock::now();
      if (now >= next_sync) {
        // fsync runs beside the appends (no lock); skipped when nothing new was appended.
        const std::uint64_t a = appended_.load();
        if (a != synced_.load()) {
          // The file's finished blocks first (with references: the values before the records
          // that point at them), so that the fsync at the end has only the last second's
          // left. Syncing each batch of blocks at once instead made the 2-thread 1000 x 1000
          // SLIP run slower here (bench_sweep, median of 5: 3.17 s against 2.61 s; the syncs
          // stall the workers' journal appends).
          SyncImage();
          journal_.Sync();
          synced_.store(a);
        }
        next_sync = now + sync_every;
      }
      if (now >= next_snap) {
        Snapshot();
        next_snap = now + snap_every;
      }
    } catch (const std::exception& e) {
      Fail(e.what());
      return;
    }
  }
}

// The file's blocks whose points are all committed, written beside the sweep (store thread).
// A failure there costs only the head start: the image is dropped and Finish writes the file
// whole, as without one.
bool ResultStore::WriteFinishedBlocks() {
  bool any = false;
  {
    std::unique_lock<std::mutex> g(image_mu_);
    if (!image_.active()) return false;
    try {
      for (std::uint64_t b = 0; b < image_.blocks(); ++b)
        if (!image_.written(b) && unfinished_[b].load(std::memory_order_acquire) == 0) {
          if (pooled_)  // with references, a block the workers wrote is only noted
            FinishBlockFromPool(b, !(references_ && placed_by_workers_[b]));
          else
            image_.WriteBlock(b, fields_.data(), data_.status.data());
          any = true;
        }
      return any;
    } catch (const RuntimeFailure&) {
      // Dropped below, with the locks in order.
    }
  }
  DropImageOrFail("cannot write the file beside the sweep");
  return false;
}

void ResultStore::SyncImage() {
  std::string why;
  {
    std::lock_guard<std::mutex> g(image_mu_);
    if (!image_.active()) return;
    try {
      image_.Sync();
      return;
    } catch (const RuntimeFailure& e) {
      why = e.what();
    }
  }
  DropImageOrFail(why);
}

// A failure of the file written beside the sweep costs only the head start: it is dropped
// and Finish writes the file whole, as without one. Where the pool held the values, they
// are first read back into whole arrays; if that fails too the run fails (the snapshot and
// the journal still hold every point).
void ResultStore::DropImageOrFail(const std::string& why) {
  try {
    // With references the file holds the journal's values: nothing to fall back on.
    if (!DropImage() && references_) Fail(why);
  } catch (const std::exception& e) {
    Fail(e.what());
  }
}

bool ResultStore::DropImage() {
  if (references_) return false;                    // it holds the journal's values
  std::unique_lock<std::shared_mutex> d(data_mu_);  // the pool is left with no Commit running
  std::lock_guard<std::mutex> g(image_mu_);
  if (!image_.active()) return false;
  if (pooled_) LeavePool();
  image_.Abandon();
  return true;
}

void ResultStore::Snapshot() {
  try {
    SnapshotOnce();
  } catch (const RuntimeFailure&) {
    // With references the journal and the file beside the sweep hold every point: an
    // interval snapshot that does not fit is skipped (the old one stays whole).
    if (references_) return;
    // The file being written beside the sweep takes a whole file's disk for the whole run:
    // where the snapshot or the journal's rewrite then no longer fits, it yields and the run
    // goes on as it would without it (the file written whole at the end).
    if (!DropImage()) throw;
    SnapshotOnce();
  }
}

void ResultStore::SnapshotOnce() {
  std::uint64_t in_copy;
  CopyFields(&in_copy);
  io::WriteResultFile(output_, layout_, copy_, provenance_("running"));
  journal_.DropBefore(in_copy, journal_mu_);  // the snapshot now holds those records
  snapshots_.fetch_add(1);
}

void ResultStore::CopyFields(std::uint64_t* in_copy) {
  constexpr std::uint64_t K = io::ResultImage::kBlockPoints;
  const std::uint64_t points = layout_.points();
  copy_.fields.resize(field_size_.size());
  for (size_t k = 0; k < field_size_.size(); ++k) copy_.fields[k].resize(points * field_size_[k]);
  std::vector<std::uint64_t> from_file;  // blocks the pool has written: read back below
  {
    // Both locks, in order, only for the copy (the arrays' bytes: ~5 ms for 18 MB here).
    std::lock_guard<std::mutex> j(journal_mu_);
    std::unique_lock<std::shared_mutex> d(data_mu_);
    copy_.status = data_.status;
    if (!pooled_) {
      for (size_t k = 0; k < fields_.size(); ++k)
        std::copy_n(fields_[k], points * field_size_[k], copy_.fields[k].data());
    } else {
      std::lock_guard<std::mutex> g(image_mu_);
      for (std::uint64_t b = 0; b < image_.blocks(); ++b) {
        const std::uint64_t first = b * K, count = std::min(points, first + K) - first;
        if (const double* buf = block_buf_[b].load(std::memory_order_acquire)) {
          for (size_t k = 0; k < field_size_.size(); ++k)
            std::copy_n(buf + InBuffer(k, 0), count * field_size_[k],
                        copy_.fields[k].data() + first * field_size_[k]);
        } else if (image_.written(b)) {
          from_file.push_back(b);
        }
      }
    }
    if (in_copy) *in_copy = journal_.records();
  }
  // A written block is final (all its points committed): read without holding up the workers.
  // If the file was dropped meanwhile, its blocks are in the whole arrays (LeavePool).
  if (!from_file.empty()) {
    std::lock_guard<std::mutex> g(image_mu_);
    for (std::uint64_t b : from_file)
      for (size_t k = 0; k < field_size_.size(); ++k) {
        double* to = copy_.fields[k].data() + b * K * field_size_[k];
        if (image_.active()) {
          image_.ReadBlock(b, k, to);
        } else {
          const std::uint64_t count = std::min(points, (b + 1) * K) - b * K;
          std::copy_n(fields_[k] + b * K * field_size_[k], count * field_size_[k], to);
        }
      }
  }
  // A point never computed reads 0 in the zeroed arrays: NaN in the snapshot, as in any file.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (std::uint64_t i = 0; i < copy_.status.size(); ++i) {
    if (!NeverComputed(Outcome(copy_.status[i]))) continue;
    for (size_t k = 0; k < copy_.fields.size(); ++k) {
      const std::uint64_t n = layout_.fields[k].size();
      std::fill(copy_.fields[k].begin() + std::ptrdiff_t(i * n),
                copy_.fields[k].begin() + std::ptrdiff_t((i + 1) * n), nan);
    }
  }
}

void ResultStore::Fail(const std::string& why) {
  std::lock_guard<std::mutex> g(error_mu_);
  if (error_.empty()) error_ = why;
  failed_.store(true);
}

std::string ResultStore::error() const {
  std::lock_guard<std::mutex> g(error_mu_);
  return error_;
}

void ResultStore::StopThread() {
  if (!thread_.joinable()) return;
  {
    std::lock_guard<std::mutex> g(thread_mu_);
    thread_stop_ = true;
  }
  thread_cv_.notify_all();
  thread_.join();
}

void ResultStore::Finish(const std::string& state, bool complete) {
  StopThread();  // waits for a snapshot in progress
  if (untouched_) return;
  copy_ = {};
  // The snapshot is durable (fsync'd, renamed, directory fsync'd) before the journal is
  // dropped, so the journal needs no fsync of its own here.
  if (image_.active()) {
    if (pooled_) {
      for (std::uint64_t b = 0; b < image_.blocks(); ++b)
        if (!image_.written(b)) FinishBlockFromPool(b, true);
    }
    image_.Commit(pooled_ ? nullptr : fields_.data(), data_.status, provenance_(state));
  } else if (arrays_.empty()) {  // the fields are data_'s (NaN where nothing was computed)
    io::WriteResultFile(output_, layout_, data_, provenance_(state));
  } else {  // the image was dropped: its zeroed arrays hold no NaN where nothing was computed
    CopyFields(nullptr);
    io::WriteResultFile(output_, layout_, copy_, provenance_(state));
  }
  if (complete) {
    journal_.Close();
    std::error_code ec;
    fs::remove(journal_path_, ec);
  } else {
    journal_.Truncate();
    journal_.Close();
  }
}

}  // namespace hopstab::jobs
