// Registry entries of the TSLIP VPP-angle controllers (Sharbafi et al., sec. II-D-2):
//   vpp_deadbeat  gamma_k = -K X_k with K placing the eigenvalues of A - B K at 0 (VPPC-DB)
//   vpp_lqr       the same law with the DLQR gain of eqs. 11-12 (VPPC-LQR)
// both designed once per run at its first apex around S* = [y_design, 90 deg, 0, 0] or, with
// estimate_final = 1, around the eq. 13 estimate S_f* (control::VppController). They have no
// objective: DecisionInfo::cost is NaN and iterations 0. Model: tslip only.
#pragma once

#include "control/controller_registry.hpp"

namespace hopstab::control {

// y_design, the VppDesign keys (estimate_final, w_*, lqr_*, rank_tol, gamma_max) and the
// Newton / finite-difference keys of the linearisation (shared with the `vpp_control`
// analysis).
ParamTable VppDesignKeys();

ControllerEntry VppDeadBeatEntry();
ControllerEntry VppLqrEntry();

}  // namespace hopstab::control
