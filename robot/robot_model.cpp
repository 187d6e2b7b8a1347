#include "robot/robot_model.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace cablepath {

int RobotModel::LinkIndex(const std::string& n) const {
  for (size_t i = 0; i < links.size(); ++i)
    if (links[i].name == n) return static_cast<int>(i);
  throw std::invalid_argument("robot '" + name + "' has no link '" + n + "'");
}

int RobotModel::JointIndex(const std::string& n) const {
  for (size_t i = 0; i < joints.size(); ++i)
    if (joints[i].name == n) return static_cast<int>(i);
  throw std::invalid_argument("robot '" + name + "' has no joint '" + n + "'");
}

std::vector<Pose> RobotModel::ForwardKinematics(const Eigen::VectorXd& q) const {
  if (q.size() != num_dofs()) {
    std::ostringstream os;
    os << "robot '" << name << "': joint vector has " << q.size() << " values, expected " << num_dofs();
    throw std::invalid_argument(os.str());
  }
  if (!q.allFinite()) throw std::invalid_argument("robot '" + name + "': joint vector not finite");
  std::vector<Pose> X(links.size());
  for (size_t l = 0; l < links.size(); ++l) {
    const int jn = links[l].parent_joint;
    if (jn < 0) continue;  // root at identity
    const RobotJoint& j = joints[jn];
    Pose motion;
    if (j.type == JointType::kRevolute || j.type == JointType::kContinuous)
      motion.q = Quat(Eigen::AngleAxisd(q[j.dof], j.axis));
    else if (j.type == JointType::kPrismatic)
      motion.p = j.axis * q[j.dof];
    X[l] = X[j.parent_link] * j.X_PJ * motion;
  }
  return X;
}

void RobotModel::CheckLimits(const Eigen::VectorXd& q, const std::string& where) const {
  for (int d = 0; d < num_dofs(); ++d) {
    const RobotJoint& j = joints[dof_joints[d]];
    if (j.type == JointType::kContinuous) continue;
    if (q[d] < j.lower - 1e-9 || q[d] > j.upper + 1e-9) {
      const bool rev = j.type == JointType::kRevolute;
      const double k = rev ? 180.0 / M_PI : 1.0;
      std::ostringstream os;
      os << where << ": joint '" << j.name << "' = " << q[d] * k << (rev ? " deg" : " m") << " is outside its limits ["
         << j.lower * k << ", " << j.upper * k << "]";
      throw std::invalid_argument(os.str());
    }
  }
}

Eigen::MatrixXd RobotModel::PointJacobian(const std::vector<Pose>& X_WL, int link, const Vec3& p_W) const {
  Eigen::MatrixXd jac = Eigen::MatrixXd::Zero(6, num_dofs());
  // Walk from the link to the root; each moving joint contributes its column.
  for (int l = link; links[l].parent_joint >= 0;) {
    const RobotJoint& j = joints[links[l].parent_joint];
    if (j.dof >= 0) {
      // The joint frame is the child link's frame at q (origin and axis coincide).
      const Pose& X_WJ = X_WL[j.child_link];
      const Vec3 axis = X_WJ.q * j.axis;
      if (j.type == JointType::kPrismatic) {
        jac.block<3, 1>(0, j.dof) = axis;
      } else {
        jac.block<3, 1>(0, j.dof) = axis.cross(p_W - X_WJ.p);
        jac.block<3, 1>(3, j.dof) = axis;
      }
    }
    l = j.parent_link;
  }
  return jac;
}

}  // namespace cablepath
