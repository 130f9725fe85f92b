#include "packages/sea_leg/system.hpp"

#include <cmath>

namespace hopstab::sea_leg {
namespace {
using GK = SeaLegSystem::GuardKind;
constexpr GK kFlightGuards[] = {GK::kTouchDown, GK::kApex,   GK::kFell,
                                GK::kKneeLimit, GK::kSample, GK::kStopTime};
constexpr GK kStickGuards[] = {GK::kLiftOff,   GK::kConeNeg, GK::kConePos, GK::kFell,
                               GK::kKneeLimit, GK::kSample,  GK::kStopTime};
constexpr GK kSlipGuards[] = {GK::kLiftOff,   GK::kSlipStop, GK::kFell,
                              GK::kKneeLimit, GK::kSample,   GK::kStopTime};
constexpr int kNumFlight = sizeof(kFlightGuards) / sizeof(GK);
constexpr int kNumStick = sizeof(kStickGuards) / sizeof(GK);
constexpr int kNumSlip = sizeof(kSlipGuards) / sizeof(GK);
int SlipSign(int domain) { return domain == kSlipPos ? 1 : -1; }
}  // namespace

void RunContext::Start(const SeaLeg& leg, double t0_, const MotorCommand& cmd, const State& x) {
  t0 = t0_;
  k = 0;
  applied = cmd;
  delay_line.assign(static_cast<size_t>(leg.params().DelaySamples() + 1), cmd);
  if (sampling) Sample(t0, x);
}

void RunContext::Sample(double t, const State& x) {
  if (controller != nullptr) {
    Sensors s;
    s.t = t;
    s.phi = {x[kPhiH], x[kPhiK]};
    s.omega = {x[kOmH], x[kOmK]};
    s.delta = {x[kGh] - x[kPhiH], x[kGk] - x[kPhiK]};
    s.y = x[kY];
    s.yd = x[kYd];
    const MotorCommand c = controller->Sample(s);
    // Ring of D + 1 slots: the slot written at sample k is read back at sample k + D.
    const int n = static_cast<int>(delay_line.size());
    delay_line[static_cast<size_t>(k % n)] = c;
    applied = delay_line[static_cast<size_t>((k + 1) % n)];
    if (n == 1) applied = c;
  }
  ++k;
}

SeaLegSystem::GuardKind SeaLegSystem::Kind(int domain, int guard) const {
  if (domain == kFlight) return kFlightGuards[guard];
  if (domain == kStick) return kStickGuards[guard];
  return kSlipGuards[guard];
}

int SeaLegSystem::NumGuards(int domain) const {
  if (domain == kFlight) return kNumFlight;
  if (domain == kStick) return kNumStick;
  return kNumSlip;
}

hybrid::GuardDirection SeaLegSystem::Direction(int domain, int guard) const {
  using D = hybrid::GuardDirection;
  switch (Kind(domain, guard)) {
    case kConeNeg:
    case kConePos:
    case kSample:
    case kStopTime:
      return D::kRising;
    case kSlipStop:
      return domain == kSlipPos ? D::kFalling : D::kRising;
    default:
      return D::kFalling;
  }
}

Vec2 SeaLegSystem::ContactForce(int domain, const State& x) const {
  if (domain == kFlight) return Vec2::Zero();
  Terms t;
  leg_.Evaluate(x, &t);
  const Mat3 Minv = t.M.inverse();
  if (domain == kStick) return SolveStickInv(Minv, t.f, t.ck).lambda;
  const int s = SlipSign(domain);
  const SlipSolution sl = SolveSlipInv(Minv, t.f, t.ck, s, leg_.params().mu);
  return Vec2(sl.lambda_n, -s * leg_.params().mu * sl.lambda_n);
}

void SeaLegSystem::Flow(int domain, double time, const State& x, State& dx) const {
  const SeaLegParams& p = leg_.params();
  RunContext::EvalCache& ec = ctx_->last;
  Terms& t = ec.terms;
  leg_.Evaluate(x, &t);
  const Mat3 Minv = t.M.inverse();
  Vec3 qdd;
  double fric_power = 0.0;
  if (domain == kFlight) {
    qdd = Minv * t.f;
    ec.lambda = Vec2::Zero();
  } else if (domain == kStick) {
    const StickSolution st = SolveStickInv(Minv, t.f, t.ck);
    qdd = st.qdd;
    ec.lambda = st.lambda;
  } else {
    const int s = SlipSign(domain);
    const SlipSolution sl = SolveSlipInv(Minv, t.f, t.ck, s, p.mu);
    qdd = sl.qdd;
    ec.lambda = Vec2(sl.lambda_n, -s * p.mu * sl.lambda_n);
    fric_power = p.mu * sl.lambda_n * std::fabs(t.ck.foot_vel[0]);
  }
  ec.domain = domain;
  ec.t = time;
  ec.x = x;
  for (int i = 0; i < 3; ++i) {
    dx[kY + i] = x[kYd + i];
    dx[kYd + i] = qdd[i];
  }
  dx[kPhiH] = x[kOmH];
  dx[kPhiK] = x[kOmK];
  const MotorCommand& c = ctx_->applied;
  dx[kOmH] = leg_.MotorAccel(x[kPhiH], x[kOmH], c.phi[0], c.omega[0], t.tau_h);
  dx[kOmK] = leg_.MotorAccel(x[kPhiK], x[kOmK], c.phi[1], c.omega[1], t.tau_k);
  if (p.track_energy) {
    const double dhd = x[kGhd] - x[kOmH], dkd = x[kGkd] - x[kOmK];
    // The spring element pulls the rotor with +tau, so the motor does -tau omega on the leg.
    dx[kWMotor] = -(t.tau_h * x[kOmH] + t.tau_k * x[kOmK]);
    dx[kEDamp] = p.hip_d * dhd * dhd + t.d_k * dkd * dkd;
    dx[kEFric] = fric_power;
  } else {
    dx[kWMotor] = dx[kEDamp] = dx[kEFric] = 0.0;
  }
}

void SeaLegSystem::GuardValues(int domain, double t, const State& x, double* v) const {
  const SeaLegParams& p = leg_.params();
  const int ng = NumGuards(domain);
  RunContext::EvalCache& c = ctx_->last;
  if (!c.Holds(domain, t, x)) {
    Terms& tm = c.terms;
    leg_.Evaluate(x, &tm);
    c.lambda = Vec2::Zero();
    if (domain == kStick) {
      c.lambda = SolveStickInv(tm.M.inverse(), tm.f, tm.ck).lambda;
    } else if (domain != kFlight) {
      const int s = SlipSign(domain);
      const double ln = SolveSlipInv(tm.M.inverse(), tm.f, tm.ck, s, p.mu).lambda_n;
      c.lambda = Vec2(ln, -s * p.mu * ln);
    }
    c.domain = domain;
    c.t = t;
    c.x = x;
  }
  const Vec2 foot = c.terms.ck.foot, foot_vel = c.terms.ck.foot_vel;
  const Vec2 lam = c.lambda;
  for (int g = 0; g < ng; ++g) {
    switch (Kind(domain, g)) {
      case kTouchDown:
        v[g] = foot[1] - p.ground_height;
        break;
      case kApex:
        v[g] = ApexValue(x);
        break;
      case kLiftOff:
        v[g] = lam[0];
        break;
      case kConeNeg:
        v[g] = lam[1] - p.mu * lam[0];
        break;
      case kConePos:
        v[g] = -lam[1] - p.mu * lam[0];
        break;
      case kSlipStop:
        v[g] = foot_vel[0];
        break;
      case kFell:
        v[g] = x[kY] - p.ground_height - p.body_min;
        break;
      case kKneeLimit:
        v[g] = x[kGk] - p.knee_min;
        break;
      case kSample:
        v[g] = ctx_->sampling ? t - ctx_->NextSampleTime(leg_) : -1.0;
        break;
      case kStopTime:
        v[g] = std::isfinite(ctx_->t_stop) ? t - ctx_->t_stop : -1.0;
        break;
      default:
        v[g] = 1.0;
    }
  }
}

double SeaLegSystem::GuardValue(int domain, int guard, double t, const State& x) const {
  // The cheap guards without the contact solve (toms748 and the arming samples call this).
  const SeaLegParams& p = leg_.params();
  switch (Kind(domain, guard)) {
    case kApex:
      return ApexValue(x);
    case kFell:
      return x[kY] - p.ground_height - p.body_min;
    case kKneeLimit:
      return x[kGk] - p.knee_min;
    case kSample:
      return ctx_->sampling ? t - ctx_->NextSampleTime(leg_) : -1.0;
    case kStopTime:
      return std::isfinite(ctx_->t_stop) ? t - ctx_->t_stop : -1.0;
    default: {
      double v[16];
      GuardValues(domain, t, x, v);
      return v[guard];
    }
  }
}

double SeaLegSystem::ApexValue(const State& x) const {
  // Armed only after a lift-off, so the descent from the starting apex never samples it.
  return ctx_->stop_at_apex && ctx_->log.liftoffs > 0 ? x[kYd] : 1.0;
}

int SeaLegSystem::ChooseGroundDomain(const State& x) const {
  const SeaLegParams& p = leg_.params();
  const Vec3 q = SeaLeg::Q(x);
  const ContactKinematics ck = leg_.Contact(q, SeaLeg::Qd(x));
  const double vt = ck.foot_vel[0];
  if (std::fabs(vt) > p.slip_speed_tol) {
    const int d = vt > 0 ? kSlipPos : kSlipNeg;
    return ContactForce(d, x)[0] > 0.0 ? d : kFlight;
  }
  const Vec2 lam = ContactForce(kStick, x);
  if (lam[0] <= 0.0) return kFlight;
  if (std::fabs(lam[1]) <= p.mu * lam[0]) return kStick;
  // Friction cannot hold the foot: it starts sliding against the force it would need.
  const int d = lam[1] > 0 ? kSlipNeg : kSlipPos;
  return ContactForce(d, x)[0] > 0.0 ? d : kFlight;
}

hybrid::Jump SeaLegSystem::OnGuard(int domain, int guard, double t, State& x) const {
  const SeaLegParams& p = leg_.params();
  ContactLog& log = ctx_->log;
  // Entering a slip domain: if its normal-force denominator is not positive (a Painleve
  // configuration: sliding has no consistent normal force), the complementarity problem's
  // other candidate is separation, valid when the free foot accelerates away from the ground;
  // take it (a lift-off), else stop with kSingular.
  auto note_slip = [&](int d) {
    if (d == kSlipPos || d == kSlipNeg) {
      Terms tm;
      leg_.Evaluate(x, &tm);
      const Mat3 Minv = tm.M.inverse();
      const SlipSolution sl = SolveSlipInv(Minv, tm.f, tm.ck, SlipSign(d), p.mu);
      if (!(sl.denom > 0.0)) {
        const double foot_ydd = tm.ck.W.col(0).dot(Minv * tm.f) + tm.ck.bias[0];
        if (foot_ydd > 0.0) {
          ++log.liftoffs;
          ++log.painleve_liftoffs;
          log.t_liftoff = t;
          log.x_liftoff = tm.ck.foot[0];
          return int(kFlight);
        }
        log.singular = true;
      }
      ++log.slip_phases;
      log.peak_slip_speed = std::max(log.peak_slip_speed, std::fabs(tm.ck.foot_vel[0]));
    }
    return d;
  };
  switch (Kind(domain, guard)) {
    case kTouchDown: {
      const Vec3 q = SeaLeg::Q(x), qd = SeaLeg::Qd(x);
      const ContactKinematics ck = leg_.Contact(q, qd);
      const Mat3 M = leg_.Mass(q);
      const ImpactSolution im = SolveImpact(M, ck, qd, p.mu);
      const double t_before = leg_.Kinetic(x);
      for (int i = 0; i < 3; ++i) x[kYd + i] = im.qd_plus[i];
      log.impact_energy_loss += t_before - leg_.Kinetic(x);
      if (log.touchdowns == 0) {
        log.t_touchdown = t;
        log.x_touchdown = ck.foot[0];
        log.yd_touchdown = qd[0];
        log.impact = im;
      }
      ++log.touchdowns;
      const int d = note_slip(ChooseGroundDomain(x));
      if (log.singular) return hybrid::Jump::Stop(Outcome::kSingular);
      return hybrid::Jump::Continue(d);
    }
    case kLiftOff: {
      const ContactKinematics ck = leg_.Contact(SeaLeg::Q(x), SeaLeg::Qd(x));
      ++log.liftoffs;
      log.t_liftoff = t;
      log.x_liftoff = ck.foot[0];
      return hybrid::Jump::Continue(kFlight);
    }
    case kConeNeg:
    case kConePos: {
      const int d = note_slip(Kind(domain, guard) == kConeNeg ? kSlipNeg : kSlipPos);
      return log.singular ? hybrid::Jump::Stop(Outcome::kSingular) : hybrid::Jump::Continue(d);
    }
    case kSlipStop: {
      // At rest: stick if friction can hold the foot, else slide again (ChooseGroundDomain
      // with the tangential velocity taken as exactly zero).
      const Vec2 lam = ContactForce(kStick, x);
      int d = kStick;
      if (lam[0] <= 0.0) {
        d = kFlight;
      } else if (std::fabs(lam[1]) > p.mu * lam[0]) {
        d = note_slip(lam[1] > 0 ? kSlipNeg : kSlipPos);
      }
      if (log.singular) return hybrid::Jump::Stop(Outcome::kSingular);
      return hybrid::Jump::Continue(d);
    }
    case kApex:
    case kStopTime:
      return hybrid::Jump::Stop(Outcome::kSectionReached);
    case kFell:
      return hybrid::Jump::Stop(Outcome::kFell);
    case kKneeLimit:
      return hybrid::Jump::Stop(Outcome::kActuatorLimit);
    case kSample:
      ctx_->Sample(t, x);
      // A stop time on the sample grid crosses in the same step as the sample, within the
      // event tolerance; the sample wins and the stop guard, already past zero after the
      // restart, would never arm (engine semantics). So the sample also checks it.
      if (t >= ctx_->t_stop) return hybrid::Jump::Stop(Outcome::kSectionReached);
      return hybrid::Jump::Continue(domain);
    default:
      return hybrid::Jump::Stop(Outcome::kInternalError);
  }
}

}  // namespace hopstab::sea_leg
