// Baselines for the sweep benchmarks (scripts/bench.sh): the same job's points computed
//  (a) as bare analysis calls in a TBB loop, nothing stored ("the maps themselves"), and
//  (b) the same, then the HDF5 file written once at the end (no journal, no snapshots),
// to compare with `hopstab run` (journalled, resumable).
// usage: sweep_bench JOB.ini THREADS OUT.h5 [section.key=value ...]
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <chrono>
#include <cstdio>
#include <limits>

#include "jobs/job_spec.hpp"
#include "jobs/sweep_state.hpp"

using namespace hopstab;

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: sweep_bench JOB.ini THREADS OUT.h5 [section.key=value ...]\n");
    return 2;
  }
  jobs::JobSpec job = jobs::LoadJob(argv[1], std::vector<std::string>(argv + 4, argv + argc));
  const int threads = std::atoi(argv[2]);
  io::ResultLayout layout = jobs::LayoutFor(job, 0, 0);
  io::ResultData data = jobs::EmptyData(layout);
  auto analysis =
      job.analysis->make(job.analysis_params, *jobs::MakeModel(job, job.model_params), job.file);
  const std::uint64_t n = layout.points(), payload = layout.payload();
  std::vector<double> out(n * payload);
  auto t0 = std::chrono::steady_clock::now();
  tbb::task_arena arena(threads);
  arena.execute([&] {
    tbb::parallel_for(
        tbb::blocked_range<std::uint64_t>(0, n, 64),
        [&](const auto& r) {
          ParamSet mp = job.model_params, ap = job.analysis_params;
          for (std::uint64_t i = r.begin(); i != r.end(); ++i) {
            for (size_t a = 0; a < job.grid.axes.size(); ++a)
              (job.grid.axes[a].section == "model" ? mp : ap)
                  .Set(job.grid.axes[a].name, job.grid.Value(i, a));
            auto model = jobs::MakeModel(job, mp);
            double* o = out.data() + i * payload;
            std::fill(o, o + payload, std::numeric_limits<double>::quiet_NaN());
            data.status[i] = std::int8_t(analysis->Run({*model, ap, i, job.seed}, o).code);
          }
        },
        tbb::simple_partitioner());
  });
  auto t1 = std::chrono::steady_clock::now();
  for (std::uint64_t i = 0; i < n; ++i)
    jobs::ApplyRecord(layout, i, data.status[i], out.data() + i * payload, &data);
  io::WriteResultFile(argv[3], layout, data, {});
  auto t2 = std::chrono::steady_clock::now();
  const double compute = std::chrono::duration<double>(t1 - t0).count();
  const double total = std::chrono::duration<double>(t2 - t0).count();
  std::printf("points %llu threads %d maps_only_s %.4f write_once_total_s %.4f\n",
              (unsigned long long)n, threads, compute, total);
  return 0;
}
