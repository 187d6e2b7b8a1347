// cablepath robot: the joint-angle time series Theta(t) (paper, Sec. 2.1), from a CSV export or
// from a list of transit poses (inverse kinematics + synchronised trapezoidal profiles).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "robot/kinematics.h"
#include "robot/robot_model.h"

namespace cablepath {

// When a planned motion is at one of its transit poses: it arrives at `arrive`, dwells, and
// leaves at `leave` (s from the start; equal without a dwell).
struct PoseVisit {
  std::string name;
  double arrive = 0.0;
  double leave = 0.0;
};

// The most samples a motion may have (duration / dt + 1): checked before any is allocated, by
// LoadMotionCsv and PlanMotion (docs/RELIABILITY.md, "Limits").
constexpr long long kMaxMotionSamplesOfAnyMotion = 1000000;

// Joint angles sampled at a fixed step: sample k is at t = k * dt.
struct Motion {
  std::string name;
  double dt = 1e-3;                // s
  std::vector<Eigen::VectorXd> q;  // rad / m, [num_dofs] each
  // One per transit pose, in order (PlanMotion); empty for a motion read from CSV.
  std::vector<PoseVisit> visits;
  double duration() const { return q.empty() ? 0.0 : dt * static_cast<double>(q.size() - 1); }
};

// Reads a CSV: a header row with a time column (`time_s` or `t_s`, seconds) and one column per
// moving joint named `<joint>_deg` or `<joint>_rad` (all joints of the robot, any order); then
// rows of numbers with increasing time. Resampled at `dt` by linear interpolation. Throws
// std::runtime_error naming the file, line, column and value for anything malformed, and for
// angles outside the joint limits.
Motion LoadMotionCsv(const std::string& path, const RobotModel& robot, double dt);
// Writes `time_s,<joint>_deg,...` (degrees, revolute; metres for prismatic as `<joint>_m`), to a
// temporary beside `path` renamed into place. Throws std::runtime_error naming the file.
void SaveMotionCsv(const std::string& path, const RobotModel& robot, const Motion& motion);
std::string MotionCsvText(const RobotModel& robot, const Motion& motion);

// One transit pose: joint space (degrees) or Cartesian (tool position in mm and roll/pitch/yaw
// in degrees in the base frame), with a dwell time spent at it.
struct TransitPose {
  std::string name;
  bool cartesian = false;
  Eigen::VectorXd joints_deg;  // joint space [num_dofs]
  Vec3 xyz_mm = Vec3::Zero();  // Cartesian
  Vec3 rpy_deg = Vec3::Zero();
  double dwell_s = 0.0;
};

struct MotionLimits {
  Eigen::VectorXd max_velocity;      // rad/s per dof
  Eigen::VectorXd max_acceleration;  // rad/s^2 per dof
  double accel_fraction = 0.25;      // share of a move spent accelerating (and decelerating)
};

// Turns transit poses into a motion: Cartesian poses solved by IK seeded with the previous pose
// (the first with `seed`), moves between poses as synchronised trapezoids (every joint starts
// and stops together, none exceeds its velocity or acceleration limit), sampled at dt.
// Throws std::runtime_error naming the pose that is unreachable or outside the limits.
Motion PlanMotion(const std::string& name, const RobotModel& robot, const LinkFrame& tool,
                  const std::vector<TransitPose>& poses, const Eigen::VectorXd& seed, const MotionLimits& limits,
                  double dt);

// The paper's pick-and-place (Sec. 3.2) with place yaw alpha: start -> pick at (500, 0, 170) mm
// -> place at (400, 400, 170) mm with yaw alpha -> start. The tool (grasp) axis points down
// (roll 180); yaw 0 is the tool's x-axis along the base's x-axis.
// `start` is the start pose (joint space, degrees).
std::vector<TransitPose> PickAndPlacePoses(const Eigen::VectorXd& start_deg, double yaw_deg, double dwell_s = 0.2);

}  // namespace cablepath
