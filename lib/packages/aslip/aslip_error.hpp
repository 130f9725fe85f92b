// `aslip_error`: the approximate stance map of the active SLIP against the numerical one,
// over seeded random apex states, touch-down angles and actuator targets (Piovan & Byl,
// sec. IV-B, eq. (13), Fig. 8, 9), and the speed of both maps measured in the same run
// (sec. V: 9.4e-5 s vs 0.0259 s in MATLAB).
//
// Per grid point (typically one per gamma, or per gamma x feedback) it draws `samples`
// initial conditions uniformly: y in [y_min, y_max], xdot in [xdot_min, xdot_max],
// theta_td in [theta_min, theta_max], l_c1, l_c2 in [l_c_min, l_c_max]; the random stream is
// a SplitMix64 counter generator of (job seed, point index, sample), so results do not depend
// on threads. Percentage errors of eq. (13): PE_x = 100 |x - x~| / l0 with x the next apex
// position (the step length from x = 0), PE_y = 100 |y - y~| / l0,
// PE_xdot = 100 |xdot - xdot~| tau / l0. Statistics are over the samples where both maps
// succeed; the numerical map saturates the actuator (the approximation does not, as in the
// paper), and the unsaturated subset is reported separately.
// Timing: thread CPU time of all approximate maps and of all numerical maps of the point,
// divided by the number of calls (each map timed in its own loop over the same samples).
#pragma once

#include "analyses/analysis.hpp"
#include "common/param_binder.hpp"

namespace hopstab::analyses {

struct AslipErrorOptions {
  int samples = 1000;
  double y_min = 1.0, y_max = 2.5;                        // [m]
  double xdot_min = 0.5, xdot_max = 3.0;                  // [m/s]
  double theta_min = 90 * 3.14159265358979323846 / 180;   // [rad]
  double theta_max = 150 * 3.14159265358979323846 / 180;  // [rad]
  double l_c_min = -0.05, l_c_max = 0.05;                 // [m]
  double tau = 1.0;                                       // time scale of PE_xdot [s]
  // The [analysis] keys, each bound to its member (the default is the member's initializer).
  static const ParamSpecBinder<AslipErrorOptions>& Spec();
  static const ParamTable& Table();
  static AslipErrorOptions FromParams(const ParamSet& p);
};

class AslipErrorAnalysis : public Analysis {
 public:
  explicit AslipErrorAnalysis(const AslipErrorOptions& o);
  const std::vector<FieldSpec>& Fields() const override { return fields_; }

 protected:
  Status Compute(const PointContext& ctx, const PointOutput& out) const override;

 public:
  static AnalysisEntry Entry();

 private:
  AslipErrorOptions o_;
  std::vector<FieldSpec> fields_;
};

}  // namespace hopstab::analyses
