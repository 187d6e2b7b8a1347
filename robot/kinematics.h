// cablepath robot: inverse kinematics on a URDF chain (damped least squares), seeded by the
// previous pose so that the solution stays on the nearest branch.
#pragma once

#include <string>

#include "robot/robot_model.h"

namespace cablepath {

// A frame fixed to a link: the tool (or a guide) is X_WL(q) * X_LT.
struct LinkFrame {
  int link = -1;
  Pose X_LT;
};

struct IkOptions {
  int max_iterations = 300;
  double tolerance_position = 1e-7;  // m
  double tolerance_rotation = 1e-7;  // rad
  double damping = 1e-4;             // damped least squares lambda (m or rad)
};

// Solves X_WL(q) X_LT = X_WT_target starting from `seed` [num_dofs], respecting joint limits.
// Returns true and sets *q on success. Tries the seed first, then deterministic perturbations of
// it, and returns the converged solution closest to the seed.
bool SolveIk(const RobotModel& robot, const LinkFrame& tool, const Pose& X_WT_target, const Eigen::VectorXd& seed,
             Eigen::VectorXd* q, const IkOptions& options = {});

// Roll-pitch-yaw (URDF convention: R = Rz(yaw) Ry(pitch) Rx(roll)), radians.
Quat QuatFromRpy(double roll, double pitch, double yaw);
Vec3 RpyFromQuat(const Quat& q);

}  // namespace cablepath
