// Conformance of every registered model, exercised through every smoke job that uses it:
// declared shapes, deterministic and thread-safe maps, finite results, consistent neutral
// directions (Crocoddyl-style: one suite over the registry).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <thread>

#include "jobs/job_spec.hpp"
#include "packages/registry.hpp"
#include "poincare/return_map.hpp"

namespace hopstab {
namespace {
namespace fs = std::filesystem;

// Smoke jobs whose [analysis] gives an apex state for the model (map, stability, ...; not
// e.g. trajectory optimisation, which starts from no apex).
std::vector<std::string> SmokeJobs() {
  std::vector<std::string> v;
  for (const auto& e : fs::directory_iterator(std::string(HOPSTAB_SOURCE_DIR) + "/jobs/smoke")) {
    if (e.path().extension() != ".ini") continue;
    jobs::JobSpec job = jobs::LoadJob(e.path().string(), {});
    bool has_state = true;
    for (const auto& c : job.model->state())
      has_state = has_state && job.analysis_params.Has(c.name);
    if (has_state) v.push_back(e.path().string());
  }
  std::sort(v.begin(), v.end());
  return v;
}

bool BitEqual(const models::MapResult& a, const models::MapResult& b) {
  if (a.status.code != b.status.code || a.extras.size() != b.extras.size()) return false;
  for (const auto& o : models::StandardOutputs()) {
    const double x = a.Standard(o.which), y = b.Standard(o.which);
    if (std::memcmp(&x, &y, sizeof x) != 0) return false;
  }
  if (a.status.ok() &&
      std::memcmp(a.next.data(), b.next.data(), sizeof(double) * a.next.size()) != 0)
    return false;
  return std::memcmp(a.extras.data(), b.extras.data(), sizeof(double) * a.extras.size()) == 0;
}

TEST(ModelConformance, EveryRegisteredModelIsCoveredBySmokeJobs) {
  std::set<std::string> covered;
  for (const std::string& j : SmokeJobs()) covered.insert(jobs::LoadJob(j, {}).model->name());
  for (const models::ModelEntry& e : packages::Models())
    EXPECT_TRUE(covered.count(e.name())) << "no jobs/smoke job uses model " << e.name();
}

TEST(ModelConformance, MapsAreDeclaredDeterministicAndThreadSafe) {
  for (const std::string& path : SmokeJobs()) {
    SCOPED_TRACE(path);
    jobs::JobSpec job = jobs::LoadJob(path, {});
    auto m = jobs::MakeModel(job, job.model_params);
    // The registry's state list is the model's.
    ASSERT_EQ(m->State().size(), job.model->state().size());
    for (size_t i = 0; i < m->State().size(); ++i)
      EXPECT_EQ(m->State()[i].name, job.model->state()[i].name);
    EXPECT_EQ(m->NominalInput().size(), long(m->Inputs().size()));
    // Every section component has an initial value in the job (the analysis' state keys).
    models::Vec s(m->State().size());
    for (size_t i = 0; i < m->State().size(); ++i)
      s[i] = job.analysis_params.Get(m->State()[i].name);
    const models::Vec u = m->NominalInput();
    const models::MapResult r1 = m->Map(s, u);
    EXPECT_EQ(r1.extras.size(), m->Extras().size());
    // A standard output the model reports is finite after a successful step; one it does not
    // report stays NaN (so a closed loop never reads a stale number as a time).
    for (const auto& o : models::StandardOutputs()) {
      if (!r1.status.ok()) break;
      const double v = r1.Standard(o.which);
      if (m->Info().Reports(o.which)) {
        EXPECT_TRUE(std::isfinite(v)) << o.component.name;
      } else {
        EXPECT_TRUE(std::isnan(v)) << o.component.name;
      }
    }
    // Declared capabilities are exactly the implemented ones.
    const models::CapabilitySet caps = m->Info().capabilities;
    EXPECT_EQ(caps.Has(models::Capability::kApproximateStanceMap),
              m->AsApproximateStanceMap() != nullptr);
    EXPECT_EQ(caps.Has(models::Capability::kVppPosture), m->AsVppPosture() != nullptr);
    EXPECT_EQ(caps.Has(models::Capability::kFootPlacement), m->AsFootPlacement() != nullptr);
    EXPECT_TRUE(m->HeightIndex() >= -1 && m->HeightIndex() < int(s.size()));
    if (r1.status.ok()) {
      ASSERT_EQ(r1.next.size(), s.size());
      for (int i = 0; i < r1.next.size(); ++i) EXPECT_TRUE(std::isfinite(r1.next[i]));
    }
    // Same call, same bits; and the same from two threads at once on one shared model.
    EXPECT_TRUE(BitEqual(r1, m->Map(s, u)));
    models::MapResult ra, rb;
    std::thread ta([&] { ra = m->Map(s, u); });
    std::thread tb([&] { rb = m->Map(s, u); });
    ta.join();
    tb.join();
    EXPECT_TRUE(BitEqual(r1, ra));
    EXPECT_TRUE(BitEqual(r1, rb));
    // One pinned coordinate per declared neutral direction, each a valid index.
    const auto neutral = m->NeutralLeftVectors(s, u);
    EXPECT_EQ(neutral.size(), m->DefaultPinned().size());
    for (int p : m->DefaultPinned()) EXPECT_TRUE(p >= 0 && p < int(s.size()));
    for (const auto& w : neutral) EXPECT_EQ(w.size(), s.size());
  }
}

// Exact Jacobians (issue 17), where a model has them: the map value is Map's bit for bit, and
// dF/ds, dF/du agree with central differences to 1e-6 relative at tight tolerances (rtol =
// atol = 1e-12, h = 1e-5: the difference error ~h^2 |F'''| + 1e-12 / h ~ 1e-7 here).
TEST(ModelConformance, ExactJacobiansAgreeWithCentralDifferences) {
  int checked = 0;
  for (const std::string& path : SmokeJobs()) {
    SCOPED_TRACE(path);
    jobs::JobSpec job = jobs::LoadJob(path, {});
    job.integrator.rtol = job.integrator.atol = 1e-12;
    auto m = jobs::MakeModel(job, job.model_params);
    models::Vec s(m->State().size());
    for (size_t i = 0; i < m->State().size(); ++i)
      s[i] = job.analysis_params.Get(m->State()[i].name);
    const models::Vec u = m->NominalInput();
    const poincare::JacobianResult auto_j = poincare::MapJacobian(*m, s, u, 1e-5, true);
    EXPECT_EQ(auto_j.exact, m->HasExactJacobian());
    if (!m->HasExactJacobian()) continue;
    const models::MapResult r = m->Map(s, u);
    if (!r.status.ok()) continue;
    models::Mat A, B;
    const models::MapResult rj = m->MapWithJacobian(s, u, &A, &B);
    ASSERT_TRUE(rj.status.ok());
    EXPECT_TRUE(BitEqual(r, rj));
    const poincare::JacobianResult fd = poincare::MapJacobianFd(*m, s, u, 1e-5, true);
    ASSERT_TRUE(fd.status.ok());
    ASSERT_EQ(A.rows(), fd.A.rows());
    ASSERT_EQ(A.cols(), fd.A.cols());
    ASSERT_EQ(B.cols(), fd.B.cols());
    const double scale_a = std::max(1.0, fd.A.cwiseAbs().maxCoeff());
    const double scale_b = std::max(1.0, fd.B.cwiseAbs().maxCoeff());
    EXPECT_LT((A - fd.A).cwiseAbs().maxCoeff(), 1e-6 * scale_a) << "exact\n"
                                                                << A << "\nfd\n"
                                                                << fd.A;
    EXPECT_LT((B - fd.B).cwiseAbs().maxCoeff(), 1e-6 * scale_b) << "exact\n"
                                                                << B << "\nfd\n"
                                                                << fd.B;
    // Without dF/du the same dF/ds (the parameter column does not feed back into the others).
    models::Mat A2;
    m->MapWithJacobian(s, u, &A2, nullptr);
    EXPECT_LT((A2 - A).cwiseAbs().maxCoeff(), 1e-12 * scale_a);
    ++checked;
  }
  EXPECT_GE(checked, 2) << "slip and tslip have exact Jacobians";
}

}  // namespace
}  // namespace hopstab

namespace hopstab {
namespace {
// Every default in a package's spec passes its own range check (one source of defaults: the
// struct initialisers the spec reads, e.g. a theta_td of 0 against a (0, pi) range fails).
TEST(ModelSpec, DefaultsAreInsideTheirRanges) {
  for (const models::ModelEntry& e : packages::Models())
    for (const ParamSpec& p : e.params) {
      if (p.required() || !p.alternative.empty()) continue;
      EXPECT_EQ(p.Check(p.default_value), "") << e.name() << "." << p.key;
    }
}

// The package boundary: a concrete model's headers are included only inside its own package
// (tests may look inside), and nothing in lib/ or apps/ downcasts a model.
TEST(ModelPackages, NothingOutsideAPackageSeesItsModel) {
  const fs::path root = fs::path(HOPSTAB_SOURCE_DIR);
  for (const char* top : {"lib", "apps"})
    for (const auto& f : fs::recursive_directory_iterator(root / top)) {
      const std::string ext = f.path().extension().string();
      if (ext != ".cpp" && ext != ".hpp") continue;
      const std::string rel = fs::relative(f.path(), root).string();
      std::ifstream in(f.path());
      std::string line;
      while (std::getline(in, line)) {
        const size_t inc = line.find("#include \"packages/");
        if (inc != std::string::npos) {
          const std::string target = line.substr(inc + 19);
          const std::string pkg = target.substr(0, target.find('/'));
          const bool own = rel.rfind("lib/packages/" + pkg + "/", 0) == 0;
          const bool registry_line = target.find("/package.hpp") != std::string::npos ||
                                     target.rfind("registry.hpp", 0) == 0 ||
                                     target.rfind("package.hpp", 0) == 0;
          EXPECT_TRUE(own || registry_line) << rel << ": " << line;
        }
        if (rel.rfind("lib/io/", 0) != 0) {
          EXPECT_EQ(line.find("dynamic_cast"), std::string::npos) << rel << ": " << line;
        }
      }
    }
}
}  // namespace
}  // namespace hopstab
