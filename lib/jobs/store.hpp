// The result store of one run (docs/ARCHITECTURE.md, "Crash safety"): the output lock, what
// a previous run left (snapshot + journal replay), the in-memory result arrays, the journal
// of finished points, the HDF5 snapshots at the start and every snapshot_seconds, and the
// final file, written block by block beside the sweep (io/result_image.hpp) or, without room
// for it, whole at the end.
//
// Workers call Commit() concurrently: the points' values are scattered into the arrays (or
// the block pool's buffers) under a shared lock (points are disjoint), with references they
// are written into the file beside the sweep, then their records are appended to the journal
// under its mutex, and their statuses set before that mutex is released. An interval
// snapshot, on the store's own thread, takes both exclusively only to copy the arrays and
// note how many records the journal holds (P); it writes the HDF5 file from the copy with no
// lock held, then drops the journal's first P records (the copy holds them;
// Journal::DropBefore). So the copy holds exactly the journalled points, a snapshot never
// misses one while the workers never wait for HDF5, and a batch the journal refused stays
// pending in memory too (the run's summary counts only what was stored).
// While the sweep runs, the store's thread is the only one calling HDF5 (the library as
// linked is not built thread-safe): nothing else may touch HDF5 between Start and Finish.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <shared_mutex>
#include <string>
#include <thread>
#include <vector>

#include "io/journal.hpp"
#include "io/lock.hpp"
#include "io/result_file.hpp"
#include "io/result_image.hpp"
#include "jobs/sweep.hpp"
#include "jobs/sweep_state.hpp"

namespace hopstab::jobs {

struct StoreOptions {
  bool restart = false;               // discard what a previous run of the job left
  bool retry_failed = false;          // failed points are work too (see Untouched)
  double journal_sync_seconds = 1.0;  // fsync the journal at most this often
  double snapshot_seconds = 60.0;     // interval snapshots (measured from the last one's start)
  std::string job_file;               // for messages ("JOB: job.output: ...")
};

// Provenance of a snapshot in `state` (running | stopped | error | complete); called from
// the store's thread too, so it must be thread-safe.
using ProvenanceFn = std::function<io::Provenance(const std::string& state)>;

class ResultStore {
 public:
  ResultStore() = default;
  ~ResultStore();  // stops the store's thread (no final snapshot: call Finish for that)
  ResultStore(const ResultStore&) = delete;
  ResultStore& operator=(const ResultStore&) = delete;

  // Locks `output`, loads the snapshot of a previous run of this job and replays its journal
  // on top (unless restart), writes the first snapshot if there is none (a journal never
  // exists without one) and opens the journal. Throws OutputConflict (locked by another run,
  // another job or shard, not a hopstab file) or RuntimeFailure (I/O).
  void Open(const std::string& output, const io::ResultLayout& layout, const StoreOptions& opt,
            ProvenanceFn provenance);

  // The points' outcomes and field k's values (points * field size, point-major); read them
  // only while no Commit can run (before Start, after Finish). Where the final file is written
  // beside the sweep, a point never computed reads 0 here (NaN in every file); where its
  // blocks are filled one by one (pooled(): a fresh run) there are no whole arrays, and
  // field() is null: the values are in the file.
  const std::vector<std::int8_t>& status() const { return data_.status; }
  const double* field(size_t k) const { return pooled_ ? nullptr : fields_[k]; }
  bool pooled() const { return pooled_; }
  // The journal holds references: the workers write the values into the file written beside
  // the sweep themselves (a fresh run of the whole grid, pooled).
  bool references() const { return references_; }
  const io::Provenance& previous() const { return previous_; }  // of the file loaded
  std::uint64_t replayed() const { return replayed_; }          // journal records applied

  // Starts the store's thread: journal fsync and interval snapshots.
  void Start();
  // Thread-safe. Stores finished points (arrays, then journal) and empties `points`; after
  // an I/O failure drops them (the run stops: see failed()) and returns false.
  bool Commit(FinishedPoints& points);
  bool failed() const { return failed_.load(std::memory_order_relaxed); }
  std::string error() const;
  std::uint64_t interval_snapshots() const { return snapshots_.load(); }
  // True when Open found nothing to compute (a complete file, no journal; with retry_failed
  // no failures either): no journal is opened, Start and Finish write nothing, the file is
  // left as it is. Commit must not be called then.
  bool untouched() const { return untouched_; }

  // Stops the store's thread, writes the final snapshot in `state`, then deletes the journal
  // if `complete`, else empties it. Throws RuntimeFailure (the journal is then kept).
  void Finish(const std::string& state, bool complete);

 private:
  void MakeFields(bool loaded);          // fields_ or the block pool, and image_ if it can be made
  double* BlockBuffer(std::uint64_t b);  // block b's buffer, taken from the pool if it has none
  void ScatterValues(std::uint64_t i, const double* payload);  // point i's values, not status
  void ForgetValues(FinishedPoints& p);
  // Where field k of point j is in a block's buffer (doubles from its start).
  std::uint64_t InBuffer(size_t k, std::uint64_t j) const;
  // Writes block b from its buffer (NaN for points without one), or with !write only notes its
  // CRCs, then hands the buffer back; under image_mu_ (store thread or Finish).
  void FinishBlockFromPool(std::uint64_t b, bool write);
  void LeavePool();  // whole arrays from the file and the buffers; data_mu_, image_mu_ held
  // A killed run's journal of references becomes a journal of values: read from that run's
  // file, checked against their CRCs. Before stale temporaries (that file) go.
  void ResolveLeftReferences();
  bool NeedsWork(std::int8_t status) const;
  bool WriteFinishedBlocks();  // true if it wrote any
  void SyncImage();
  // True if there was an image to drop; thread-safe (data_mu_, image_mu_); throws
  // RuntimeFailure if the pool's values cannot be read back (the image is then kept).
  bool DropImage();
  void DropImageOrFail(const std::string& why);
  void SnapshotOnce();
  void CopyFields(std::uint64_t* in_copy);  // copy_ := the fields, NaN where not computed
  void Background();
  void Snapshot();
  void Fail(const std::string& why);
  void StopThread();

  std::string output_, journal_path_;
  io::ResultLayout layout_;
  StoreOptions opt_;
  ProvenanceFn provenance_;
  io::OutputLock lock_;
  io::Journal journal_;
  // Under data_mu_ while the sweep runs: the status, and the fields through fields_, which
  // point into data_.fields (loaded, or NaN-filled without an image) or into arrays_.
  io::ResultData data_;
  std::vector<std::unique_ptr<ZeroedArray>> arrays_;
  std::vector<double*> fields_;
  // The block pool (pooled_): a fresh run whose file is written beside the sweep keeps no whole
  // arrays. Each block of the file (ResultImage::kBlockPoints points) being filled has a buffer
  // (field k at kBlockPoints * field_start_[k], point-major), written into the file and handed
  // back to the pool once the block is finished: a 1000 x 1000 map touches a few MB of memory
  // instead of 113 MB, whose first touch cost the workers 0.1-0.15 s of page faults here.
  bool pooled_ = false;
  bool references_ = false;
  std::vector<char> placed_by_workers_;  // per block (references_): its values are in place
  std::vector<std::uint64_t> field_size_, field_start_;  // doubles per point; buffer offsets
  std::unique_ptr<std::atomic<double*>[]> block_buf_;    // per block, while it is being filled
  std::mutex pool_mu_;
  std::vector<double*> pool_free_;
  std::vector<std::unique_ptr<double[]>> pool_all_;
  io::ResultImage image_;  // the final file, written beside the sweep (store thread)
  std::mutex image_mu_;    // image_ while the sweep runs; lock order journal_mu_ -> data_mu_ ->
                           // image_mu_
  std::unique_ptr<std::atomic<std::uint32_t>[]> unfinished_;  // per block of image_
  bool blocks_ready_ = false;                                 // under thread_mu_
  io::ResultData copy_;  // the interval snapshot's copy (store thread only)
  io::Provenance previous_;
  std::uint64_t replayed_ = 0;
  bool untouched_ = false;

  std::shared_mutex data_mu_;  // shared: scatter; exclusive: snapshot copy
  std::mutex journal_mu_;      // Append; lock order journal_mu_ -> data_mu_
  std::atomic<std::uint64_t> appended_{0}, synced_{0}, snapshots_{0};
  std::atomic<bool> failed_{false};
  mutable std::mutex error_mu_;
  std::string error_;

  std::thread thread_;
  std::mutex thread_mu_;
  std::condition_variable thread_cv_;
  bool thread_stop_ = false;
};

}  // namespace hopstab::jobs
