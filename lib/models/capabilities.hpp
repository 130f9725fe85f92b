// Typed capabilities: small interfaces a model package implements beyond the apex map, so
// analyses and controllers use what a model offers without knowing the model (no cast to a
// concrete model outside its package; docs/CONTRACTS.md).
//
// A package declares the set it implements in its ModelInfo (models/model.hpp); analysis and
// controller entries declare the set they need, which gives the compatibility table of
// `hopstab list` and the exit-2 refusal of a job that pairs them with a model lacking one.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace hopstab::models {

using Vec = Eigen::VectorXd;
struct MapResult;
struct Trajectory;

enum class Capability : unsigned {
  kApproximateStanceMap = 1u << 0,  // a closed-form stance map beside the integrated one
  kVppPosture = 1u << 1,            // trunk posture steered by a virtual pivot point angle
  kFootPlacement = 1u << 2,         // where the foot lands for an apex state and input
};

// A set of capabilities (bit set over Capability).
class CapabilitySet {
 public:
  constexpr CapabilitySet() = default;
  constexpr CapabilitySet(Capability c) : bits_(unsigned(c)) {}  // NOLINT: a set of one
  constexpr CapabilitySet operator|(CapabilitySet o) const { return Bits(bits_ | o.bits_); }
  constexpr bool Has(Capability c) const { return (bits_ & unsigned(c)) != 0; }
  // True when every capability of `need` is in this set.
  constexpr bool Covers(CapabilitySet need) const { return (bits_ & need.bits_) == need.bits_; }
  constexpr bool empty() const { return bits_ == 0; }
  constexpr bool operator==(CapabilitySet o) const { return bits_ == o.bits_; }
  // Names of the members, e.g. {"approximate_stance_map"}.
  std::vector<std::string> Names() const;

 private:
  static constexpr CapabilitySet Bits(unsigned b) {
    CapabilitySet s;
    s.bits_ = b;
    return s;
  }
  unsigned bits_ = 0;
};
constexpr CapabilitySet operator|(Capability a, Capability b) {
  return CapabilitySet(a) | CapabilitySet(b);
}
// Every capability, in declaration order, with its name (for `hopstab list`).
const std::vector<std::pair<Capability, std::string>>& AllCapabilities();

// Active SLIP (Piovan & Byl, sec. III-A): the closed-form approximate stance map and the
// integrated one, whichever the model's `stance` key selects for Map().
class ApproximateStanceMap {
 public:
  virtual ~ApproximateStanceMap() = default;
  virtual MapResult MapApproximate(const Vec& s, const Vec& u) const = 0;
  virtual MapResult MapNumerical(const Vec& s, const Vec& u, Trajectory* traj = nullptr) const = 0;
};

// Trunk posture by a VPP angle (Sharbafi et al., sec. II-D): what the VPP gain design needs.
class VppPosture {
 public:
  virtual ~VppPosture() = default;
  // The upright, non-rotating apex at height y (the linearisation's reference guess).
  virtual Vec UprightApex(double y) const = 0;
  // Section components the VPP angle steers (eq. 7's reduced state: all but the height).
  virtual std::vector<int> PostureComponents() const = 0;
  // Eq. 13: the apex height the hopping settles at when the trunk's kinetic energy goes into
  // height, from the initial apex s0.
  virtual double FinalHeightEstimate(const Vec& s0) const = 0;
};

// Foot placement for foothold planning (Piovan & Byl, sec. V): the foot's ground x for a step
// from apex state s at ground x x_apex with input u, given the apex -> touch-down time.
class FootPlacement {
 public:
  virtual ~FootPlacement() = default;
  virtual double FootX(double x_apex, const Vec& s, const Vec& u, double td_time) const = 0;
};

}  // namespace hopstab::models
