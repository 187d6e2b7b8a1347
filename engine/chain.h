// cablepath engine: the chain of rigid bodies joined by 6-DoF virtual joints.
//
// Model (immutable, shareable between many simulations) apart from State (small, one per
// simulation). Topology is a chain: joint j joins body j (side a) and body j + 1 (side b).
// Bodies may be kinematic (pose prescribed over time, e.g. a cable guide moving with a link).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "engine/math.h"

namespace cablepath {

// One rigid body of the chain, as given when the model is built.
struct BodySpec {
  double mass = 0.0;                // kg; ignored for kinematic bodies
  Vec3 inertia = Vec3::Zero();      // kg m^2, principal moments in the body frame
  bool kinematic = false;           // pose prescribed by the caller, infinite mass
  Vec3 force = Vec3::Zero();        // N, constant external force in world frame (e.g. a tip load)
  Vec3 force_point = Vec3::Zero();  // m, where `force` acts, body frame (0 = centre of mass)
  Vec3 torque = Vec3::Zero();       // N m, constant external torque in world frame
};

// The paper's 6-DoF virtual joint (Eq. 1): three translational and three rotational Hooke springs
// about the rest relative pose, each with stiffness and damping. Axis order: x, y, z (translation,
// in body a's frame) then phi (twist about x), theta (about y), psi (about z).
struct JointSpec {
  Vec3 anchor_a = Vec3::Zero();           // m, joint point in body a's frame
  Vec3 anchor_b = Vec3::Zero();           // m, joint point in body b's frame
  Quat rest_rotation = Quat::Identity();  // rest orientation of b relative to a (q_a^* q_b)
  Vec6 stiffness = Vec6::Zero();          // N/m (x, y, z) and N m/rad (phi, theta, psi); > 0
  Vec6 damping = Vec6::Zero();            // N s/m and N m s/rad; >= 0
};

// Immutable chain model: flat arrays, one entry per body / joint, read through accessors. Built
// once and validated; a model has no setters, so the fields derived at construction (the inverse
// masses, the compliances, the isotropy and rest-identity flags the solver's fast paths use) can
// never disagree with the springs they come from. Shareable, read-only, by any number of
// simulations and threads. A copy is the same model (same id()).
class ChainModel {
 public:
  // Builds and validates. Throws std::invalid_argument naming the body/joint and value.
  ChainModel(const std::vector<BodySpec>& bodies, const std::vector<JointSpec>& joints, const Vec3& gravity);

  int num_bodies() const { return static_cast<int>(inv_mass_.size()); }
  int num_joints() const { return static_cast<int>(anchor_a_.size()); }
  // Identifies the model a ChainWorkspace was built for (distinct for every model constructed in
  // this process; copies share it).
  uint64_t id() const { return id_; }
  const Vec3& gravity() const { return gravity_; }  // m/s^2

  // Per body i in [0, num_bodies).
  bool kinematic(int i) const { return inv_mass_[i] == 0.0; }
  double inv_mass(int i) const { return inv_mass_[i]; }             // 1/kg, 0 for kinematic
  const Vec3& inv_inertia(int i) const { return inv_inertia_[i]; }  // 1/(kg m^2), body frame
  const Vec3& force(int i) const { return force_[i]; }              // N, world
  const Vec3& force_point(int i) const { return force_point_[i]; }  // m, body frame
  const Vec3& torque(int i) const { return torque_[i]; }            // N m, world

  // Per joint j in [0, num_joints).
  const Vec3& anchor_a(int j) const { return anchor_a_[j]; }                      // m, body a's frame
  const Vec3& anchor_b(int j) const { return anchor_b_[j]; }                      // m, body b's frame
  const Quat& rest_rotation_conj(int j) const { return rest_rotation_conj_[j]; }  // (q_rest)^*
  const Vec6& compliance(int j) const { return compliance_[j]; }                  // 1/stiffness
  const Vec6& damping(int j) const { return damping_[j]; }
  // The x, y, z springs and dampers are equal (the translation rows may be taken in the world frame).
  bool isotropic_translation(int j) const { return isotropic_translation_[j] != 0; }
  bool rest_identity(int j) const { return rest_identity_[j] != 0; }  // rest rotation is the identity

 private:
  std::vector<double> inv_mass_;
  std::vector<Vec3> inv_inertia_;
  std::vector<Vec3> force_;
  std::vector<Vec3> force_point_;
  std::vector<Vec3> torque_;
  std::vector<Vec3> anchor_a_, anchor_b_;
  std::vector<Quat> rest_rotation_conj_;
  std::vector<Vec6> compliance_;
  std::vector<Vec6> damping_;
  std::vector<char> isotropic_translation_;
  std::vector<char> rest_identity_;
  Vec3 gravity_;
  uint64_t id_ = 0;
};

// Why a simulation stopped.
// kSingular: a joint system S_j had a non-positive pivot (a degenerate state); `body` then names
// the joint, and `step` the step (or, in Equilibrate, the implicit step).
enum class SimCode { kOk = 0, kNonFinite, kDiverged, kSingular };

struct SimStatus {
  SimCode code = SimCode::kOk;
  int64_t step = -1;  // step index at which the failure was detected
  int body = -1;      // sub-segment / body index
  std::string message;
  bool ok() const { return code == SimCode::kOk; }
};

// Mutable state of one simulation [num_bodies] each.
struct ChainState {
  std::vector<Vec3> p;                 // m, body origin (centre of mass) in world
  std::vector<Quat> q;                 // body orientation in world
  std::vector<Vec3> v;                 // m/s
  std::vector<Vec3> w;                 // rad/s, world frame
  std::vector<Pose> kinematic_target;  // pose the kinematic bodies reach at the end of the next step
  double time = 0.0;                   // s
  int64_t step = 0;
  SimStatus status;

  // A state at rest with every body at the given pose (targets = current poses).
  static ChainState AtRest(const std::vector<Pose>& poses);
};

}  // namespace cablepath
