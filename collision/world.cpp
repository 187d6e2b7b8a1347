#include "collision/world.h"

#include <sstream>
#include <stdexcept>

#include <fcl/fcl.h>

namespace cablepath {
namespace {

std::shared_ptr<fcl::CollisionGeometryd> MakeMeshGeometry(const TriangleMesh& mesh) {
  auto bvh = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
  std::vector<fcl::Vector3d> v(mesh.vertices.begin(), mesh.vertices.end());
  std::vector<fcl::Triangle> t;
  t.reserve(mesh.triangles.size());
  for (const auto& tri : mesh.triangles) t.emplace_back(tri[0], tri[1], tri[2]);
  bvh->beginModel(static_cast<int>(t.size()), static_cast<int>(v.size()));
  bvh->addSubModel(v, t);
  bvh->endModel();
  bvh->computeLocalAABB();
  return bvh;
}

std::shared_ptr<fcl::CollisionGeometryd> MakeGeometry(const CollisionGeometry& g) {
  std::shared_ptr<fcl::CollisionGeometryd> out;
  switch (g.type) {
    case GeometryType::kBox:
      out = std::make_shared<fcl::Boxd>(g.size.x(), g.size.y(), g.size.z());
      break;
    case GeometryType::kCylinder:
      out = std::make_shared<fcl::Cylinderd>(g.size.x(), g.size.y());
      break;
    case GeometryType::kSphere:
      out = std::make_shared<fcl::Sphered>(g.size.x());
      break;
    case GeometryType::kMesh:
      return MakeMeshGeometry(*g.mesh);
  }
  out->computeLocalAABB();
  return out;
}

}  // namespace

CollisionWorld::CollisionWorld(const RobotModel* robot, const std::vector<Fixture>& fixtures) {
  if (robot != nullptr) {
    for (size_t l = 0; l < robot->links.size(); ++l) {
      const RobotLink& link = robot->links[l];
      for (size_t k = 0; k < link.collisions.size(); ++k) {
        Obstacle o;
        o.name = "link:" + link.name + "#" + std::to_string(k);
        o.owner = link.name;
        o.link = static_cast<int>(l);
        o.X_LG = link.collisions[k].X_LG;
        o.geometry = MakeGeometry(link.collisions[k]);
        obstacles_.push_back(std::move(o));
      }
    }
  }
  for (const Fixture& f : fixtures) {
    if (f.type == GeometryType::kBox && !(f.size.allFinite() && (f.size.array() > 0).all())) {
      std::ostringstream os;
      os << "fixture '" << f.name << "': invalid box size_mm (" << (f.size * 1e3).transpose() << ")";
      throw std::invalid_argument(os.str());
    }
    if (f.type == GeometryType::kMesh && !f.mesh) throw std::invalid_argument("fixture '" + f.name + "': mesh missing");
    Obstacle o;
    o.name = "fixture:" + f.name;
    o.owner = f.name;
    o.link = -1;
    o.X_LG = f.X_WF;
    CollisionGeometry g;
    g.type = f.type;
    g.size = f.size;
    g.mesh = f.mesh;
    o.geometry = MakeGeometry(g);
    obstacles_.push_back(std::move(o));
  }
}

std::vector<int> CollisionWorld::ObstaclesOfLink(int link) const {
  std::vector<int> out;
  for (size_t i = 0; i < obstacles_.size(); ++i)
    if (obstacles_[i].link == link) out.push_back(static_cast<int>(i));
  return out;
}

}  // namespace cablepath
