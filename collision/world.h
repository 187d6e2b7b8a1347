// cablepath collision: the obstacles a cable can touch (the arm's links and the fixtures), as FCL
// geometry built once and shared by every simulation and thread. FCL's CollisionObject
// constructor rewrites a geometry's local bounds in place (computeLocalAABB), with the same values
// but, for a mesh, through others on the way: CableContacts makes its objects one at a time and
// keeps a copy of the bounds (collision/cable_contacts.cpp). Nothing else writes them.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "engine/math.h"
#include "robot/robot_model.h"

namespace fcl {
template <typename S>
class CollisionGeometry;
}  // namespace fcl

namespace cablepath {

// A fixed object in the robot cell (floor, tables, safety frame), in the world (base) frame.
struct Fixture {
  std::string name;
  GeometryType type = GeometryType::kBox;  // box (size = full extents) or mesh
  Vec3 size = Vec3::Zero();                // m
  std::shared_ptr<const TriangleMesh> mesh;
  Pose X_WF;
};

class CollisionWorld {
 public:
  struct Obstacle {
    std::string name;   // "link:<name>#k" or "fixture:<name>"
    std::string owner;  // the link's or the fixture's own name
    int link = -1;      // robot link it moves with, -1 for a fixture
    Pose X_LG;          // geometry pose in the link frame (world frame for fixtures)
    // Built once; only its local bounds are rewritten, by FCL objects made over it (above).
    std::shared_ptr<fcl::CollisionGeometry<double>> geometry;
  };

  // Every collision geometry of `robot` (may be null) and every fixture. Throws
  // std::invalid_argument naming a fixture with a non-positive size.
  CollisionWorld(const RobotModel* robot, const std::vector<Fixture>& fixtures);

  const std::vector<Obstacle>& obstacles() const { return obstacles_; }
  int num_obstacles() const { return static_cast<int>(obstacles_.size()); }
  // Indices of the obstacles attached to `link`.
  std::vector<int> ObstaclesOfLink(int link) const;

 private:
  std::vector<Obstacle> obstacles_;
};

}  // namespace cablepath
