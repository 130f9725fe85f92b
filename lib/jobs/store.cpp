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
#include "jobs/sweep_state.hpp"

namespace hopstab::jobs {
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

// The output's folder must exist (created if we can) and really be writable (access() says
// yes to root on read-only or virtual file systems). A probe file of a name no one can
// predict (io::CreateUniqueTemp: O_EXCL|O_NOFOLLOW) gets one byte, written and fsync'd.
// Not writable (EACCES, EROFS, EPERM, no such folder, ...): an output conflict, exit 4,
// thrown here. No space (ENOSPC, EDQUOT, EFBIG): returned as the reason, so that the caller
// can still leave a complete result untouched (exit 0) and otherwise fail with exit 3.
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

ResultStore::~ResultStore() { StopThread(); }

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
  const io::JournalHeader jh{layout.job_hash, std::uint32_t(layout.payload()), layout.points()};
  journal_.Open(paths.journal, jh, [&](const io::JournalRecord& r) {
    ApplyRecord(layout_, r.index, r.status, r.payload, data_.status.data(), fields_.data());
    ++replayed_;
  });
}

void ResultStore::MakeFields(bool loaded) {
  fields_.clear();
  arrays_.clear();
  std::string why;
  if (image_.Create(output_, layout_, data_.status, &why)) {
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
  bool block_done = false;
  {
    std::shared_lock<std::shared_mutex> g(data_mu_);
    // Counted per run of points in one block (a batch is mostly one or two blocks), then
    // taken off the block's count once, after the values (release): the store's thread reads
    // a block once its count is 0.
    std::uint64_t block = 0, counted = 0;
    auto settle = [&] {
      if (counted && unfinished_[block].fetch_sub(std::uint32_t(counted),
                                                  std::memory_order_acq_rel) == counted)
        block_done = true;
      counted = 0;
    };
    for (size_t k = 0; k < p.size(); ++k) {
      const std::uint64_t i = p.index[k];
      if (unfinished_ && i / io::ResultImage::kBlockPoints != block) {
        settle();
        block = i / io::ResultImage::kBlockPoints;
      }
      if (unfinished_ && NeedsWork(data_.status[i])) ++counted;
      ApplyRecord(layout_, i, p.status[k], p.payload.data() + k * n, data_.status.data(),
                  fields_.data());
    }
    settle();
  }
  if (block_done) {
    {
      std::lock_guard<std::mutex> g(thread_mu_);
      blocks_ready_ = true;
    }
    thread_cv_.notify_all();
  }
  bool stored = false;
  {
    std::lock_guard<std::mutex> j(journal_mu_);
    if (!failed()) {
      try {
        try {
          journal_.Append(p.scratch);
        } catch (const RuntimeFailure&) {
          // A full disk: the file being written beside the sweep yields its space first
          // (Snapshot says why); Append left the journal a whole number of records.
          if (!DropImage()) throw;
          journal_.Append(p.scratch);
        }
        appended_.fetch_add(p.size());
        stored = true;
      } catch (const std::exception& e) {
        Fail(e.what());
      }
    }
  }
  p.clear();
  return stored;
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
          journal_.Sync();
          synced_.store(a);
          // The file's finished blocks too, so that the fsync at the end has only the last
          // second's left. Syncing each batch of blocks at once instead made the 2-thread
          // 1000 x 1000 SLIP run slower here (bench_sweep, median of 5: 3.17 s against
          // 2.61 s; the syncs stall the workers' journal appends).
          SyncImage();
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
  std::unique_lock<std::mutex> g(image_mu_);
  if (!image_.active()) return false;
  bool any = false;
  try {
    for (std::uint64_t b = 0; b < image_.blocks(); ++b)
      if (!image_.written(b) && unfinished_[b].load(std::memory_order_acquire) == 0) {
        image_.WriteBlock(b, fields_.data(), data_.status.data());
        any = true;
      }
  } catch (const RuntimeFailure&) {
    image_.Abandon();
    return false;
  }
  return any;
}

void ResultStore::SyncImage() {
  std::lock_guard<std::mutex> g(image_mu_);
  if (!image_.active()) return;
  try {
    image_.Sync();
  } catch (const RuntimeFailure&) {
    image_.Abandon();
  }
}

bool ResultStore::DropImage() {
  std::lock_guard<std::mutex> g(image_mu_);
  if (!image_.active()) return false;
  image_.Abandon();
  return true;
}

void ResultStore::Snapshot() {
  try {
    SnapshotOnce();
  } catch (const RuntimeFailure&) {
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
  {
    // Both locks, in order, only for the copy (the arrays' bytes: ~5 ms for 18 MB here).
    std::lock_guard<std::mutex> j(journal_mu_);
    std::unique_lock<std::shared_mutex> d(data_mu_);
    copy_.status = data_.status;
    copy_.fields.resize(fields_.size());
    for (size_t k = 0; k < fields_.size(); ++k)
      copy_.fields[k].assign(fields_[k], fields_[k] + layout_.points() * layout_.fields[k].size());
    if (in_copy) *in_copy = journal_.records();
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
    image_.Commit(fields_.data(), data_.status, provenance_(state));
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
