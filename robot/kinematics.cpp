#include "robot/kinematics.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Dense>

namespace cablepath {

Quat QuatFromRpy(double roll, double pitch, double yaw) {
  return (Quat(Eigen::AngleAxisd(yaw, Vec3::UnitZ())) * Quat(Eigen::AngleAxisd(pitch, Vec3::UnitY())) *
          Quat(Eigen::AngleAxisd(roll, Vec3::UnitX())))
      .normalized();
}

Vec3 RpyFromQuat(const Quat& q) {
  const Mat3 r = q.toRotationMatrix();
  const double pitch = std::asin(std::clamp(-r(2, 0), -1.0, 1.0));
  const double roll = std::atan2(r(2, 1), r(2, 2));
  const double yaw = std::atan2(r(1, 0), r(0, 0));
  return Vec3(roll, pitch, yaw);
}

namespace {

// Damped least squares from one start; joint limits enforced by clamping each iterate.
bool Descend(const RobotModel& robot, const LinkFrame& tool, const Pose& target, Eigen::VectorXd q,
             Eigen::VectorXd* out, const IkOptions& o) {
  const int n = robot.num_dofs();
  Eigen::VectorXd lo(n), hi(n);
  for (int d = 0; d < n; ++d) {
    lo[d] = robot.joints[robot.dof_joints[d]].lower;
    hi[d] = robot.joints[robot.dof_joints[d]].upper;
  }
  q = q.cwiseMax(lo).cwiseMin(hi);
  for (int it = 0; it < o.max_iterations; ++it) {
    const std::vector<Pose> X = robot.ForwardKinematics(q);
    const Pose X_WT = X[tool.link] * tool.X_LT;
    Eigen::Matrix<double, 6, 1> e;
    e.head<3>() = target.p - X_WT.p;
    e.tail<3>() = LogMap(target.q * X_WT.q.conjugate());
    if (e.head<3>().norm() < o.tolerance_position && e.tail<3>().norm() < o.tolerance_rotation) {
      *out = q;
      return true;
    }
    const Eigen::MatrixXd j = robot.PointJacobian(X, tool.link, X_WT.p);
    const Eigen::Matrix<double, 6, 6> jjt = j * j.transpose() +
                                            o.damping * o.damping * Eigen::Matrix<double, 6, 6>::Identity();
    Eigen::VectorXd dq = j.transpose() * jjt.ldlt().solve(e);
    // Limit the step so the linearisation holds (0.3 rad per iteration at most).
    const double m = dq.cwiseAbs().maxCoeff();
    if (m > 0.3) dq *= 0.3 / m;
    q = (q + dq).cwiseMax(lo).cwiseMin(hi);
  }
  return false;
}

}  // namespace

bool SolveIk(const RobotModel& robot, const LinkFrame& tool, const Pose& target, const Eigen::VectorXd& seed,
             Eigen::VectorXd* q, const IkOptions& o) {
  Eigen::VectorXd sol;
  if (Descend(robot, tool, target, seed, &sol, o)) {
    *q = sol;
    return true;
  }
  // Deterministic restarts around the seed; keep the converged solution nearest to it.
  bool found = false;
  double best = std::numeric_limits<double>::infinity();
  const int n = robot.num_dofs();
  for (int k = 1; k <= 24; ++k) {
    Eigen::VectorXd start = seed;
    for (int d = 0; d < n; ++d) start[d] += 0.6 * std::sin(1.7 * k * (d + 1) + 0.3 * k);
    if (Descend(robot, tool, target, start, &sol, o)) {
      const double dist = (sol - seed).norm();
      if (dist < best) {
        best = dist;
        *q = sol;
        found = true;
      }
    }
  }
  return found;
}

}  // namespace cablepath
