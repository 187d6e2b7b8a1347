#include "robot/urdf_loader.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include <urdf_parser/urdf_parser.h>

namespace cablepath {
namespace fs = std::filesystem;
namespace {

[[noreturn]] void Fail(const std::string& file, const std::string& what) {
  throw std::runtime_error("URDF '" + file + "': " + what);
}

Pose ToPose(const urdf::Pose& p) {
  double x, y, z, w;
  p.rotation.getQuaternion(x, y, z, w);
  return Pose{Vec3(p.position.x, p.position.y, p.position.z), Quat(w, x, y, z).normalized()};
}

bool Inside(const fs::path& file, const fs::path& root) {
  const fs::path f = fs::weakly_canonical(file);
  const fs::path r = fs::weakly_canonical(root);
  auto fi = f.begin();
  for (auto ri = r.begin(); ri != r.end(); ++ri, ++fi) {
    if (ri->empty()) continue;  // trailing separator
    if (fi == f.end() || *fi != *ri) return false;
  }
  return true;
}

}  // namespace

std::string ResolveMeshPath(const std::string& ref, const std::string& base_dir,
                            const std::vector<std::string>& roots) {
  std::vector<fs::path> candidates;
  if (ref.rfind("package://", 0) == 0) {
    const std::string rest = ref.substr(10);
    const size_t slash = rest.find('/');
    if (slash == std::string::npos || slash == 0)
      throw std::runtime_error("mesh reference '" + ref + "': no package name");
    const std::string pkg = rest.substr(0, slash);
    const std::string inside = rest.substr(slash + 1);
    for (const std::string& r : roots) {
      candidates.push_back(fs::path(r) / pkg / inside);
      if (fs::path(r).filename() == pkg) candidates.push_back(fs::path(r) / inside);
    }
  } else if (ref.rfind("file://", 0) == 0) {
    candidates.push_back(fs::path(ref.substr(7)));
  } else if (fs::path(ref).is_absolute()) {
    candidates.push_back(fs::path(ref));
  } else {
    candidates.push_back(fs::path(base_dir) / ref);
  }
  for (const fs::path& c : candidates) {
    bool inside = false;
    for (const std::string& r : roots) inside = inside || Inside(c, r);
    if (!inside) {
      throw std::runtime_error("mesh reference '" + ref + "' resolves to '" +
                               fs::weakly_canonical(c).string() +
                               "', outside every search root");
    }
    if (fs::is_regular_file(c)) return fs::weakly_canonical(c).string();
  }
  if (ref.rfind("package://", 0) == 0)
    throw std::runtime_error("mesh reference '" + ref + "': package not found under the search roots");
  throw std::runtime_error("mesh reference '" + ref + "': file not found");
}

RobotModel LoadUrdf(const std::string& path, const UrdfLoadOptions& options) {
  if (!fs::is_regular_file(path)) Fail(path, "file not found");
  std::ifstream in(path);
  std::stringstream buf;
  buf << in.rdbuf();
  const std::string xml = buf.str();
  if (xml.find("<robot") == std::string::npos) Fail(path, "not a URDF: no <robot> element");
  const urdf::ModelInterfaceSharedPtr urdf = urdf::parseURDF(xml);
  if (!urdf) Fail(path, "urdfdom could not parse it (malformed XML or URDF; see the message above)");
  if (!urdf->getRoot()) Fail(path, "no root link");

  const std::string base_dir = fs::path(path).parent_path().string();
  std::vector<std::string> roots = options.search_roots;
  roots.push_back(base_dir.empty() ? std::string(".") : base_dir);

  RobotModel model;
  model.name = urdf->getName();
  model.source = path;
  std::map<std::string, std::shared_ptr<const TriangleMesh>> mesh_cache;
  auto load_mesh = [&](const std::string& link, const urdf::Mesh& m) {
    std::string file;
    try {
      file = ResolveMeshPath(m.filename, base_dir, roots);
    } catch (const std::exception& e) {
      Fail(path, "link '" + link + "': " + e.what());
    }
    const Vec3 scale(m.scale.x, m.scale.y, m.scale.z);
    std::ostringstream key;
    key << file << "|" << scale.transpose();
    auto it = mesh_cache.find(key.str());
    if (it != mesh_cache.end()) return it->second;
    std::shared_ptr<const TriangleMesh> mesh;
    try {
      mesh = std::make_shared<const TriangleMesh>(LoadMesh(file, scale));
    } catch (const std::exception& e) {
      Fail(path, "link '" + link + "': " + e.what());
    }
    mesh_cache[key.str()] = mesh;
    return mesh;
  };

  // Depth-first from the root, children in the URDF's order: parents come before children.
  std::vector<std::pair<urdf::LinkConstSharedPtr, int>> stack{{urdf->getRoot(), -1}};
  while (!stack.empty()) {
    auto [link, parent_joint] = stack.back();
    stack.pop_back();
    RobotLink rl;
    rl.name = link->name;
    rl.parent_joint = parent_joint;
    for (const auto& c : link->collision_array) {
      if (!c || !c->geometry) continue;
      CollisionGeometry g;
      g.X_LG = ToPose(c->origin);
      const auto& geo = *c->geometry;
      std::ostringstream bad;
      switch (geo.type) {
        case urdf::Geometry::BOX: {
          const auto& b = static_cast<const urdf::Box&>(geo);
          g.type = GeometryType::kBox;
          g.size = Vec3(b.dim.x, b.dim.y, b.dim.z);
          if (!(g.size.allFinite() && (g.size.array() > 0).all())) bad << "box size " << g.size.transpose();
          break;
        }
        case urdf::Geometry::CYLINDER: {
          const auto& cy = static_cast<const urdf::Cylinder&>(geo);
          g.type = GeometryType::kCylinder;
          g.size = Vec3(cy.radius, cy.length, 0);
          if (!(cy.radius > 0 && cy.length > 0)) bad << "cylinder radius " << cy.radius << " length " << cy.length;
          break;
        }
        case urdf::Geometry::SPHERE: {
          const auto& s = static_cast<const urdf::Sphere&>(geo);
          g.type = GeometryType::kSphere;
          g.size = Vec3(s.radius, 0, 0);
          if (!(s.radius > 0)) bad << "sphere radius " << s.radius;
          break;
        }
        case urdf::Geometry::MESH:
          g.type = GeometryType::kMesh;
          g.mesh = load_mesh(link->name, static_cast<const urdf::Mesh&>(geo));
          break;
      }
      if (!bad.str().empty()) Fail(path, "link '" + link->name + "' collision: invalid " + bad.str());
      rl.collisions.push_back(g);
    }
    if (options.check_visual_meshes) {
      for (const auto& v : link->visual_array)
        if (v && v->geometry && v->geometry->type == urdf::Geometry::MESH)
          load_mesh(link->name, static_cast<const urdf::Mesh&>(*v->geometry));
    }
    const int li = static_cast<int>(model.links.size());
    model.links.push_back(rl);
    if (parent_joint >= 0) model.joints[parent_joint].child_link = li;
    // Children pushed in reverse so that they pop in the URDF's order.
    for (auto cj = link->child_joints.rbegin(); cj != link->child_joints.rend(); ++cj) {
      const urdf::Joint& j = **cj;
      RobotJoint rj;
      rj.name = j.name;
      rj.parent_link = li;
      rj.X_PJ = ToPose(j.parent_to_joint_origin_transform);
      rj.axis = Vec3(j.axis.x, j.axis.y, j.axis.z);
      switch (j.type) {
        case urdf::Joint::REVOLUTE: rj.type = JointType::kRevolute; break;
        case urdf::Joint::CONTINUOUS: rj.type = JointType::kContinuous; break;
        case urdf::Joint::PRISMATIC: rj.type = JointType::kPrismatic; break;
        case urdf::Joint::FIXED: rj.type = JointType::kFixed; break;
        default:
          Fail(path, "joint '" + j.name + "': unsupported type (floating and planar are not)");
      }
      if (rj.type != JointType::kFixed) {
        if (!(rj.axis.allFinite() && rj.axis.norm() > 1e-9)) {
          std::ostringstream os;
          os << "joint '" << j.name << "': invalid axis (" << rj.axis.transpose() << ")";
          Fail(path, os.str());
        }
        rj.axis.normalize();
      }
      if (rj.type == JointType::kRevolute || rj.type == JointType::kPrismatic) {
        if (!j.limits) Fail(path, "joint '" + j.name + "': no <limit>");
        rj.lower = j.limits->lower;
        rj.upper = j.limits->upper;
        rj.max_velocity = j.limits->velocity;
        if (!(std::isfinite(rj.lower) && std::isfinite(rj.upper) && rj.lower <= rj.upper)) {
          std::ostringstream os;
          os << "joint '" << j.name << "': invalid limits [" << rj.lower << ", " << rj.upper << "]";
          Fail(path, os.str());
        }
      } else if (rj.type == JointType::kContinuous) {
        rj.lower = -INFINITY;
        rj.upper = INFINITY;
        if (j.limits) rj.max_velocity = j.limits->velocity;
      }
      model.joints.push_back(rj);
      const urdf::LinkConstSharedPtr child = urdf->getLink(j.child_link_name);
      if (!child) Fail(path, "joint '" + j.name + "': child link '" + j.child_link_name + "' missing");
      stack.push_back({child, static_cast<int>(model.joints.size()) - 1});
    }
  }
  // Degrees of freedom numbered in link (topological) order.
  for (const RobotLink& l : model.links) {
    if (l.parent_joint < 0) continue;
    RobotJoint& j = model.joints[l.parent_joint];
    if (j.type != JointType::kFixed) {
      j.dof = model.num_dofs();
      model.dof_joints.push_back(l.parent_joint);
    }
  }
  return model;
}

}  // namespace cablepath
