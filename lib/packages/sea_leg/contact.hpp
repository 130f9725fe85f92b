// Rigid ground with Coulomb friction for one point foot: the plastic impact of eq. (11) and the
// contact forces of the stick and slip domains.
//
// Why domains and guards instead of a linear complementarity problem (LCP) per step (the
// paper's simulation, refs. [24], [25]): with one contact point the complementarity problem has
// only four modes (flight, stick, slip +x, slip -x), so each can be a hybrid domain whose
// contact forces follow in closed form from the constrained dynamics, and the mode switches
// become guard functions the engine locates on its dense output to event_time_tol:
//   stick -> slip   when |lambda_T| reaches mu lambda_N (friction-cone limit),
//   slip  -> stick  when the foot's tangential velocity reaches zero and the stick forces are
//                   inside the cone (else slip reverses),
//   contact -> flight when lambda_N reaches zero.
// A time-stepping LCP (Stewart-Trinkle / Anitescu) solves for impulses on a fixed step and so
// resolves switches to one step and is first-order accurate; here the flow between switches is
// integrated at rtol 1e-8 by Dormand-Prince 5(4) and the switch times are exact to the event
// tolerance, which the return map's finite-difference Jacobian and the slip distances of Fig. 5
// (sub-millimetre) need. What the domains give up is the LCP's generality (many contacts,
// Painleve cases): a slip domain whose normal-force denominator w_N^T M^-1 (w_N - s mu w_T) is
// not positive has no solution here and ends the simulation with kSingular.
//
// Impacts are resolved as the paper does: a plastic impact (eq. 11) that brings the foot to rest;
// if the tangential impulse lies outside the friction cone the impact is a sliding one with
// Lambda_T = -s mu Lambda_N (s the sign of the post-impact slip), the normal velocity again
// zeroed.
#pragma once

#include "packages/sea_leg/dynamics.hpp"

namespace hopstab::sea_leg {

// Contact forces and accelerations of the stick domain: foot fixed, W^T q'' + bias = 0.
struct StickSolution {
  Vec2 lambda;  // [lambda_N, lambda_T] [N]
  Vec3 qdd;
};
StickSolution SolveStick(const Mat3& M, const Vec3& f, const ContactKinematics& k);
// The same with M^-1 given (the flow computes it once per evaluation).
StickSolution SolveStickInv(const Mat3& Minv, const Vec3& f, const ContactKinematics& k);

// Slip domain with slip direction s (+1: foot moving +x): the foot stays on the ground
// (w_N^T q'' + bias_N = 0) and the friction force is lambda_T = -s mu lambda_N.
struct SlipSolution {
  double lambda_n = 0.0;  // [N]
  double denom = 0.0;     // w_N^T M^-1 (w_N - s mu w_T); must be > 0
  Vec3 qdd;
};
SlipSolution SolveSlip(const Mat3& M, const Vec3& f, const ContactKinematics& k, int s, double mu);
SlipSolution SolveSlipInv(const Mat3& Minv, const Vec3& f, const ContactKinematics& k, int s,
                          double mu);

// Plastic impact at touch-down, eq. (11).
struct ImpactSolution {
  Vec2 lambda_stick;  // eq. (11): -(W^T M^-1 W)^-1 W^T q'-  [N s]
  bool sliding = false;
  int slip_sign = 0;  // s of the sliding impact (0 for a sticking one)
  Vec2 lambda;        // impulse applied [Lambda_N, Lambda_T] [N s]
  Vec3 qd_plus;       // q'+ = q'- + M^-1 W Lambda
};
ImpactSolution SolveImpact(const Mat3& M, const ContactKinematics& k, const Vec3& qd_minus,
                           double mu);

}  // namespace hopstab::sea_leg
