#include "robot/urdf_loader.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <cstring>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include <tinyxml.h>
#include <urdf_parser/urdf_parser.h>

#include "robot/parse.h"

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

// Elements nested deeper than this are refused before any XML parser sees the file (a URDF is
// four levels deep; the parsers recurse once per level and a deep file exhausts the stack).
constexpr int kMaxXmlDepth = 32;

// The nesting depth of the XML text, scanning tags only (comments, CDATA, declarations and
// quoted attribute values skipped). Fails at the first element deeper than kMaxXmlDepth.
void CheckXmlDepth(const std::string& file, const std::string& xml) {
  int depth = 0, line = 1;
  const size_t n = xml.size();
  auto skip_to = [&](size_t i, const char* end) {
    const size_t e = xml.find(end, i);
    const size_t stop = e == std::string::npos ? n : e + std::strlen(end);
    for (size_t k = i; k < stop; ++k) line += xml[k] == '\n';
    return stop;
  };
  for (size_t i = 0; i < n;) {
    if (xml[i] != '<') {
      line += xml[i] == '\n';
      ++i;
      continue;
    }
    if (xml.compare(i, 4, "<!--") == 0) {
      i = skip_to(i, "-->");
      continue;
    }
    if (xml.compare(i, 9, "<![CDATA[") == 0) {
      i = skip_to(i, "]]>");
      continue;
    }
    if (xml.compare(i, 2, "<?") == 0 || xml.compare(i, 2, "<!") == 0) {
      i = skip_to(i, ">");
      continue;
    }
    const bool closing = i + 1 < n && xml[i + 1] == '/';
    // To the tag's end, past quoted attribute values.
    size_t k = i + 1;
    char quote = 0;
    for (; k < n; ++k) {
      const char c = xml[k];
      line += c == '\n';
      if (quote) {
        if (c == quote) quote = 0;
      } else if (c == '"' || c == '\'') {
        quote = c;
      } else if (c == '>') {
        break;
      }
    }
    const bool self_closing = k < n && k > i && xml[k - 1] == '/';
    if (closing) {
      --depth;
    } else if (!self_closing && ++depth > kMaxXmlDepth) {
      Fail(file, "elements nested more than " + std::to_string(kMaxXmlDepth) + " deep (line " + std::to_string(line) +
                     "); a URDF needs four levels");
    }
    i = k + 1;
  }
}

// A geometry element's problem that makes urdfdom drop it, or "".
std::string GeometryProblem(const TiXmlElement* geometry) {
  const TiXmlElement* shape = geometry ? geometry->FirstChildElement() : nullptr;
  if (!shape) return "no shape inside <geometry>";
  const std::string type = shape->Value();
  auto numbers = [&](const char* attr, int count, bool positive, bool nonzero) -> std::string {
    const char* v = shape->Attribute(attr);
    if (!v) return "<" + type + "> has no " + attr;
    std::istringstream in(v);
    std::string cell;
    int got = 0;
    while (in >> cell) {
      double x = 0;
      if (!ParseWholeDouble(cell, &x) || !std::isfinite(x) || (positive && !(x > 0)) || (nonzero && x == 0))
        return "<" + type + " " + attr + "=\"" + v + "\">: '" + cell + "' is not a finite" +
               (positive  ? " positive"
                : nonzero ? " non-zero"
                          : "") +
               " number";
      ++got;
    }
    if (got != count)
      return "<" + type + " " + attr + "=\"" + v + "\">: expected " + std::to_string(count) + " numbers";
    return "";
  };
  if (type == "box") return numbers("size", 3, true, false);
  if (type == "cylinder") {
    const std::string r = numbers("radius", 1, true, false);
    return r.empty() ? numbers("length", 1, true, false) : r;
  }
  if (type == "sphere") return numbers("radius", 1, true, false);
  if (type == "mesh") {
    if (!shape->Attribute("filename")) return "<mesh> has no filename";
    return shape->Attribute("scale") ? numbers("scale", 3, false, true) : "";
  }
  return "unknown shape <" + type + ">";
}

// urdfdom drops a <collision> it cannot parse with only a log line: each link's collisions are
// counted in the XML (TinyXML, the parser urdfdom uses) and compared with what urdfdom kept.
// Also every <link> must be reached from the root (a cycle that skips the root is not).
void CheckAgainstXml(const std::string& file, const std::string& xml, const urdf::ModelInterface& model,
                     size_t links_reached) {
  TiXmlDocument doc;
  doc.Parse(xml.c_str());
  if (doc.Error())
    Fail(file, std::string("malformed XML: ") + doc.ErrorDesc() + " (line " + std::to_string(doc.ErrorRow()) + ")");
  const TiXmlElement* robot = doc.FirstChildElement("robot");
  if (!robot) Fail(file, "not a URDF: no <robot> element");
  size_t links = 0;
  for (const TiXmlElement* l = robot->FirstChildElement("link"); l; l = l->NextSiblingElement("link")) {
    ++links;
    const char* name = l->Attribute("name");
    const urdf::LinkConstSharedPtr link = name ? model.getLink(name) : nullptr;
    if (!link) Fail(file, std::string("link '") + (name ? name : "") + "' was not read by urdfdom");
    size_t in_xml = 0, index = 0;
    for (const TiXmlElement* c = l->FirstChildElement("collision"); c; c = c->NextSiblingElement("collision")) {
      ++in_xml;
      const std::string why = GeometryProblem(c->FirstChildElement("geometry"));
      if (!why.empty())
        Fail(file, "link '" + std::string(name) + "' collision " + std::to_string(index) + " (line " +
                       std::to_string(c->Row()) + "): " + why);
      ++index;
    }
    size_t kept = 0;
    for (const auto& c : link->collision_array) kept += (c && c->geometry) ? 1 : 0;
    if (kept != in_xml)
      Fail(file, "link '" + std::string(name) + "': " + std::to_string(in_xml) +
                     " <collision> elements, urdfdom read " + std::to_string(kept) + " (see its message above)");
  }
  if (links != links_reached)
    Fail(file, std::to_string(links) + " links, " + std::to_string(links_reached) +
                   " of them reached from the root link '" + model.getRoot()->name +
                   "' (a joint cycle, or links joined to nothing)");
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
      throw std::runtime_error("mesh reference '" + ref + "' resolves to '" + fs::weakly_canonical(c).string() +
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
  CheckXmlDepth(path, xml);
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
  std::set<std::string> visited;
  while (!stack.empty()) {
    auto [link, parent_joint] = stack.back();
    stack.pop_back();
    if (!visited.insert(link->name).second) Fail(path, "link '" + link->name + "' is reached twice: a joint cycle");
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
        case urdf::Joint::REVOLUTE:
          rj.type = JointType::kRevolute;
          break;
        case urdf::Joint::CONTINUOUS:
          rj.type = JointType::kContinuous;
          break;
        case urdf::Joint::PRISMATIC:
          rj.type = JointType::kPrismatic;
          break;
        case urdf::Joint::FIXED:
          rj.type = JointType::kFixed;
          break;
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
  CheckAgainstXml(path, xml, *urdf, model.links.size());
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
