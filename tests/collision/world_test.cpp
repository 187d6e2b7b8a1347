// CollisionWorld (collision/world.cpp): one obstacle per link collision and per fixture, named,
// owned and posed as declared, as FCL geometry of the declared shape and size; bad fixtures named.
#include <gtest/gtest.h>

#include <fcl/fcl.h>

#include <stdexcept>

#include "collision/world.h"

namespace cablepath {
namespace {

std::shared_ptr<const TriangleMesh> Tetrahedron() {
  auto mesh = std::make_shared<TriangleMesh>();
  mesh->vertices = {Vec3(0, 0, 0), Vec3(0.1, 0, 0), Vec3(0, 0.2, 0), Vec3(0, 0, 0.3)};
  mesh->triangles = {Eigen::Vector3i(0, 2, 1), Eigen::Vector3i(0, 1, 3), Eigen::Vector3i(0, 3, 2),
                     Eigen::Vector3i(1, 2, 3)};
  mesh->aabb_min = Vec3::Zero();
  mesh->aabb_max = Vec3(0.1, 0.2, 0.3);
  return mesh;
}

// base (box + cylinder), arm (no geometry), hand (sphere + mesh).
RobotModel ThreeLinks() {
  RobotModel r;
  r.name = "three";
  RobotLink base, arm, hand;
  base.name = "base";
  arm.name = "arm";
  arm.parent_joint = 0;
  hand.name = "hand";
  hand.parent_joint = 1;
  CollisionGeometry box, cyl, sphere, mesh;
  box.type = GeometryType::kBox;
  box.size = Vec3(0.1, 0.2, 0.3);
  box.X_LG.p = Vec3(0, 0, 0.15);
  cyl.type = GeometryType::kCylinder;
  cyl.size = Vec3(0.05, 0.4, 0);
  cyl.X_LG.q = Quat(Eigen::AngleAxisd(0.5, Vec3::UnitX()));
  sphere.type = GeometryType::kSphere;
  sphere.size = Vec3(0.03, 0, 0);
  mesh.type = GeometryType::kMesh;
  mesh.mesh = Tetrahedron();
  mesh.X_LG.p = Vec3(0.01, 0.02, 0.03);
  base.collisions = {box, cyl};
  hand.collisions = {sphere, mesh};
  RobotJoint j0, j1;
  j0.parent_link = 0;
  j0.child_link = 1;
  j1.parent_link = 1;
  j1.child_link = 2;
  r.links = {base, arm, hand};
  r.joints = {j0, j1};
  return r;
}

TEST(CollisionWorld, OneObstaclePerLinkGeometryThenPerFixture) {
  const RobotModel robot = ThreeLinks();
  Fixture table;
  table.name = "table";
  table.size = Vec3(1.0, 0.8, 0.05);
  table.X_WF.p = Vec3(0.5, 0, -0.025);
  Fixture part;
  part.name = "part";
  part.type = GeometryType::kMesh;
  part.mesh = Tetrahedron();
  const CollisionWorld world(&robot, {table, part});
  ASSERT_EQ(world.num_obstacles(), 6);
  const auto& o = world.obstacles();
  const std::vector<std::string> names{"link:base#0", "link:base#1",   "link:hand#0",
                                       "link:hand#1", "fixture:table", "fixture:part"};
  const std::vector<std::string> owners{"base", "base", "hand", "hand", "table", "part"};
  const std::vector<int> links{0, 0, 2, 2, -1, -1};
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(o[i].name, names[i]);
    EXPECT_EQ(o[i].owner, owners[i]);
    EXPECT_EQ(o[i].link, links[i]);
    ASSERT_TRUE(o[i].geometry) << i;
  }
  // Poses: the geometry's in its link's frame; a fixture's in the world.
  EXPECT_EQ(o[0].X_LG.p, Vec3(0, 0, 0.15));
  EXPECT_TRUE(o[1].X_LG.q.isApprox(Quat(Eigen::AngleAxisd(0.5, Vec3::UnitX())), 0.0));
  EXPECT_EQ(o[3].X_LG.p, Vec3(0.01, 0.02, 0.03));
  EXPECT_EQ(o[4].X_LG.p, Vec3(0.5, 0, -0.025));
  // Shapes and sizes (a box's size is its full extents; a cylinder's (radius, length)).
  ASSERT_EQ(o[0].geometry->getNodeType(), fcl::GEOM_BOX);
  EXPECT_EQ(static_cast<const fcl::Boxd&>(*o[0].geometry).side, fcl::Vector3d(0.1, 0.2, 0.3));
  ASSERT_EQ(o[1].geometry->getNodeType(), fcl::GEOM_CYLINDER);
  EXPECT_EQ(static_cast<const fcl::Cylinderd&>(*o[1].geometry).radius, 0.05);
  EXPECT_EQ(static_cast<const fcl::Cylinderd&>(*o[1].geometry).lz, 0.4);
  ASSERT_EQ(o[2].geometry->getNodeType(), fcl::GEOM_SPHERE);
  EXPECT_EQ(static_cast<const fcl::Sphered&>(*o[2].geometry).radius, 0.03);
  for (int i : {3, 5}) {
    ASSERT_EQ(o[i].geometry->getNodeType(), fcl::BV_OBBRSS) << i;
    const auto& bvh = static_cast<const fcl::BVHModel<fcl::OBBRSSd>&>(*o[i].geometry);
    EXPECT_EQ(bvh.num_tris, 4);
    EXPECT_EQ(bvh.num_vertices, 4);
    EXPECT_EQ(bvh.vertices[3], fcl::Vector3d(0, 0, 0.3));
  }
  ASSERT_EQ(o[4].geometry->getNodeType(), fcl::GEOM_BOX);
  EXPECT_EQ(static_cast<const fcl::Boxd&>(*o[4].geometry).side, fcl::Vector3d(1.0, 0.8, 0.05));
  // Local bounding boxes are computed (the contacts' broad phase reads them).
  EXPECT_NEAR(o[0].geometry->aabb_local.max_.z(), 0.15, 1e-12);
  EXPECT_NEAR(o[3].geometry->aabb_local.max_.y(), 0.2, 1e-12);
  // By link.
  EXPECT_EQ(world.ObstaclesOfLink(0), (std::vector<int>{0, 1}));
  EXPECT_TRUE(world.ObstaclesOfLink(1).empty());
  EXPECT_EQ(world.ObstaclesOfLink(2), (std::vector<int>{2, 3}));
  EXPECT_TRUE(world.ObstaclesOfLink(7).empty());
  EXPECT_TRUE(world.ObstaclesOfLink(-1).size() == 2u);  // the fixtures move with no link
}

TEST(CollisionWorld, FixturesOnlyWithoutARobot) {
  Fixture floor;
  floor.name = "floor";
  floor.size = Vec3(2, 2, 0.01);
  const CollisionWorld world(nullptr, {floor});
  ASSERT_EQ(world.num_obstacles(), 1);
  EXPECT_EQ(world.obstacles()[0].name, "fixture:floor");
  EXPECT_TRUE(CollisionWorld(nullptr, {}).obstacles().empty());
}

TEST(CollisionWorld, BadFixtureNamedWithItsValue) {
  Fixture flat;
  flat.name = "shelf";
  flat.size = Vec3(0.5, 0.0, 0.02);
  try {
    CollisionWorld(nullptr, {flat});
    FAIL() << "no error for a zero-size box";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("fixture 'shelf': invalid box size_mm (500   0  20)"), std::string::npos)
        << e.what();
  }
  Fixture nan_box = flat;
  nan_box.size = Vec3(0.5, NAN, 0.02);
  EXPECT_THROW(CollisionWorld(nullptr, {nan_box}), std::invalid_argument);
  Fixture no_mesh;
  no_mesh.name = "bracket";
  no_mesh.type = GeometryType::kMesh;
  try {
    CollisionWorld(nullptr, {no_mesh});
    FAIL() << "no error for a mesh fixture without a mesh";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "fixture 'bracket': mesh missing");
  }
}

}  // namespace
}  // namespace cablepath
