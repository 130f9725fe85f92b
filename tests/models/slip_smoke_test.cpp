#include <gtest/gtest.h>
#include "models/slip.hpp"
TEST(Tmp, Builds) {
  hopstab::models::SlipParams p; p.k = 20*80*9.81; p.theta_td = 110*M_PI/180; p.l_min=0.1;
  hopstab::models::SlipModel m(p, {});
  hopstab::models::Vec s(2); s << 1.2, 2.0;
  auto r = m.Map(s, m.NominalInput());
  EXPECT_TRUE(r.status.ok()) << hopstab::OutcomeName(r.status.code);
  std::printf("next %g %g rhs %ld\n", r.next[0], r.next[1], r.rhs_evals);
}
