// How the runner cuts the points to do into scheduling chunks (jobs/runner.hpp): oneTBB deals
// out whole chunks, so the chunk size decides how many threads a small job can use.
#include <gtest/gtest.h>

#include <string>

#include "jobs/job_spec.hpp"
#include "jobs/runner.hpp"

namespace hopstab::jobs {
namespace {

std::uint64_t ChunkOf(const std::string& job_file, std::uint64_t todo, int threads,
                      const std::vector<std::string>& sets = {}) {
  const JobSpec job = LoadJob(std::string(HOPSTAB_SOURCE_DIR) + "/jobs/" + job_file, sets);
  const auto analysis =
      job.analysis->make(job.analysis_params, *MakeModel(job, job.model_params), job.file);
  return SchedulingChunk(job, *analysis, todo, threads);
}

// Fig. 9 of the active SLIP paper is 8 expensive points: with the default 64-point chunk they
// were one chunk, all on one thread whatever --threads said.
TEST(SchedulingChunk, ASmallJobIsSpreadOverTheThreads) {
  EXPECT_EQ(ChunkOf("aslip_fig9.ini", 8, 2), 1u);
  EXPECT_EQ(ChunkOf("aslip_fig9.ini", 8, 1), 1u);
  EXPECT_EQ(ChunkOf("bench_slip_sweep_1000.ini", 160, 2), 10u);  // 8 chunks per thread
}

TEST(SchedulingChunk, ALargeJobKeepsTheDefault) {
  EXPECT_EQ(ChunkOf("bench_slip_sweep_1000.ini", 1000000, 2), 64u);
}

// Cross-axis boundaries (boundaries = 2) want whole lines: 8 lines of 201 r_VPP values.
TEST(SchedulingChunk, CrossLineBoundariesGetWholeLines) {
  EXPECT_EQ(ChunkOf("tslip_fig2_fine.ini", 121203, 2), 8u * 201u);
  EXPECT_EQ(ChunkOf("tslip_fig2_fine.ini", 121203, 2, {"analysis.boundaries=1"}), 64u);
  // Still 8 chunks per thread on a small remainder (a resume with little left).
  EXPECT_EQ(ChunkOf("tslip_fig2_fine.ini", 1600, 2), 100u);
}

TEST(SchedulingChunk, AWrittenChunkIsKept) {
  EXPECT_EQ(ChunkOf("aslip_fig9.ini", 8, 2, {"job.chunk=5"}), 5u);
  EXPECT_EQ(ChunkOf("tslip_fig2_fine.ini", 121203, 2, {"job.chunk=7"}), 7u);
}

}  // namespace
}  // namespace hopstab::jobs
