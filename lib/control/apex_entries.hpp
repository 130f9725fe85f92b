// Registry entries of the one-step apex controllers (Piovan & Byl, secs. V-A and V-B; the
// controller itself is control::ApexController, generic over the model):
//   apex      one-step apex control: at each apex the input minimising the eq. (14) distance of
//             the inner model's next apex to s_des,0
//   adaptive  the same with the desired-apex update of eqs. (15)-(16), gains sigma_<c>
// Keys: target = initial | given and target_<c> (s_des,0 when the analysis has none of its
// own; initial = the first apex of each run), sigma_<c> (paper: 0.8), and
// ApexControlOptions::Table() (inner_map, input bounds, scale_<c>, opt_*). Every model.
#pragma once

#include "control/controller_registry.hpp"

namespace hopstab::control {

ControllerEntry ApexEntry();
ControllerEntry AdaptiveEntry();

}  // namespace hopstab::control
