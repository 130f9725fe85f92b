// Test helper (shared by the test folders): runs one grid point of a registered analysis on a
// registered model, the way the job runner does (registry make, ParamSet::Resolve of the [model]
// and [analysis] values).
#pragma once

#include <cmath>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "analyses/analysis.hpp"
#include "models/registry.hpp"
#include "packages/registry.hpp"

namespace hopstab::test_support {

struct PointResult {
  Status status;
  std::map<std::string, std::vector<double>> f;
  double operator()(const std::string& name, size_t i = 0) const { return f.at(name).at(i); }
};

inline PointResult RunPoint(const std::string& analysis, const std::string& model,
                            const std::map<std::string, double>& model_values,
                            const std::map<std::string, double>& analysis_values,
                            double tol = 1e-10, std::uint64_t index = 0, std::uint64_t seed = 1) {
  const models::ModelEntry* e = packages::FindModel(model);
  const analyses::AnalysisEntry* ae = packages::FindAnalysis(analysis);
  ParamSet mp = ParamSet::Resolve(e->params, model_values, "test", "model");
  hybrid::IntegratorOptions io;
  io.rtol = io.atol = tol;
  auto m = e->make(mp, io, "test");
  ParamSet ap = ParamSet::Resolve(ae->params(*e), analysis_values, "test", "analysis");
  auto an = ae->make(ap, *m, "test");
  size_t n = 0;
  for (const auto& fs : an->Fields()) n += fs.size();
  std::vector<double> out(n, std::nan(""));
  analyses::PointContext ctx{*m, ap, index, seed, &mp, &io};
  PointResult r;
  r.status = an->Run(ctx, out.data());
  size_t off = 0;
  for (const auto& fs : an->Fields()) {
    r.f[fs.name] = std::vector<double>(out.begin() + off, out.begin() + off + fs.size());
    off += fs.size();
  }
  return r;
}

}  // namespace hopstab::test_support
