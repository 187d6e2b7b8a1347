#include "view/gltf.h"

#include <tiny_gltf.h>

#include "optimize/files.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "optimize/pipeline.h"

namespace cablepath {

void GlbOptions::Validate() const {
  if (cylinder_sides < 3)
    throw std::invalid_argument("view: cylinder_sides = " + std::to_string(cylinder_sides) + " (at least 3)");
  if (link_cylinder_sides < 3)
    throw std::invalid_argument("view: link_cylinder_sides = " + std::to_string(link_cylinder_sides) + " (at least 3)");
}

Vec3 SceneUp(const Vec3& gravity) {
  const double g = gravity.norm();
  if (!(std::isfinite(g) && g > 0)) return Vec3::UnitZ();
  return -gravity / g;
}

Quat RootRotation(const Vec3& up) {
  const Vec3 u = up.normalized();
  // The exact quarter turns for the axis-aligned cases (Z-up: -90 deg about x; Y-up: none), so
  // that the usual cells carry round numbers; the shortest turn otherwise.
  if (u == Vec3::UnitY()) return Quat::Identity();
  if (u == Vec3::UnitZ()) return Quat(std::sqrt(0.5), -std::sqrt(0.5), 0.0, 0.0);
  if (u == -Vec3::UnitZ()) return Quat(std::sqrt(0.5), std::sqrt(0.5), 0.0, 0.0);
  if (u.dot(Vec3::UnitY()) < -1.0 + 1e-12) return Quat(0.0, 1.0, 0.0, 0.0);  // -Y up: half a turn about x
  return Quat::FromTwoVectors(u, Vec3::UnitY());
}

std::vector<MotionPose> MotionPoses(const MotionSpec& spec, const Motion& motion) {
  std::vector<double> arrivals;
  bool still = false;
  for (size_t k = 1; k < motion.q.size(); ++k) {
    const bool same = (motion.q[k] - motion.q[k - 1]).cwiseAbs().maxCoeff() == 0.0;
    if (same && !still) arrivals.push_back(static_cast<double>(k - 1) * motion.dt);
    still = same;
  }
  // The last pose may be reached at the motion's end with no dwell after it.
  if (arrivals.size() + 1 == spec.poses.size() && !still) arrivals.push_back(motion.duration());
  std::vector<MotionPose> out;
  const bool named = arrivals.size() == spec.poses.size();
  for (size_t i = 0; i < arrivals.size(); ++i)
    out.push_back(
        {named && !spec.poses[i].name.empty() ? spec.poses[i].name : "pose " + std::to_string(i + 1), arrivals[i]});
  return out;
}

std::vector<ViewGlb> BuildViewGlbs(const Scenario& sc, const std::vector<ViewJob>& jobs, int threads) {
  std::vector<ViewGlb> out(jobs.size());
  ForEachParallel(static_cast<int>(jobs.size()), threads, [&](int i) {
    const ViewJob& job = jobs[i];
    try {
      out[i].bytes = BuildGlb(sc, *job.spec, *job.motion, RecordCable(sc, *job.motion, job.choice));
    } catch (...) {
      out[i].error = std::current_exception();
    }
  });
  return out;
}

void WriteBinaryFile(const std::string& path, const std::vector<unsigned char>& bytes) {
  WriteFileAtomically(path, std::string(bytes.begin(), bytes.end()));
}

namespace {

using tinygltf::Value;

// Colours (linear RGB) of the cable by curvature radius r against Curvature_th (docs/VIEW.md).
struct Bin {
  const char* name;
  double below;  // upper bound as a multiple of Curvature_th
  double rgb[3];
};
constexpr Bin kBins[] = {{"cable r < th", 1.0, {0.90, 0.08, 0.06}},
                         {"cable r < 1.5 th", 1.5, {0.95, 0.45, 0.05}},
                         {"cable r < 3 th", 3.0, {0.90, 0.80, 0.10}},
                         {"cable r >= 3 th", INFINITY, {0.10, 0.55, 0.45}}};
constexpr int kNumBins = 4;

int BinOf(double r, double th) {
  for (int b = 0; b < kNumBins; ++b)
    if (r < kBins[b].below * th) return b;
  return kNumBins - 1;
}

struct Geometry {
  std::vector<float> pos, nrm;  // xyz per vertex
  std::vector<uint32_t> idx;    // empty: not indexed
};

void Push(Geometry& g, const Vec3& p, const Vec3& n) {
  for (int i = 0; i < 3; ++i) g.pos.push_back(static_cast<float>(p[i]));
  for (int i = 0; i < 3; ++i) g.nrm.push_back(static_cast<float>(n[i]));
}

Geometry Box(const Vec3& size) {
  Geometry g;
  const Vec3 h = 0.5 * size;
  for (int axis = 0; axis < 3; ++axis)
    for (int sign = -1; sign <= 1; sign += 2) {
      Vec3 n = Vec3::Zero();
      n[axis] = sign;
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      const uint32_t base = static_cast<uint32_t>(g.pos.size() / 3);
      for (int c = 0; c < 4; ++c) {
        Vec3 p = Vec3::Zero();
        p[axis] = sign * h[axis];
        p[u] = ((c == 1 || c == 2) ? 1 : -1) * h[u];
        p[v] = (c >= 2 ? 1 : -1) * h[v];
        Push(g, p, n);
      }
      // Counter-clockwise seen from outside.
      if (sign > 0)
        g.idx.insert(g.idx.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
      else
        g.idx.insert(g.idx.end(), {base, base + 2, base + 1, base, base + 3, base + 2});
    }
  return g;
}

// A cylinder of `radius` and `length` centred on the origin along `axis` (0 = x, 2 = z).
Geometry Cylinder(double radius, double length, int sides, int axis) {
  Geometry g;
  const int a = axis, u = (axis + 1) % 3, v = (axis + 2) % 3;
  auto vec = [&](double along, double cu, double cv) {
    Vec3 p;
    p[a] = along;
    p[u] = cu;
    p[v] = cv;
    return p;
  };
  const double h = 0.5 * length;
  for (int i = 0; i <= sides; ++i) {  // side: a seam with duplicated vertices
    const double th = 2 * M_PI * (i % sides) / sides;
    const Vec3 n = vec(0, std::cos(th), std::sin(th));
    Push(g, vec(-h, radius * std::cos(th), radius * std::sin(th)), n);
    Push(g, vec(h, radius * std::cos(th), radius * std::sin(th)), n);
  }
  for (uint32_t i = 0; i < static_cast<uint32_t>(sides); ++i) {
    const uint32_t b = 2 * i;
    g.idx.insert(g.idx.end(), {b, b + 2, b + 1, b + 1, b + 2, b + 3});
  }
  for (int end = -1; end <= 1; end += 2) {  // caps
    const uint32_t centre = static_cast<uint32_t>(g.pos.size() / 3);
    const Vec3 n = vec(end, 0, 0);
    Push(g, vec(end * h, 0, 0), n);
    for (int i = 0; i < sides; ++i) {
      const double th = 2 * M_PI * i / sides;
      Push(g, vec(end * h, radius * std::cos(th), radius * std::sin(th)), n);
    }
    for (uint32_t i = 0; i < static_cast<uint32_t>(sides); ++i) {
      const uint32_t p0 = centre + 1 + i, p1 = centre + 1 + (i + 1) % sides;
      if (end > 0)
        g.idx.insert(g.idx.end(), {centre, p0, p1});
      else
        g.idx.insert(g.idx.end(), {centre, p1, p0});
    }
  }
  return g;
}

Geometry Sphere(double radius, int slices, int stacks) {
  Geometry g;
  for (int i = 0; i <= stacks; ++i) {
    const double phi = M_PI * i / stacks;
    for (int j = 0; j <= slices; ++j) {
      const double th = 2 * M_PI * (j % slices) / slices;
      const Vec3 n(std::sin(phi) * std::cos(th), std::sin(phi) * std::sin(th), std::cos(phi));
      Push(g, radius * n, n);
    }
  }
  for (int i = 0; i < stacks; ++i)
    for (int j = 0; j < slices; ++j) {
      const uint32_t a = i * (slices + 1) + j, b = a + slices + 1;
      g.idx.insert(g.idx.end(), {a, b, a + 1, a + 1, b, b + 1});
    }
  return g;
}

// Flat-shaded triangles (one normal per face), not indexed.
Geometry FromMesh(const TriangleMesh& m) {
  Geometry g;
  for (const Eigen::Vector3i& t : m.triangles) {
    const Vec3 &a = m.vertices[t[0]], &b = m.vertices[t[1]], &c = m.vertices[t[2]];
    Vec3 n = (b - a).cross(c - a);
    n = n.norm() > 0 ? Vec3(n.normalized()) : Vec3::UnitZ();
    Push(g, a, n);
    Push(g, b, n);
    Push(g, c, n);
  }
  return g;
}

class Builder {
 public:
  tinygltf::Model model;

  Builder() {
    model.asset.version = "2.0";
    model.asset.generator = "cablepath";
    model.buffers.emplace_back();
  }

  // Appends raw bytes as a buffer view (4-byte aligned); returns its index.
  int View(const void* data, size_t bytes, int target) {
    std::vector<unsigned char>& buf = model.buffers[0].data;
    while (buf.size() % 4) buf.push_back(0);
    tinygltf::BufferView v;
    v.buffer = 0;
    v.byteOffset = buf.size();
    v.byteLength = bytes;
    if (target) v.target = target;
    const auto* p = static_cast<const unsigned char*>(data);
    buf.insert(buf.end(), p, p + bytes);
    model.bufferViews.push_back(v);
    return static_cast<int>(model.bufferViews.size()) - 1;
  }

  // A float accessor of `comps` components per element (1, 3 or 4) with min and max.
  int Floats(const std::vector<float>& data, int comps, int target, bool bounds) {
    tinygltf::Accessor a;
    a.bufferView = View(data.data(), data.size() * sizeof(float), target);
    a.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
    a.count = data.size() / comps;
    a.type = comps == 1 ? TINYGLTF_TYPE_SCALAR : comps == 3 ? TINYGLTF_TYPE_VEC3 : TINYGLTF_TYPE_VEC4;
    if (bounds) {
      a.minValues.assign(comps, std::numeric_limits<double>::infinity());
      a.maxValues.assign(comps, -std::numeric_limits<double>::infinity());
      for (size_t i = 0; i < data.size(); ++i) {
        a.minValues[i % comps] = std::min<double>(a.minValues[i % comps], data[i]);
        a.maxValues[i % comps] = std::max<double>(a.maxValues[i % comps], data[i]);
      }
    }
    model.accessors.push_back(a);
    return static_cast<int>(model.accessors.size()) - 1;
  }

  int Indices(const std::vector<uint32_t>& idx, size_t num_vertices) {
    tinygltf::Accessor a;
    if (num_vertices <= 65535) {
      std::vector<uint16_t> s(idx.begin(), idx.end());
      a.bufferView = View(s.data(), s.size() * 2, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
      a.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT;
    } else {
      a.bufferView = View(idx.data(), idx.size() * 4, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
      a.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
    }
    a.count = idx.size();
    a.type = TINYGLTF_TYPE_SCALAR;
    model.accessors.push_back(a);
    return static_cast<int>(model.accessors.size()) - 1;
  }

  int Material(const std::string& name, const double rgb[3], double metallic = 0.0, double roughness = 0.7) {
    tinygltf::Material m;
    m.name = name;
    m.pbrMetallicRoughness.baseColorFactor = {rgb[0], rgb[1], rgb[2], 1.0};
    m.pbrMetallicRoughness.metallicFactor = metallic;
    m.pbrMetallicRoughness.roughnessFactor = roughness;
    model.materials.push_back(m);
    return static_cast<int>(model.materials.size()) - 1;
  }

  // A mesh of one primitive per material, all on the same geometry.
  int Mesh(const std::string& name, const Geometry& g, const std::vector<int>& materials) {
    const size_t nv = g.pos.size() / 3;
    const int pos = Floats(g.pos, 3, TINYGLTF_TARGET_ARRAY_BUFFER, true);
    const int nrm = Floats(g.nrm, 3, TINYGLTF_TARGET_ARRAY_BUFFER, false);
    const int idx = g.idx.empty() ? -1 : Indices(g.idx, nv);
    int first = -1;
    for (int mat : materials) {
      tinygltf::Mesh m;
      m.name = materials.size() > 1 ? name + ":" + model.materials[mat].name : name;
      tinygltf::Primitive p;
      p.attributes["POSITION"] = pos;
      p.attributes["NORMAL"] = nrm;
      p.indices = idx;
      p.material = mat;
      p.mode = TINYGLTF_MODE_TRIANGLES;
      m.primitives.push_back(p);
      model.meshes.push_back(m);
      if (first < 0) first = static_cast<int>(model.meshes.size()) - 1;
    }
    return first;  // the meshes of `materials` follow in order
  }

  int Node(const std::string& name, int mesh = -1) {
    tinygltf::Node n;
    n.name = name;
    n.mesh = mesh;
    model.nodes.push_back(n);
    return static_cast<int>(model.nodes.size()) - 1;
  }

  void SetPose(int node, const Pose& X) {
    tinygltf::Node& n = model.nodes[node];
    if (X.p != Vec3::Zero()) n.translation = {X.p.x(), X.p.y(), X.p.z()};
    const Quat q = X.q.normalized();
    if (!q.isApprox(Quat::Identity(), 0.0)) n.rotation = {q.x(), q.y(), q.z(), q.w()};
  }

  void Child(int parent, int child) { model.nodes[parent].children.push_back(child); }
};

Value Num(double v) { return Value(std::isfinite(v) ? v : (v > 0 ? 1e300 : -1e300)); }
Value Int(long long v) { return Value(static_cast<int>(v)); }
Value Str(const std::string& s) { return Value(s); }
Value Arr(const std::vector<double>& v, double scale) {
  Value::Array a;
  for (double x : v) a.push_back(Num(x * scale));
  return Value(std::move(a));
}
// Whole numbers of `unit` (compact in JSON); infinite or huge values capped at `cap`.
Value Quantised(const std::vector<double>& v, double unit, long long cap) {
  Value::Array a;
  for (double x : v) {
    const double q = std::isfinite(x) ? std::round(x / unit) : (x > 0 ? cap : -cap);
    a.push_back(Int(static_cast<long long>(std::clamp<double>(q, -cap, cap))));
  }
  return Value(std::move(a));
}
Value ExtremeValue(const Extreme& e, double scale) {
  Value::Object o;
  o["value"] = Num(e.value * scale);
  o["time_s"] = Num(e.time);
  o["index"] = Int(e.index);
  return Value(std::move(o));
}

}  // namespace

std::vector<unsigned char> BuildGlb(const Scenario& sc, const MotionSpec& spec, const Motion& motion,
                                    const Recording& rec, const GlbOptions& options) {
  options.Validate();
  const RobotModel& robot = *sc.robot;
  Builder b;
  const double th = sc.thresholds.curvature;

  const double link_rgb[3] = {0.80, 0.42, 0.12}, fixture_rgb[3] = {0.55, 0.57, 0.60}, guide_rgb[3] = {0.15, 0.35, 0.90},
               stretch_rgb[3] = {0.85, 0.10, 0.85}, bend_rgb[3] = {0.95, 0.05, 0.05}, contact_rgb[3] = {1.0, 0.95, 0.0};
  const int m_link = b.Material("link", link_rgb, 0.1, 0.6);
  const int m_fixture = b.Material("fixture", fixture_rgb, 0.0, 0.9);
  const int m_guide = b.Material("guide", guide_rgb, 0.2, 0.5);
  std::vector<int> m_bins;
  for (const Bin& bin : kBins) m_bins.push_back(b.Material(bin.name, bin.rgb, 0.0, 0.5));

  // Root: the scenario's up (against its gravity) turned to glTF's +Y.
  const int root = b.Node("cell");
  const Quat to_gltf = RootRotation(SceneUp(sc.run.gravity));
  if (!to_gltf.isApprox(Quat::Identity(), 0.0))
    b.model.nodes[root].rotation = {to_gltf.x(), to_gltf.y(), to_gltf.z(), to_gltf.w()};

  auto geometry_node = [&](const std::string& name, GeometryType type, const Vec3& size,
                           const std::shared_ptr<const TriangleMesh>& mesh, int material) {
    Geometry g;
    switch (type) {
      case GeometryType::kBox:
        g = Box(size);
        break;
      case GeometryType::kCylinder:
        g = Cylinder(size.x(), size.y(), options.link_cylinder_sides, 2);
        break;
      case GeometryType::kSphere:
        g = Sphere(size.x(), 24, 12);
        break;
      case GeometryType::kMesh:
        g = FromMesh(*mesh);
        break;
    }
    return b.Node(name, b.Mesh(name, g, {material}));
  };

  // Links: one node each, animated in the world frame; their geometry and guides as children.
  std::vector<int> link_node(robot.links.size());
  for (size_t l = 0; l < robot.links.size(); ++l) {
    const RobotLink& link = robot.links[l];
    link_node[l] = b.Node("link:" + link.name);
    b.Child(root, link_node[l]);
    for (size_t c = 0; c < link.collisions.size(); ++c) {
      const CollisionGeometry& cg = link.collisions[c];
      const int n = geometry_node("link:" + link.name + "#" + std::to_string(c), cg.type, cg.size, cg.mesh, m_link);
      b.SetPose(n, cg.X_LG);
      b.Child(link_node[l], n);
    }
  }
  for (const Fixture& f : sc.fixtures) {
    const int n = geometry_node("fixture:" + f.name, f.type, f.size, f.mesh, m_fixture);
    b.SetPose(n, f.X_WF);
    b.Child(root, n);
  }
  // Guides: a plate across the cable's direction (its x-axis) at the clamp face.
  const double d = sc.cable.diameter;
  const int guide_mesh = b.Mesh("guide", Box(Vec3(0.4 * d, 3 * d, 3 * d)), {m_guide});
  for (const GuideFrame& g : rec.guides) {
    const int n = b.Node("guide:" + g.name, guide_mesh);
    b.SetPose(n, g.X_LG);
    b.Child(link_node[g.link], n);
  }

  // The cable: one node per sub-segment, a cylinder of one pitch along its x-axis, coloured by
  // the smallest curvature radius it has over the motion.
  const int cable_root = b.Node("cable");
  b.Child(root, cable_root);
  const int num_sub = static_cast<int>(rec.segment_of.size());
  const int sub_mesh = b.Mesh("sub-segment", Cylinder(0.5 * d, sc.cable.pitch, options.cylinder_sides, 0), m_bins);
  std::vector<int> sub_node(num_sub);
  std::vector<int> first_of_segment(rec.choice.sub_segments.size(), 0);
  for (size_t n = 1; n < first_of_segment.size(); ++n)
    first_of_segment[n] = first_of_segment[n - 1] + rec.choice.sub_segments[n - 1];
  for (int k = 0; k < num_sub; ++k) {
    double r_min = INFINITY;
    for (const CableSample& s : rec.samples) r_min = std::min(r_min, s.curvature[k]);
    const int seg = rec.segment_of[k];
    const std::string name = "cable:" + sc.segments[rec.choice.segments[seg]].name + ":" +
                             std::to_string(k - first_of_segment[seg]);
    sub_node[k] = b.Node(name, sub_mesh + BinOf(r_min, th));
    if (!rec.samples.empty()) b.SetPose(sub_node[k], rec.samples.front().X_WS[k]);
    b.Child(cable_root, sub_node[k]);
  }

  // Animation: the links and the cable's sub-segments.
  tinygltf::Animation anim;
  anim.name = "motion " + motion.name;
  auto channel = [&](int node, const char* path, int input, const std::vector<float>& out, int comps,
                     const char* interp = "LINEAR") {
    tinygltf::AnimationSampler s;
    s.input = input;
    s.output = b.Floats(out, comps, 0, false);
    s.interpolation = interp;
    anim.samplers.push_back(s);
    tinygltf::AnimationChannel c;
    c.sampler = static_cast<int>(anim.samplers.size()) - 1;
    c.target_node = node;
    c.target_path = path;
    anim.channels.push_back(c);
  };
  auto put = [](std::vector<float>& t, std::vector<float>& r, const Pose& X) {
    const Quat q = X.q.normalized();
    t.insert(t.end(), {static_cast<float>(X.p.x()), static_cast<float>(X.p.y()), static_cast<float>(X.p.z())});
    r.insert(r.end(), {static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z()),
                       static_cast<float>(q.w())});
  };
  // The links: at the rate's grid (whether or not the cable ran) and at the cable's samples.
  std::vector<long long> link_steps;
  const long long last = static_cast<long long>(motion.q.size()) - 1;
  for (long long s = 0;; ++s) {
    const long long k = std::llround(static_cast<double>(s) / rec.sample_rate / motion.dt);
    if (k > last) break;
    link_steps.push_back(k);
  }
  link_steps.push_back(last);
  for (const CableSample& s : rec.samples) link_steps.push_back(s.step);
  std::sort(link_steps.begin(), link_steps.end());
  link_steps.erase(std::unique(link_steps.begin(), link_steps.end()), link_steps.end());
  {
    std::vector<float> times;
    std::vector<std::vector<float>> lt(robot.links.size()), lr(robot.links.size());
    for (long long k : link_steps) {
      times.push_back(static_cast<float>(static_cast<double>(k) * motion.dt));
      const std::vector<Pose> X = robot.ForwardKinematics(motion.q[k]);
      for (size_t l = 0; l < X.size(); ++l) put(lt[l], lr[l], X[l]);
    }
    const int input = b.Floats(times, 1, 0, true);
    for (size_t l = 0; l < robot.links.size(); ++l) {
      channel(link_node[l], "translation", input, lt[l], 3);
      channel(link_node[l], "rotation", input, lr[l], 4);
    }
    const std::vector<Pose> X0 = robot.ForwardKinematics(motion.q[0]);
    for (size_t l = 0; l < X0.size(); ++l) b.SetPose(link_node[l], X0[l]);
  }
  if (!rec.samples.empty()) {
    std::vector<float> times;
    for (const CableSample& s : rec.samples) times.push_back(static_cast<float>(s.time));
    const int input = b.Floats(times, 1, 0, true);
    for (int k = 0; k < num_sub; ++k) {
      std::vector<float> t, r;
      for (const CableSample& s : rec.samples) put(t, r, s.X_WS[k]);
      channel(sub_node[k], "translation", input, t, 3);
      channel(sub_node[k], "rotation", input, r, 4);
    }
  }

  // Markers of the extremes: shown (scale 1) for 0.2 s around the step, at the sub-segment the
  // record names (for a joint: the sub-segment on its cable side).
  auto sub_of_joint = [&](int j) {
    // Bodies: guide 0, the first segment's sub-segments, guide 1, ... Joint j joins bodies j and j+1.
    for (int k = 0; k < num_sub; ++k) {
      const int body = k + 1 + rec.segment_of[k];
      if (body == j || body == j + 1) return k;
    }
    return -1;
  };
  struct ExtremeMarker {
    const char* name;
    const Extreme* e;
    int sub;
    const double* rgb;
  };
  const RunRecord& rr = rec.record;
  std::vector<ExtremeMarker> markers = {{"marker:worst_stretch", &rr.max_stretch, sub_of_joint(rr.max_stretch.index),
                                         stretch_rgb},
                                        {"marker:tightest_bend", &rr.min_curvature,
                                         sub_of_joint(rr.min_curvature.index), bend_rgb}};
  if (rr.max_impulse.value > 0)
    markers.push_back({"marker:max_contact", &rr.max_impulse, rr.max_impulse.index, contact_rgb});
  for (const ExtremeMarker& m : markers) {
    if (m.sub < 0 || m.e->time < 0) continue;
    const CableSample* at = nullptr;
    for (const CableSample& s : rec.samples)
      if (std::abs(s.time - m.e->time) < 0.5 * motion.dt) at = &s;
    if (!at) continue;
    const int mat = b.Material(m.name, m.rgb, 0.0, 0.4);
    const int node = b.Node(m.name, b.Mesh(m.name, Sphere(1.6 * d, 16, 8), {mat}));
    b.SetPose(node, Pose{at->X_WS[m.sub].p, Quat::Identity()});
    b.model.nodes[node].scale = {0.0, 0.0, 0.0};
    b.Child(root, node);
    const double t0 = std::max(0.0, m.e->time - 0.1), t1 = m.e->time + 0.1;
    std::vector<float> times{0.0f}, scales{0, 0, 0};
    if (t0 > 0) {
      times.push_back(static_cast<float>(t0));
      scales.insert(scales.end(), {1, 1, 1});
    } else {
      scales = {1, 1, 1};
    }
    times.push_back(static_cast<float>(t1));
    scales.insert(scales.end(), {0, 0, 0});
    channel(node, "scale", b.Floats(times, 1, 0, true), scales, 3, "STEP");
  }
  b.model.animations.push_back(std::move(anim));

  // What a viewer needs besides geometry.
  Value::Object meta;
  meta["format"] = Int(1);
  meta["scenario"] = Str(sc.file);
  meta["motion"] = Str(motion.name);
  meta["duration_s"] = Num(motion.duration());
  meta["dt_s"] = Num(motion.dt);
  {
    const Vec3 up = SceneUp(sc.run.gravity);
    meta["up"] = Arr({up.x(), up.y(), up.z()}, 1.0);  // in the robot's world frame; glTF's +Y
  }
  meta["cable"] = Str(rec.choice.label);
  meta["cable_detail"] = Str(rec.choice.detail);
  {
    Value::Array segs;
    for (size_t n = 0; n < rec.choice.segments.size(); ++n) {
      Value::Object o;
      o["name"] = Str(sc.segments[rec.choice.segments[n]].name);
      o["sub_segments"] = Int(rec.choice.sub_segments[n]);
      o["length_mm"] = Num(rec.choice.sub_segments[n] * sc.cable.pitch * 1e3);
      o["first_node"] = Int(sub_node[first_of_segment[n]]);
      segs.push_back(Value(std::move(o)));
    }
    meta["segments"] = Value(std::move(segs));
    Value::Array guides;
    for (size_t g = 0; g < rec.choice.guides.size(); ++g) {
      const GuideSpec& gs = sc.guides[rec.choice.guides[g]];
      const GuideConfig& cfg = rec.choice.configs[g] < 0 ? sc.simulate.guides[rec.choice.guides[g]]
                                                         : gs.candidates[rec.choice.configs[g]];
      Value::Object o;
      o["name"] = Str(gs.name);
      o["link"] = Str(gs.link);
      o["candidate"] = Int(rec.choice.configs[g]);
      o["xyz_mm"] = Arr({cfg.xyz.x(), cfg.xyz.y(), cfg.xyz.z()}, 1e3);
      o["rpy_deg"] = Arr({cfg.rpy.x(), cfg.rpy.y(), cfg.rpy.z()}, 180.0 / M_PI);
      guides.push_back(Value(std::move(o)));
    }
    meta["guides"] = Value(std::move(guides));
  }
  {
    Value::Object t;
    t["impulse_ns"] = Num(sc.thresholds.impulse);
    t["stretch_percent"] = Num(sc.thresholds.stretch * 100);
    t["curvature_mm"] = Num(sc.thresholds.curvature * 1e3);
    meta["thresholds"] = Value(std::move(t));
  }
  {
    Value::Object r;
    r["status"] = Str(RunStatusName(rr.status));
    r["message"] = Str(rr.message);
    r["steps"] = Int(rr.steps);
    r["max_impulse_ns"] = ExtremeValue(rr.max_impulse, 1.0);
    r["max_stretch_percent"] = ExtremeValue(rr.max_stretch, 100.0);
    r["min_curvature_mm"] = ExtremeValue(rr.min_curvature, 1e3);
    std::string violated;
    r["conditions_met"] = Value(MeetsConditions(rr, sc.thresholds, &violated));
    r["violated"] = Str(violated);
    meta["record"] = Value(std::move(r));
  }
  {
    Value::Array poses;
    for (const MotionPose& p : MotionPoses(spec, motion)) {
      Value::Object o;
      o["name"] = Str(p.name);
      o["time_s"] = Num(p.time);
      poses.push_back(Value(std::move(o)));
    }
    meta["poses"] = Value(std::move(poses));
  }
  {
    // Per sample: time, then per sub-segment curvature radius (0.1 mm, capped at 10 m), stretch
    // (ppm of the rest length above 1) and contact impulse (micro N s).
    Value::Object s;
    std::vector<double> times;
    Value::Array curv, stretch, impulse;
    for (const CableSample& c : rec.samples) {
      times.push_back(c.time);
      curv.push_back(Quantised(c.curvature, 1e-4, 100000));
      std::vector<double> st;
      for (double x : c.stretch) st.push_back(x - 1.0);
      stretch.push_back(Quantised(st, 1e-6, 1000000000));
      impulse.push_back(Quantised(c.impulse, 1e-6, 1000000000));
    }
    s["time_s"] = Arr(times, 1.0);
    s["curvature_0.1mm"] = Value(std::move(curv));
    s["stretch_ppm"] = Value(std::move(stretch));
    s["impulse_uNs"] = Value(std::move(impulse));
    meta["samples"] = Value(std::move(s));
    Value::Object tr;
    tr["window_s"] = Num(rec.trace.window);
    tr["time_s"] = Arr(rec.trace.time, 1.0);
    tr["max_impulse_ns"] = Arr(rec.trace.max_impulse, 1.0);
    tr["max_stretch_percent"] = Arr(rec.trace.max_stretch, 100.0);
    tr["min_curvature_mm"] = Arr(rec.trace.min_curvature, 1e3);
    meta["trace"] = Value(std::move(tr));
  }
  tinygltf::Scene scene;
  scene.name = "cablepath " + motion.name + " " + rec.choice.label;
  scene.nodes.push_back(root);
  Value::Object extras;
  extras["cablepath"] = Value(std::move(meta));
  scene.extras = Value(std::move(extras));
  b.model.scenes.push_back(std::move(scene));
  b.model.defaultScene = 0;
  b.model.buffers[0].name = "cablepath";
  while (b.model.buffers[0].data.size() % 4) b.model.buffers[0].data.push_back(0);

  std::ostringstream os;
  tinygltf::TinyGLTF writer;
  if (!writer.WriteGltfSceneToStream(&b.model, os, false, true))
    throw std::runtime_error("view: the glTF writer failed for motion '" + motion.name + "'");
  const std::string bytes = os.str();
  return std::vector<unsigned char>(bytes.begin(), bytes.end());
}

}  // namespace cablepath
