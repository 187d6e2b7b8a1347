#include "engine/chain.h"

#include <atomic>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace cablepath {
namespace {

void Require(bool ok, const std::string& what, double value) {
  if (ok) return;
  std::ostringstream os;
  os << "invalid chain model: " << what << " = " << value;
  throw std::invalid_argument(os.str());
}

bool FiniteVec(const Eigen::Ref<const Eigen::VectorXd>& v) { return v.allFinite(); }

// Model ids: 0 is no model (a default-constructed workspace).
std::atomic<uint64_t> next_model_id{1};

}  // namespace

ChainModel::ChainModel(const std::vector<BodySpec>& bodies, const std::vector<JointSpec>& joints, const Vec3& gravity)
    : gravity_(gravity), id_(next_model_id.fetch_add(1, std::memory_order_relaxed)) {
  Require(bodies.size() >= 2, "number of bodies", static_cast<double>(bodies.size()));
  Require(joints.size() + 1 == bodies.size(), "number of joints (must be bodies - 1)",
          static_cast<double>(joints.size()));
  Require(gravity.allFinite(), "gravity norm", gravity.norm());
  const int nb = static_cast<int>(bodies.size());
  inv_mass_.resize(nb);
  inv_inertia_.resize(nb);
  force_.resize(nb);
  force_point_.resize(nb);
  torque_.resize(nb);
  for (int i = 0; i < nb; ++i) {
    const BodySpec& b = bodies[i];
    const std::string name = "body[" + std::to_string(i) + "]";
    Require(FiniteVec(b.force) && FiniteVec(b.torque), name + ".force/torque norm", b.force.norm() + b.torque.norm());
    force_[i] = b.force;
    force_point_[i] = b.force_point;
    torque_[i] = b.torque;
    if (b.kinematic) {
      inv_mass_[i] = 0.0;
      inv_inertia_[i] = Vec3::Zero();
      continue;
    }
    Require(std::isfinite(b.mass) && b.mass > 0.0, name + ".mass [kg]", b.mass);
    for (int k = 0; k < 3; ++k)
      Require(std::isfinite(b.inertia[k]) && b.inertia[k] > 0.0, name + ".inertia[" + std::to_string(k) + "] [kg m^2]",
              b.inertia[k]);
    inv_mass_[i] = 1.0 / b.mass;
    inv_inertia_[i] = b.inertia.cwiseInverse();
  }
  const int nj = static_cast<int>(joints.size());
  anchor_a_.resize(nj);
  anchor_b_.resize(nj);
  rest_rotation_conj_.resize(nj);
  compliance_.resize(nj);
  damping_.resize(nj);
  isotropic_translation_.resize(nj);
  rest_identity_.resize(nj);
  for (int j = 0; j < nj; ++j) {
    const JointSpec& s = joints[j];
    const std::string name = "joint[" + std::to_string(j) + "]";
    Require(bodies[j].kinematic == false || bodies[j + 1].kinematic == false,
            name + " joins two kinematic bodies; body index", j);
    Require(FiniteVec(s.anchor_a) && FiniteVec(s.anchor_b), name + ".anchor norm",
            s.anchor_a.norm() + s.anchor_b.norm());
    Require(std::isfinite(s.rest_rotation.norm()) && std::abs(s.rest_rotation.norm() - 1.0) < 1e-9,
            name + ".rest_rotation norm", s.rest_rotation.norm());
    for (int k = 0; k < 6; ++k) {
      Require(std::isfinite(s.stiffness[k]) && s.stiffness[k] > 0.0, name + ".stiffness[" + std::to_string(k) + "]",
              s.stiffness[k]);
      Require(std::isfinite(s.damping[k]) && s.damping[k] >= 0.0, name + ".damping[" + std::to_string(k) + "]",
              s.damping[k]);
    }
    anchor_a_[j] = s.anchor_a;
    anchor_b_[j] = s.anchor_b;
    rest_rotation_conj_[j] = s.rest_rotation.conjugate();
    compliance_[j] = s.stiffness.cwiseInverse();
    damping_[j] = s.damping;
    isotropic_translation_[j] = s.stiffness[0] == s.stiffness[1] && s.stiffness[1] == s.stiffness[2] &&
                                s.damping[0] == s.damping[1] && s.damping[1] == s.damping[2];
    rest_identity_[j] = s.rest_rotation.coeffs() == Quat::Identity().coeffs();
  }
}

ChainState ChainState::AtRest(const std::vector<Pose>& poses) {
  ChainState s;
  const size_t n = poses.size();
  s.p.resize(n);
  s.q.resize(n);
  s.v.assign(n, Vec3::Zero());
  s.w.assign(n, Vec3::Zero());
  s.kinematic_target = poses;
  for (size_t i = 0; i < n; ++i) {
    s.p[i] = poses[i].p;
    s.q[i] = poses[i].q.normalized();
  }
  return s;
}

}  // namespace cablepath
