// cablepath robot: a kinematic tree of links and joints with collision geometry, and its forward
// kinematics. Built from URDF by robot/urdf_loader.h; immutable once built.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "engine/math.h"
#include "robot/mesh.h"

namespace cablepath {

enum class JointType { kFixed, kRevolute, kContinuous, kPrismatic };

struct RobotJoint {
  std::string name;
  JointType type = JointType::kFixed;
  int parent_link = -1, child_link = -1;
  Pose X_PJ;                        // joint frame in the parent link's frame (URDF origin)
  Vec3 axis = Vec3::UnitZ();        // unit, joint frame
  double lower = 0.0, upper = 0.0;  // rad or m; +-inf for continuous
  double max_velocity = 0.0;        // rad/s or m/s from the URDF (0 = not given)
  int dof = -1;                     // index in the joint vector, -1 for fixed joints
};

enum class GeometryType { kBox, kCylinder, kSphere, kMesh };

struct CollisionGeometry {
  GeometryType type = GeometryType::kBox;
  Vec3 size = Vec3::Zero();                  // m: box full extents; cylinder (radius, length, -); sphere (radius, -, -)
  std::shared_ptr<const TriangleMesh> mesh;  // for kMesh
  Pose X_LG;                                 // geometry frame in the link frame
};

struct RobotLink {
  std::string name;
  int parent_joint = -1;  // -1 for the root
  std::vector<CollisionGeometry> collisions;
};

class RobotModel {
 public:
  std::string name;
  std::string source;              // URDF file
  std::vector<RobotLink> links;    // topological order: a parent before its children
  std::vector<RobotJoint> joints;  // in the order of their child links
  std::vector<int> dof_joints;     // joint index of each degree of freedom

  int num_dofs() const { return static_cast<int>(dof_joints.size()); }
  // Throws std::invalid_argument naming the link if there is none of that name.
  int LinkIndex(const std::string& link_name) const;
  int JointIndex(const std::string& joint_name) const;
  // World pose of every link (root at identity) for joint vector q (rad / m) [num_dofs].
  // Throws std::invalid_argument if q has the wrong size or is not finite.
  std::vector<Pose> ForwardKinematics(const Eigen::VectorXd& q) const;
  // Throws std::invalid_argument naming the first joint outside its limits, with value in degrees
  // (revolute) or metres (prismatic).
  void CheckLimits(const Eigen::VectorXd& q, const std::string& where) const;
  // Geometric Jacobian (6 x num_dofs: linear then angular, world frame) of point p_W fixed to
  // link `link` for the link poses X_WL of ForwardKinematics(q).
  Eigen::MatrixXd PointJacobian(const std::vector<Pose>& X_WL, int link, const Vec3& p_W) const;
};

}  // namespace cablepath
