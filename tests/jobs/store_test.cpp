// The result store on its own (no job, no analysis): lock, first snapshot, commit -> journal,
// replay on reopen, final snapshot and journal removal, refusal of another job's file, and
// crash safety under interval snapshots: a child process commits points while the store's
// thread snapshots every few milliseconds, is SIGKILLed at a random moment, and every point
// it had committed must be in the snapshot + journal with its exact payload.
#include "jobs/store.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <random>
#include <thread>

#include "../support/temp_dir_test.hpp"
#include "common/errors.hpp"
#include "common/status.hpp"
#include "io/journal.hpp"
#include "jobs/sweep_state.hpp"

namespace hopstab::jobs {
namespace {
namespace fs = std::filesystem;

// A field without dims, labels or the run-dependent flag.
io::FieldLayout Field(std::string name, std::string units, std::string doc,
                      std::vector<std::uint64_t> shape) {
  io::FieldLayout f;
  f.name = std::move(name);
  f.units = std::move(units);
  f.doc = std::move(doc);
  f.shape = std::move(shape);
  return f;
}

// n points on one axis; fields: "a" (scalar) and "b" (3 per point).
io::ResultLayout MakeLayout(std::uint64_t n, const std::string& hash = "0123456789abcdef") {
  io::ResultLayout L;
  L.job_name = "store_test";
  L.analysis = "map";
  L.model = "slip";
  L.job_hash = hash;
  L.canonical = "job.name = store_test\n";
  L.grid_mode = "cartesian";
  L.shape = {n};
  io::AxisLayout ax;
  ax.name = "x";
  ax.key = "analysis.x";
  ax.units = "m";
  for (std::uint64_t i = 0; i < n; ++i) ax.values.push_back(double(i));
  L.axes.push_back(ax);
  L.fields.push_back(Field("a", "m", "scalar", {}));
  L.fields.push_back(Field("b", "1", "vector", {3}));
  return L;
}

// The payload of point i: a = i + 0.5, b = (i, -i, 1 / (i + 1)); independent of the store.
void Payload(std::uint64_t i, double* p) {
  p[0] = double(i) + 0.5;
  p[1] = double(i);
  p[2] = -double(i);
  p[3] = 1.0 / double(i + 1);
}

io::Provenance Prov(const std::string& state) {
  io::Provenance p;
  p.text["state"] = state;
  return p;
}

void Add(FinishedPoints& f, std::uint64_t i, Outcome o = Outcome::kOk) {
  double p[4];
  Payload(i, p);
  f.index.push_back(i);
  f.status.push_back(std::int32_t(o));
  f.payload.insert(f.payload.end(), p, p + 4);
}

// Checks point i of loaded data: committed -> ok with the exact payload.
::testing::AssertionResult Holds(const io::ResultData& D, std::uint64_t i) {
  double p[4];
  Payload(i, p);
  if (D.status[i] != std::int8_t(Outcome::kOk))
    return ::testing::AssertionFailure() << "point " << i << " status " << int(D.status[i]);
  if (D.fields[0][i] != p[0] || D.fields[1][3 * i] != p[1] || D.fields[1][3 * i + 1] != p[2] ||
      D.fields[1][3 * i + 2] != p[3])
    return ::testing::AssertionFailure()
           << "point " << i << " payload differs: " << D.fields[0][i] << " " << D.fields[1][3 * i]
           << " " << D.fields[1][3 * i + 1] << " " << D.fields[1][3 * i + 2];
  return ::testing::AssertionSuccess();
}

// The same for a store's point i, before Start.
::testing::AssertionResult Holds(const ResultStore& s, std::uint64_t i) {
  io::ResultData D;
  D.status = s.status();
  D.fields.emplace_back(s.field(0), s.field(0) + s.status().size());
  D.fields.emplace_back(s.field(1), s.field(1) + 3 * s.status().size());
  return Holds(D, i);
}

class StoreTest : public test_support::TempDirTest {
 protected:
  StoreTest() : TempDirTest("hopstab_store_") {}
  void SetUp() override {
    TempDirTest::SetUp();
    out_ = Path("out.h5");
  }
  std::string out_;
};

TEST_F(StoreTest, CommitsAreJournalledReplayedAndFinished) {
  const auto L = MakeLayout(50);
  StoreOptions o;
  o.job_file = "store_test.ini";
  {
    ResultStore s;
    s.Open(out_, L, o, Prov);
    // The first snapshot exists before any point (a journal never exists without one).
    ASSERT_TRUE(fs::exists(out_));
    ASSERT_TRUE(fs::exists(out_ + ".journal"));
    // The output is locked while the store is open.
    ResultStore other;
    EXPECT_THROW(other.Open(out_, L, o, Prov), OutputConflict);
    s.Start();
    FinishedPoints f;
    for (std::uint64_t i = 0; i < 50; i += 2) Add(f, i);
    s.Commit(f);
    EXPECT_TRUE(f.empty());
    EXPECT_FALSE(s.failed());
    // Destroyed without Finish: what a kill leaves (snapshot all pending + the journal).
  }
  {
    io::ResultLayout L2;
    io::ResultData D;
    ASSERT_TRUE(LoadSweep(out_, &L2, &D, nullptr, nullptr));
    for (std::uint64_t i = 0; i < 50; ++i) {
      if (i % 2 == 0)
        EXPECT_TRUE(Holds(D, i));
      else
        EXPECT_EQ(D.status[i], std::int8_t(Outcome::kPending)) << i;
    }
  }
  {
    ResultStore s;
    s.Open(out_, L, o, Prov);
    EXPECT_EQ(s.replayed(), 25u);
    EXPECT_TRUE(Holds(s, 10));
    s.Start();
    FinishedPoints f;
    for (std::uint64_t i = 1; i < 50; i += 2) Add(f, i);
    s.Commit(f);
    s.Finish("complete", true);
  }
  // Complete: no journal, and the snapshot alone holds every point.
  EXPECT_FALSE(fs::exists(out_ + ".journal"));
  io::ResultLayout L3;
  io::ResultData D;
  io::Provenance P;
  io::ReadResultFile(out_, &L3, &D, &P, true);
  EXPECT_EQ(P.text["state"], "complete");
  for (std::uint64_t i = 0; i < 50; ++i) EXPECT_TRUE(Holds(D, i));
  // Another job's file is refused, and left as it was.
  ResultStore s;
  EXPECT_THROW(s.Open(out_, MakeLayout(50, "fedcba9876543210"), o, Prov), OutputConflict);
}

TEST_F(StoreTest, IncompleteFinishEmptiesTheJournal) {
  const auto L = MakeLayout(20);
  ResultStore s;
  s.Open(out_, L, StoreOptions{}, Prov);
  s.Start();
  FinishedPoints f;
  Add(f, 3);
  s.Commit(f);
  s.Finish("stopped", false);
  std::uint64_t records = 0;  // the header alone
  ASSERT_TRUE(
      io::ReadJournal(out_ + ".journal", nullptr, [&](const io::JournalRecord&) { ++records; }));
  EXPECT_EQ(records, 0u);
  io::ResultLayout L2;
  io::ResultData D;
  ASSERT_TRUE(LoadSweep(out_, &L2, &D, nullptr, nullptr));
  EXPECT_TRUE(Holds(D, 3));
  EXPECT_EQ(D.status[4], std::int8_t(Outcome::kPending));
}

TEST_F(StoreTest, IntervalSnapshotsDropJournalledRecordsButNeverAPoint) {
  // Points committed one by one from two threads while snapshots run every 5 ms.
  const std::uint64_t n = 4000;
  const auto L = MakeLayout(n);
  StoreOptions o;
  o.snapshot_seconds = 0.005;
  o.journal_sync_seconds = 0.002;
  ResultStore s;
  s.Open(out_, L, o, Prov);
  s.Start();
  auto work = [&](std::uint64_t first, std::uint64_t end) {
    FinishedPoints f;
    for (std::uint64_t i = first; i < end; i += 2) {
      Add(f, i);
      s.Commit(f);
      if (i % 64 == 0) std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
  };
  // First half, then two more completed snapshots (the second of them started after the
  // first half was stored, so it drops those records), then the second half.
  std::thread t0(work, 0, n / 2), t1(work, 1, n / 2);
  t0.join();
  t1.join();
  const std::uint64_t c0 = s.interval_snapshots();
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (s.interval_snapshots() < c0 + 2 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  std::thread t2(work, n / 2, n), t3(work, n / 2 + 1, n);
  t2.join();
  t3.join();
  EXPECT_FALSE(s.failed()) << s.error();
  EXPECT_GE(s.interval_snapshots(), c0 + 2);
  // Before the final snapshot: the last interval snapshot + the journal hold every point, and
  // the journal was shortened (it holds fewer records than were committed).
  io::ResultLayout L2;
  io::ResultData D;
  std::uint64_t in_journal = 0;
  // Read beside the live snapshot thread: without the forked child (io::SetChildReadGuard).
  io::SetChildReadGuard(false);
  const bool loaded = LoadSweep(out_, &L2, &D, nullptr, &in_journal);
  io::SetChildReadGuard(true);
  ASSERT_TRUE(loaded);
  for (std::uint64_t i = 0; i < n; ++i) ASSERT_TRUE(Holds(D, i));
  EXPECT_LT(in_journal, n);
  s.Finish("complete", true);
}

TEST_F(StoreTest, SigkillDuringIntervalSnapshotsLosesNoCommittedPoint) {
  const std::uint64_t n = 50000;  // 2 MB of arrays: each snapshot takes a while to write
  const auto L = MakeLayout(n);
  std::mt19937 rng(12345);
  bool snapshot_seen = false;
  int kills = 0;
  for (int round = 0; round < 6; ++round) {
    fs::remove(out_);
    fs::remove(out_ + ".journal");
    int pipefd[2];
    ASSERT_EQ(pipe(pipefd), 0);
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {  // child: commit points, report each batch once Commit returned
      close(pipefd[0]);
      StoreOptions o;
      o.snapshot_seconds = 0.01;
      o.journal_sync_seconds = 0.005;
      ResultStore s;
      s.Open(out_, L, o, Prov);
      s.Start();
      FinishedPoints f;
      for (std::uint64_t i = 0; i < n; ++i) {
        Add(f, (i * 7919) % n);  // scattered over the grid
        if (f.size() == 64 || i + 1 == n) {
          std::vector<std::uint64_t> idx = f.index;
          s.Commit(f);
          if (write(pipefd[1], idx.data(), idx.size() * 8) < 0) _exit(3);
          usleep(500);  // >= 0.4 s in all, so the kills land mid-run
        }
      }
      s.Finish("complete", true);
      _exit(0);
    }
    close(pipefd[1]);
    std::this_thread::sleep_for(std::chrono::milliseconds(80 + 50 * round + rng() % 100));
    kill(pid, SIGKILL);
    std::vector<std::uint64_t> committed;
    std::uint64_t buf[512];
    ssize_t got;
    std::vector<char> bytes;
    while ((got = read(pipefd[0], buf, sizeof buf)) > 0)
      bytes.insert(bytes.end(), reinterpret_cast<char*>(buf), reinterpret_cast<char*>(buf) + got);
    close(pipefd[0]);
    int status = 0;
    waitpid(pid, &status, 0);
    const bool killed = WIFSIGNALED(status);
    kills += killed;
    committed.resize(bytes.size() / 8);
    std::memcpy(committed.data(), bytes.data(), committed.size() * 8);
    if (!fs::exists(out_)) {  // killed before the first snapshot: nothing may be committed
      ASSERT_TRUE(committed.empty()) << "round " << round;
      continue;
    }
    io::ResultLayout L2;
    io::ResultData D;
    ASSERT_TRUE(LoadSweep(out_, &L2, &D, nullptr, nullptr)) << "round " << round;
    for (std::uint64_t i : committed) ASSERT_TRUE(Holds(D, i)) << "round " << round;
    // Nothing beyond what was computed, and no point with a wrong payload.
    for (std::uint64_t i = 0; i < n; ++i)
      if (D.status[i] == std::int8_t(Outcome::kOk)) {
        ASSERT_TRUE(Holds(D, i));
      }
    // Did an interval snapshot hold points (the snapshot alone, without the journal)?
    io::ResultData S;
    io::ReadResultFile(out_, &L2, &S, nullptr, true);
    if (killed)
      for (std::int8_t st : S.status) snapshot_seen |= st == std::int8_t(Outcome::kOk);
  }
  EXPECT_GE(kills, 3) << "the child finished before most kills: nothing was tested";
  EXPECT_TRUE(snapshot_seen) << "no kill came after an interval snapshot: the test saw none";
}

}  // namespace
}  // namespace hopstab::jobs

namespace hopstab::jobs {
namespace {

// Commits points [first, end) with stride `step`, in batches of `batch`.
void CommitRange(ResultStore& s, std::uint64_t first, std::uint64_t end, std::uint64_t step,
                 size_t batch) {
  FinishedPoints f;
  for (std::uint64_t i = first; i < end; i += step) {
    Add(f, i);
    if (f.size() == batch) s.Commit(f);
  }
  s.Commit(f);
}

TEST_F(StoreTest, AFreshRunFillsTheFileBlockByBlockFromThePool) {
  // Three and a half blocks of the file (ResultImage::kBlockPoints = 4096); the blocks finish
  // out of order, and an interval snapshot reads the written ones back from the file.
  const std::uint64_t n = 3 * 4096 + 1000;
  const auto L = MakeLayout(n);
  StoreOptions o;
  o.snapshot_seconds = 0.02;
  o.job_file = "store_test.ini";
  ResultStore s;
  s.Open(out_, L, o, Prov);
  ASSERT_TRUE(s.pooled());
  EXPECT_EQ(s.field(0), nullptr);
  s.Start();
  CommitRange(s, 2 * 4096, n, 1, 300);     // blocks 2 and 3
  CommitRange(s, 0, 4096, 1, 300);         // block 0
  CommitRange(s, 4096, 2 * 4096, 2, 300);  // half of block 1
  const std::uint64_t c0 = s.interval_snapshots();
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (s.interval_snapshots() < c0 + 2 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  ASSERT_GE(s.interval_snapshots(), c0 + 2);
  {
    io::ResultLayout L2;
    io::ResultData D;
    io::SetChildReadGuard(false);
    const bool loaded = LoadSweep(out_, &L2, &D, nullptr, nullptr);
    io::SetChildReadGuard(true);
    ASSERT_TRUE(loaded);
    for (std::uint64_t i = 0; i < n; ++i) {
      if (i / 4096 == 1 && i % 2 == 1)
        ASSERT_EQ(D.status[i], std::int8_t(Outcome::kPending)) << i;
      else
        ASSERT_TRUE(Holds(D, i));
    }
  }
  CommitRange(s, 4096 + 1, 2 * 4096, 2, 300);
  s.Finish("complete", true);
  EXPECT_FALSE(s.failed()) << s.error();
  io::ResultLayout L3;
  io::ResultData D;
  io::ReadResultFile(out_, &L3, &D, nullptr, true);
  for (std::uint64_t i = 0; i < n; ++i) ASSERT_TRUE(Holds(D, i));
}

TEST_F(StoreTest, AFileThatYieldsItsDiskKeepsThePoolsValues) {
  // The file written beside the sweep is dropped when a snapshot meets a full disk (here a
  // file-size limit below a snapshot's size); the values of the blocks it had written then
  // exist only in it, and must be read back before it goes. Finish writes the file whole.
  // A shard (the even points): pooled, but its journal holds the values (no references).
  // In a child process: the limit is per process, and HDF5's exit-time clean-up crashes on a
  // snapshot it could not close (the binary ends with _Exit then: apps/hopstab/main_dispatch).
  const std::uint64_t n = 2 * (3 * 4096 + 1000);
  auto L = MakeLayout(n);
  L.shard_index = 1;  // shards are 1-based: shard 1 of 2 holds the even points
  L.shard_count = 2;
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    int code = 0;
    try {
      StoreOptions o;
      o.snapshot_seconds = 0.02;
      o.job_file = "store_test.ini";
      ResultStore s;
      s.Open(out_, L, o, Prov);
      if (!s.pooled() || s.references()) std::_Exit(2);
      s.Start();
      CommitRange(s, 0, n, 2, 500);
      // Every block is finished: wait until the store's thread has written them (the next
      // snapshot is taken after that), then limit file sizes below a snapshot's.
      const std::uint64_t c0 = s.interval_snapshots();
      const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
      while (s.interval_snapshots() < c0 + 1 && std::chrono::steady_clock::now() < deadline)
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
      if (s.interval_snapshots() < c0 + 1) std::_Exit(3);
      struct rlimit old;
      getrlimit(RLIMIT_FSIZE, &old);
      signal(SIGXFSZ, SIG_IGN);
      struct rlimit lim = old;
      lim.rlim_cur = 64 * 1024;
      setrlimit(RLIMIT_FSIZE, &lim);
      // The next snapshot fails, the file yields (its blocks read back), the retry fails too:
      // the run fails, with every committed point still held.
      const auto deadline2 = std::chrono::steady_clock::now() + std::chrono::seconds(30);
      while (!s.failed() && std::chrono::steady_clock::now() < deadline2)
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
      setrlimit(RLIMIT_FSIZE, &old);
      if (!s.failed()) code = 4;
      if (s.pooled()) code = 5;
      s.Finish("error", false);
    } catch (...) {
      code = 6;
    }
    std::_Exit(code);
  }
  int wst = 0;
  ASSERT_EQ(waitpid(child, &wst, 0), child);
  ASSERT_TRUE(WIFEXITED(wst)) << "child status " << wst;
  // 2: not pooled, or references; 3: no snapshot; 4: the run did not fail; 5: still pooled
  // after the file yielded; 6: an exception.
  ASSERT_EQ(WEXITSTATUS(wst), 0);
  io::ResultLayout L2;
  io::ResultData D;
  io::ReadResultFile(out_, &L2, &D, nullptr, true);
  for (std::uint64_t i = 0; i < n; ++i) {
    if (i % 2 == 0) {
      ASSERT_TRUE(Holds(D, i));
    } else {
      ASSERT_EQ(D.status[i], std::int8_t(Outcome::kNotInShard)) << i;
      ASSERT_TRUE(std::isnan(D.fields[0][i])) << i;
    }
  }
}

}  // namespace
}  // namespace hopstab::jobs

namespace hopstab::jobs {
namespace {

// The temporaries beside the output (the file written beside the sweep among them).
std::vector<fs::path> Temporaries(const fs::path& dir) {
  std::vector<fs::path> t;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().find(".h5.tmp.") != std::string::npos) t.push_back(e.path());
  return t;
}

TEST_F(StoreTest, AKilledRunsReferencesAreReadBackFromItsFile) {
  // A fresh run journals references (16 bytes a point) and writes the values into the file
  // beside the sweep itself. Gone without Finish, it leaves both; the next run reads the
  // values from that file, checks each against its record's CRC, and snapshots them.
  const std::uint64_t n = 2 * 4096 + 500;
  const auto L = MakeLayout(n);
  StoreOptions o;
  o.job_file = "store_test.ini";
  std::uint64_t committed = 0;
  {
    ResultStore s;
    s.Open(out_, L, o, Prov);
    ASSERT_TRUE(s.references());
    s.Start();
    CommitRange(s, 0, 4096 + 300, 1, 500);  // block 0 finished, block 1 in flight
    CommitRange(s, 2 * 4096, n, 3, 500);    // a third of the last block
    committed = 4096 + 300 + (n - 2 * 4096 + 2) / 3;
    EXPECT_FALSE(s.failed()) << s.error();
  }
  io::JournalHeader h;
  std::uint64_t records = 0;
  ASSERT_TRUE(io::ReadJournal(out_ + ".journal", &h, [&](const io::JournalRecord& r) {
    EXPECT_EQ(r.payload, nullptr);
    ++records;
  }));
  ASSERT_TRUE(h.references());
  EXPECT_EQ(records, committed);
  ASSERT_EQ(Temporaries(dir_).size(), 1u);
  EXPECT_EQ(Temporaries(dir_)[0].filename().string(), h.values_file);
  // `status` reads them too (LoadSweep resolves the references).
  {
    io::ResultLayout L2;
    io::ResultData D;
    ASSERT_TRUE(LoadSweep(out_, &L2, &D, nullptr, nullptr));
    for (std::uint64_t i = 0; i < n; ++i) {
      if (D.status[i] != std::int8_t(Outcome::kPending)) {
        ASSERT_TRUE(Holds(D, i));
      }
    }
    EXPECT_EQ(std::count_if(D.status.begin(), D.status.end(),
                            [](std::int8_t st) { return st == std::int8_t(Outcome::kOk); }),
              std::ptrdiff_t(committed));
  }
  // Damage one value in the file: that point is computed again, never taken wrong.
  const std::uint64_t damaged = 17;
  {
    const int fd = ::open((dir_ / h.values_file).c_str(), O_WRONLY);
    ASSERT_GE(fd, 0);
    const double bad = -12345.0;
    ASSERT_EQ(pwrite(fd, &bad, 8, off_t(h.field_offsets[0] + damaged * 8)), 8);
    ::close(fd);
  }
  {
    ResultStore s;
    s.Open(out_, L, o, Prov);
    EXPECT_EQ(s.replayed(), committed - 1);
    EXPECT_FALSE(s.references());  // a resumed run journals values
    EXPECT_EQ(s.status()[damaged], std::int8_t(Outcome::kPending));
    for (std::uint64_t i = 0; i < n; ++i) {
      if (s.status()[i] != std::int8_t(Outcome::kPending)) {
        ASSERT_TRUE(Holds(s, i));
      }
    }
    // The killed run's file went once its values were in the snapshot (the new run's own file
    // is the one temporary left).
    for (const fs::path& t : Temporaries(dir_)) EXPECT_NE(t.filename().string(), h.values_file);
    s.Start();
    FinishedPoints f;
    for (std::uint64_t i = 0; i < n; ++i)
      if (s.status()[i] == std::int8_t(Outcome::kPending)) Add(f, i);
    s.Commit(f);
    s.Finish("complete", true);
  }
  io::ResultLayout L3;
  io::ResultData D;
  io::ReadResultFile(out_, &L3, &D, nullptr, true);
  for (std::uint64_t i = 0; i < n; ++i) ASSERT_TRUE(Holds(D, i));
  EXPECT_TRUE(Temporaries(dir_).empty());
}

TEST_F(StoreTest, AMissingValuesFileLeavesItsPointsToComputeAgain) {
  const auto L = MakeLayout(3000);
  StoreOptions o;
  {
    ResultStore s;
    s.Open(out_, L, o, Prov);
    ASSERT_TRUE(s.references());
    s.Start();
    CommitRange(s, 0, 1000, 1, 100);
  }
  for (const fs::path& t : Temporaries(dir_)) fs::remove(t);
  ResultStore s;
  s.Open(out_, L, o, Prov);
  EXPECT_EQ(s.replayed(), 0u);
  for (std::uint64_t i = 0; i < 3000; ++i)
    ASSERT_EQ(s.status()[i], std::int8_t(Outcome::kPending)) << i;
  EXPECT_FALSE(fs::exists(out_ + ".journal.tmp"));
}

}  // namespace
}  // namespace hopstab::jobs
