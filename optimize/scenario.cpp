#include "optimize/scenario.h"

#include <algorithm>
#include <cstdlib>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

#include "robot/kinematics.h"
#include "robot/parse.h"
#include "robot/urdf_loader.h"

namespace cablepath {
namespace fs = std::filesystem;

namespace {

constexpr double kDeg = M_PI / 180.0;

// A YAML node with its key path, for errors that name the file, the key and the value.
class Node {
 public:
  Node(YAML::Node n, std::string path, const std::string* file) : n_(n), path_(std::move(path)), file_(file) {}

  [[noreturn]] void Fail(const std::string& what) const {
    throw std::runtime_error("scenario '" + *file_ + "': key '" + path_ + "': " + what);
  }
  const std::string& path() const { return path_; }
  bool IsMap() const { return n_.IsMap(); }
  bool IsSequence() const { return n_.IsSequence(); }
  // Whether the key is given. A key given with no value (`key:` or `key: ~`) is refused rather
  // than read as absent: an emptied value would silently become the key's default.
  bool Has(const std::string& key) const {
    if (!n_.IsMap() || !n_[key].IsDefined()) return false;
    if (n_[key].IsNull()) Child(key).Fail("no value given (empty or null); remove the key for its default");
    return true;
  }

  // Fails on any key not in `allowed`.
  void Keys(const std::set<std::string>& allowed) const {
    if (!n_.IsMap()) Fail("expected a mapping");
    for (const auto& kv : n_) {
      const std::string k = kv.first.as<std::string>();
      if (!allowed.count(k)) {
        std::string list;
        for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
        Child(k).Fail("unknown key (allowed here: " + list + ")");
      }
    }
  }
  Node Child(const std::string& key) const {
    return Node(n_.IsMap() ? n_[key] : YAML::Node(), path_.empty() ? key : path_ + "." + key, file_);
  }
  Node Required(const std::string& key) const {
    if (n_.IsMap() && n_[key].IsDefined() && n_[key].IsNull()) Child(key).Fail("no value given (empty or null)");
    if (!Has(key)) Child(key).Fail("missing");
    return Child(key);
  }
  std::vector<Node> Items() const {
    if (!n_.IsSequence()) Fail("expected a list");
    std::vector<Node> out;
    for (size_t i = 0; i < n_.size(); ++i) out.emplace_back(n_[i], path_ + "[" + std::to_string(i) + "]", file_);
    return out;
  }
  double Number() const {
    if (!n_.IsScalar()) Fail("expected a number");
    const std::string s = n_.Scalar();
    // YAML 1.2 spells NaN and infinity .nan, .inf, -.inf (any case).
    std::string lower;
    for (char c : s) lower += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (lower == ".nan" || lower == ".inf" || lower == "+.inf" || lower == "-.inf")
      Fail("expected a finite number, got '" + s + "'");
    double v = 0;
    if (!ParseWholeDouble(s, &v)) {
      // std::stod refuses a number beyond the doubles' range (1e400) as it refuses a word.
      char* end = nullptr;
      const double big = std::strtod(s.c_str(), &end);
      if (!s.empty() && end == s.c_str() + s.size() && std::isinf(big))
        Fail("expected a finite number, got '" + s + "' (beyond the range of a double)");
      Fail("expected a number, got '" + s + "'");
    }
    if (!std::isfinite(v)) Fail("expected a finite number, got '" + s + "'");
    return v;
  }
  double Number(const std::string& key, double def) const { return Has(key) ? Child(key).Number() : def; }
  double Positive(const std::string& key, double def) const {
    const double v = Number(key, def);
    if (!(v > 0)) Child(key).Fail("must be > 0, got " + Str(v));
    return v;
  }
  double NonNegative(const std::string& key, double def) const {
    const double v = Number(key, def);
    if (!(v >= 0)) Child(key).Fail("must be >= 0, got " + Str(v));
    return v;
  }
  int Integer() const {
    const double v = Number();
    if (v != std::floor(v)) Fail("expected an integer, got " + n_.Scalar());
    if (std::abs(v) > 1e9) Fail("expected an integer of at most 10^9 in size, got " + n_.Scalar());
    return static_cast<int>(v);
  }
  int Integer(const std::string& key, int def) const { return Has(key) ? Child(key).Integer() : def; }
  bool Bool(const std::string& key, bool def) const {
    if (!Has(key)) return def;
    const std::string s = n_[key].Scalar();
    if (s == "true") return true;
    if (s == "false") return false;
    Child(key).Fail("expected true or false, got '" + s + "'");
  }
  std::string String() const {
    if (!n_.IsScalar()) Fail("expected a string");
    return n_.Scalar();
  }
  std::string String(const std::string& key, const std::string& def) const {
    return Has(key) ? Child(key).String() : def;
  }
  // A name that the output files carry as a CSV cell (pvs.csv, programs.csv, the markers' CSV):
  // non-empty, without commas, double quotes or control characters (line breaks).
  std::string Name() const {
    const std::string s = String();
    bool ok = !s.empty();
    for (char c : s) ok = ok && c != ',' && c != '"' && static_cast<unsigned char>(c) >= 0x20 && c != 0x7f;
    if (!ok) Fail("must be non-empty and without commas, double quotes or control characters, got '" + s + "'");
    return s;
  }
  std::vector<double> Numbers(size_t expected = 0) const {
    std::vector<double> out;
    for (const Node& i : Items()) out.push_back(i.Number());
    if (expected && out.size() != expected)
      Fail("expected " + std::to_string(expected) + " numbers, got " + std::to_string(out.size()));
    return out;
  }
  Vec3 Vector3() const {
    const auto v = Numbers(3);
    return Vec3(v[0], v[1], v[2]);
  }
  Vec3 Vector3(const std::string& key, const Vec3& def) const { return Has(key) ? Child(key).Vector3() : def; }

  static std::string Str(double v) {
    std::ostringstream os;
    os << v;
    return os.str();
  }

 private:
  YAML::Node n_;
  std::string path_;
  const std::string* file_;
};

// yaml-cpp keeps both entries of a key given twice in one mapping and its lookups find the
// first: a duplicate would silently win or lose. Every mapping of the file is walked for them.
void CheckDuplicateKeys(const YAML::Node& n, const std::string& path, const std::string& file, int depth = 0) {
  if (depth > 64)
    throw std::runtime_error("scenario '" + file + "': key '" + path + "': nested more than 64 levels deep");
  if (n.IsMap()) {
    std::set<std::string> seen;
    for (const auto& kv : n) {
      const std::string k = kv.first.IsScalar() ? kv.first.Scalar() : "?";
      const std::string child = path.empty() ? k : path + "." + k;
      if (!seen.insert(k).second)
        throw std::runtime_error("scenario '" + file + "': key '" + child + "': given twice (line " +
                                 std::to_string(kv.first.Mark().line + 1) + ")");
      CheckDuplicateKeys(kv.second, child, file, depth + 1);
    }
  } else if (n.IsSequence()) {
    for (size_t i = 0; i < n.size(); ++i)
      CheckDuplicateKeys(n[i], path + "[" + std::to_string(i) + "]", file, depth + 1);
  }
}

std::string ResolveFile(const Node& n, const std::string& base_dir) {
  const std::string rel = n.String();
  const fs::path p = fs::path(rel).is_absolute() ? fs::path(rel) : fs::path(base_dir) / rel;
  if (fs::is_directory(p)) n.Fail("a folder, not a file: '" + p.string() + "'");
  if (!fs::is_regular_file(p)) n.Fail("file not found: '" + p.string() + "'");
  return p.string();
}

Eigen::VectorXd JointVector(const Node& n, int dofs) {
  const std::vector<double> v = n.Numbers(static_cast<size_t>(dofs));
  return Eigen::Map<const Eigen::VectorXd>(v.data(), dofs);
}

// A grid of guide configurations: every combination of the listed values (mm and degrees).
std::vector<GuideConfig> GuideCandidates(const Node& g) {
  std::vector<GuideConfig> out;
  if (g.Has("fixed")) {
    if (g.Has("candidates")) g.Fail("give either 'fixed' or 'candidates', not both");
    const Node f = g.Child("fixed");
    f.Keys({"xyz_mm", "rpy_deg"});
    out.push_back({f.Vector3("xyz_mm", Vec3::Zero()) * 1e-3, f.Vector3("rpy_deg", Vec3::Zero()) * kDeg});
    return out;
  }
  const Node c = g.Required("candidates");
  c.Keys({"x_mm", "y_mm", "z_mm", "roll_deg", "pitch_deg", "yaw_deg"});
  std::vector<std::vector<double>> axes;
  for (const char* k : {"x_mm", "y_mm", "z_mm", "roll_deg", "pitch_deg", "yaw_deg"}) {
    std::vector<double> v = c.Has(k) ? c.Child(k).Numbers() : std::vector<double>{0.0};
    if (v.empty()) c.Child(k).Fail("empty list");
    if (v.size() > static_cast<size_t>(ScenarioLimits::kMaxGuideCandidates))
      c.Child(k).Fail(std::to_string(v.size()) + " values, more than the limit " +
                      std::to_string(ScenarioLimits::kMaxGuideCandidates));
    // A value given twice would make every configuration with it a PV twice over.
    std::vector<double> sorted = v;
    std::sort(sorted.begin(), sorted.end());
    if (const auto twice = std::adjacent_find(sorted.begin(), sorted.end()); twice != sorted.end())
      c.Child(k).Fail(Node::Str(*twice) + " given twice");
    axes.push_back(v);
  }
  long long count = 1;
  for (const auto& a : axes) count *= static_cast<long long>(a.size());  // each at most the file's size
  if (count > ScenarioLimits::kMaxGuideCandidates)
    c.Fail(std::to_string(count) + " configurations, more than the limit " +
           std::to_string(ScenarioLimits::kMaxGuideCandidates));
  // Order: x, y, z, roll, pitch, yaw, the last varying fastest.
  for (double x : axes[0])
    for (double y : axes[1])
      for (double z : axes[2])
        for (double r : axes[3])
          for (double p : axes[4])
            for (double w : axes[5]) out.push_back({Vec3(x, y, z) * 1e-3, Vec3(r, p, w) * kDeg});
  return out;
}

// The simulate section's markers and marker times (docs/SCENARIO.md): markers by segment and arc
// length (default: one at the middle of each segment), times in seconds or by transit pose.
void ParseSimulateMarkers(const Node& s, Scenario& sc) {
  SimulateSpec& sim = sc.simulate;
  std::vector<std::string> segment_names;
  for (const SegmentSpec& seg : sc.segments) segment_names.push_back(seg.name);
  if (!s.Has("markers")) {
    sim.markers = DefaultMarkers(segment_names, sim.sub_segments, sc.cable.pitch);
  } else {
    for (const Node& m : s.Child("markers").Items()) {
      m.Keys({"name", "segment", "arc_mm"});
      MarkerSpec spec;
      const std::string seg = m.Required("segment").String();
      const auto it = std::find(segment_names.begin(), segment_names.end(), seg);
      if (it == segment_names.end()) m.Child("segment").Fail("no segment named '" + seg + "'");
      spec.segment = static_cast<int>(it - segment_names.begin());
      const double arc_mm = m.Required("arc_mm").Number();
      const double length_mm = sim.sub_segments[spec.segment] * sc.cable.pitch * 1e3;
      if (!(arc_mm >= 0 && arc_mm <= length_mm))
        m.Child("arc_mm").Fail("must be in [0, " + Node::Str(length_mm) + "] (the length of " + seg + " here), got " +
                               Node::Str(arc_mm));
      spec.arc = arc_mm * 1e-3;
      spec.name = m.Has("name") ? m.Child("name").Name() : seg + "_" + Node::Str(arc_mm) + "mm";
      for (const MarkerSpec& o : sim.markers)
        if (o.name == spec.name) m.Child("name").Fail("duplicate marker name '" + spec.name + "'");
      sim.markers.push_back(spec);
    }
    if (sim.markers.empty()) s.Child("markers").Fail("empty list");
  }
  const MotionSpec& motion = sc.motions[sc.MotionIndex(sim.motion)];
  // Index of the transit pose named `name`; -1 if none, -2 if several.
  auto pose_index = [&](const std::string& name) {
    int found = -1;
    for (size_t i = 0; i < motion.poses.size(); ++i)
      if (motion.poses[i].name == name) found = found == -1 ? static_cast<int>(i) : -2;
    return found;
  };
  auto pose_names = [&]() {
    std::string list;
    for (const TransitPose& p : motion.poses)
      list += (list.empty() ? "" : ", ") + (p.name.empty() ? "(unnamed)" : p.name);
    return list.empty() ? std::string("none: its motion is not given by transit poses") : list;
  };
  auto parse_time = [&](const Node& t) {
    MarkerTime mt;
    mt.key = t.path();
    const std::string text = t.String();
    double seconds = 0;
    if (ParseWholeDouble(text, &seconds)) {
      mt.time = t.Number();
      if (mt.time < 0) t.Fail("must be >= 0, got " + text);
      mt.label = Node::Str(mt.time) + "s";
      return mt;
    }
    mt.label = text;
    const size_t dots = text.find("..");
    if (dots == std::string::npos) {
      mt.pose = pose_index(text);
      if (mt.pose == -1)
        t.Fail("no transit pose '" + text + "' in motion '" + motion.name + "' (poses: " + pose_names() + ")");
      if (mt.pose == -2)
        t.Fail("motion '" + motion.name + "' passes pose '" + text + "' more than once (give a time in s)");
      return mt;
    }
    const std::string a = text.substr(0, dots), b = text.substr(dots + 2);
    for (size_t i = 0; i + 1 < motion.poses.size(); ++i) {
      if (motion.poses[i].name != a || motion.poses[i + 1].name != b) continue;
      if (mt.pose >= 0) t.Fail("motion '" + motion.name + "' moves from '" + a + "' to '" + b + "' more than once");
      mt.pose = static_cast<int>(i);
      mt.pose_to = static_cast<int>(i + 1);
    }
    if (mt.pose < 0)
      t.Fail("motion '" + motion.name + "' has no move from pose '" + a + "' to the next pose '" + b +
             "' (poses: " + pose_names() + ")");
    return mt;
  };
  if (s.Has("marker_times")) {
    for (const Node& t : s.Child("marker_times").Items()) sim.marker_times.push_back(parse_time(t));
    if (sim.marker_times.empty()) s.Child("marker_times").Fail("empty list");
  } else if (pose_index("pick") >= 0 && pose_index("place") >= 0) {
    for (const char* label : {"pick", "pick..place", "place"}) {
      MarkerTime mt;
      mt.label = label;
      mt.key = s.path() + ".marker_times (default)";
      mt.pose = pose_index("pick");
      if (std::string(label) == "place") mt.pose = pose_index("place");
      if (std::string(label) == "pick..place") {
        if (pose_index("place") != mt.pose + 1) continue;  // not one move: no halfway pose
        mt.pose_to = mt.pose + 1;
      }
      sim.marker_times.push_back(mt);
    }
  } else {
    for (double t : sim.snapshot_times) {
      MarkerTime mt;
      mt.label = Node::Str(t) + "s";
      mt.key = s.path() + ".snapshot_times_s";
      mt.time = t;
      sim.marker_times.push_back(mt);
    }
  }
  for (size_t i = 0; i < sim.marker_times.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if (sim.marker_times[i].label == sim.marker_times[j].label)
        s.Child("marker_times").Fail("'" + sim.marker_times[i].label + "' given twice");
}

}  // namespace

std::vector<double> Scenario::MarkerTimes(const Motion& motion) const {
  std::vector<double> out;
  for (const MarkerTime& mt : simulate.marker_times) {
    double t = mt.time;
    if (mt.pose >= 0) {
      if (mt.pose >= static_cast<int>(motion.visits.size()) || (mt.pose_to >= static_cast<int>(motion.visits.size())))
        throw std::runtime_error("scenario '" + file + "': key '" + mt.key + "': motion '" + motion.name +
                                 "' has no schedule of its transit poses");
      const PoseVisit& a = motion.visits[mt.pose];
      // At a pose: its last sample before the arm leaves (the end of the dwell, on a step).
      t = mt.pose_to < 0 ? std::floor(a.leave / motion.dt + 1e-9) * motion.dt
                         : 0.5 * (a.leave + motion.visits[mt.pose_to].arrive);
    }
    // Written at the step nearest to it (round half away, as the writers take it): that step must
    // be one of the motion's (2.4915 s on a 2.491 s motion once passed, and was never written).
    if (!(std::round(t / motion.dt) <= static_cast<double>(motion.q.size() - 1))) {
      std::ostringstream os;
      os << "scenario '" << file << "': key '" << mt.key << "': " << mt.label << " is at " << t
         << " s, after the end of motion '" << motion.name << "' (" << motion.duration() << " s)";
      throw std::runtime_error(os.str());
    }
    out.push_back(t);
  }
  return out;
}

void Scenario::CheckSnapshotTimes(const Motion& motion) const {
  for (size_t i = 0; i < simulate.snapshot_times.size(); ++i) {
    const double t = simulate.snapshot_times[i];
    // A snapshot is taken at the steps within half a step of it.
    if (!(t <= motion.duration() + 0.5 * motion.dt)) {
      std::ostringstream os;
      os << "scenario '" << file << "': key 'simulate.snapshot_times_s[" << i << "]': " << t
         << " s is after the end of motion '" << motion.name << "' (" << motion.duration() << " s)";
      throw std::runtime_error(os.str());
    }
  }
}

Pose GuideConfig::ToPose() const { return Pose{xyz, QuatFromRpy(rpy.x(), rpy.y(), rpy.z())}; }

int Scenario::MotionIndex(const std::string& name) const {
  for (size_t i = 0; i < motions.size(); ++i)
    if (motions[i].name == name) return static_cast<int>(i);
  std::string list;
  for (const auto& m : motions) list += (list.empty() ? "" : ", ") + m.name;
  throw std::runtime_error("scenario '" + file + "': no motion '" + name + "' (motions: " + list + ")");
}

Motion Scenario::BuildMotion(const MotionSpec& spec) const {
  // Its errors (a pose out of reach or outside the limits, a CSV's bad row) name the scenario and
  // the motion's key, as the loader's do.
  std::string key = "motion '" + spec.name + "'";  // a spec not of this scenario's list
  for (size_t i = 0; i < motions.size(); ++i)
    if (motions[i].name == spec.name) key = "motions[" + std::to_string(i) + "]";
  try {
    if (spec.kind == MotionSpec::Kind::kCsv) {
      Motion m = LoadMotionCsv(spec.csv, *robot, run.step.dt);
      m.name = spec.name;
      return m;
    }
    const LinkFrame tool{robot->LinkIndex(tool_link), Pose{}};
    return PlanMotion(spec.name, *robot, tool, spec.poses, spec.seed_deg * kDeg, limits, run.step.dt);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("scenario '" + file + "': key '" + key + "': " + e.what());
  } catch (const std::runtime_error& e) {
    throw std::runtime_error("scenario '" + file + "': key '" + key + "': " + e.what());
  }
}

namespace {

// LoadScenario, one section of the file per method, in the order later sections need them (the
// robot before motions and guides, the guides and R before segments, segments before programs
// and `simulate`). Each throws std::runtime_error naming the file, the key path and the value.
class ScenarioLoader {
 public:
  ScenarioLoader(Scenario& sc, const YAML::Node& root)
      : sc_(sc), root_(root, "", &sc.file), base_dir_(fs::path(sc.file).parent_path().string()) {}

  void Load() {
    root_.Keys({"robot", "fixtures", "motions", "cable", "guides", "segments", "thresholds", "robustness_r",
                "tie_break", "simulation", "simulate", "programs"});
    Robot();
    Fixtures();
    Simulation();
    Motions();
    Cable();
    Guides();
    Thresholds();
    Segments();
    Programs();
    Simulate();
    Final();
  }

 private:
  // The robot: URDF, meshes, tool link and the per-joint motion limits.
  void Robot() {
    Scenario& sc = sc_;
    const Node& root = root_;
    const std::string& base_dir = base_dir_;
    const Node rn = root.Required("robot");
    rn.Keys({"urdf", "search_roots", "tool_link", "max_velocity_deg_s", "max_acceleration_deg_s2", "accel_fraction"});
    UrdfLoadOptions& uo = urdf_options_;
    if (rn.Has("search_roots"))
      for (const Node& r : rn.Child("search_roots").Items()) {
        const fs::path p = fs::path(r.String()).is_absolute() ? fs::path(r.String()) : fs::path(base_dir) / r.String();
        if (!fs::is_directory(p)) r.Fail("not a folder: '" + p.string() + "'");
        uo.search_roots.push_back(p.string());
        sc.input_folders.push_back(p.string());
      }
    try {
      const std::string urdf = ResolveFile(rn.Required("urdf"), base_dir);
      sc.input_files.push_back(urdf);
      sc.robot = std::make_shared<const RobotModel>(LoadUrdf(urdf, uo));
    } catch (const std::runtime_error& e) {
      if (std::string(e.what()).rfind("scenario", 0) == 0) throw;
      rn.Child("urdf").Fail(e.what());
    }
    {
      std::set<std::string> meshes;
      for (const RobotLink& l : sc.robot->links)
        for (const CollisionGeometry& g : l.collisions)
          if (g.mesh && meshes.insert(g.mesh->source).second) sc.input_files.push_back(g.mesh->source);
    }
    const RobotModel& robot = *sc.robot;
    const int dofs = robot.num_dofs();
    sc.tool_link = rn.String("tool_link", robot.links.back().name);
    try {
      robot.LinkIndex(sc.tool_link);
    } catch (const std::exception& e) {
      rn.Child("tool_link").Fail(e.what());
    }
    auto per_joint = [&](const std::string& key, double def_factor) {
      Eigen::VectorXd v(dofs);
      if (rn.Has(key)) {
        v = JointVector(rn.Child(key), dofs) * kDeg;
      } else {
        for (int d = 0; d < dofs; ++d) {
          const double urdf_v = robot.joints[robot.dof_joints[d]].max_velocity;
          if (!(urdf_v > 0))
            rn.Child(key).Fail("missing, and the URDF gives no velocity for joint '" +
                               robot.joints[robot.dof_joints[d]].name + "'");
          v[d] = urdf_v * def_factor;
        }
      }
      for (int d = 0; d < dofs; ++d)
        if (!(v[d] > 0)) rn.Child(key).Fail("must be > 0 for every joint, got " + Node::Str(v[d] / kDeg));
      return v;
    };
    sc.limits.max_velocity = per_joint("max_velocity_deg_s", 1.0);
    sc.limits.max_acceleration = per_joint("max_acceleration_deg_s2", 2.0);
    sc.limits.accel_fraction = rn.Number("accel_fraction", 0.25);
    if (!(sc.limits.accel_fraction > 0 && sc.limits.accel_fraction <= 0.5))
      rn.Child("accel_fraction").Fail("must be in (0, 0.5], got " + Node::Str(sc.limits.accel_fraction));
  }

  // Fixtures: boxes and meshes in the world frame (meshes confined as the URDF's are).
  void Fixtures() {
    Scenario& sc = sc_;
    const Node& root = root_;
    const std::string& base_dir = base_dir_;
    const UrdfLoadOptions& uo = urdf_options_;
    if (root.Has("fixtures"))
      for (const Node& f : root.Child("fixtures").Items()) {
        f.Keys({"name", "box_mm", "mesh", "scale", "xyz_mm", "rpy_deg"});
        Fixture fx;
        fx.name = f.Required("name").Name();
        const Vec3 rpy = f.Vector3("rpy_deg", Vec3::Zero()) * kDeg;
        fx.X_WF = Pose{f.Vector3("xyz_mm", Vec3::Zero()) * 1e-3, QuatFromRpy(rpy.x(), rpy.y(), rpy.z())};
        if (f.Has("box_mm") == f.Has("mesh")) f.Fail("give exactly one of 'box_mm' and 'mesh'");
        if (f.Has("box_mm")) {
          fx.type = GeometryType::kBox;
          fx.size = f.Child("box_mm").Vector3() * 1e-3;
          if (!(fx.size.array() > 0).all()) f.Child("box_mm").Fail("every size must be > 0");
        } else {
          fx.type = GeometryType::kMesh;
          try {
            // Confined as the URDF's meshes are: inside a search root or the scenario's folder.
            std::vector<std::string> roots = uo.search_roots;
            roots.push_back(base_dir.empty() ? std::string(".") : base_dir);
            const std::string file = ResolveMeshPath(f.Child("mesh").String(), base_dir, roots);
            fx.mesh = std::make_shared<const TriangleMesh>(LoadMesh(file, f.Vector3("scale", Vec3::Ones())));
            sc.input_files.push_back(file);
          } catch (const std::runtime_error& e) {
            if (std::string(e.what()).rfind("scenario", 0) == 0) throw;
            f.Child("mesh").Fail(e.what());
          }
        }
        sc.fixtures.push_back(fx);
      }
  }

  // Simulation settings: the step, the equilibrium solve, contacts.
  void Simulation() {
    Scenario& sc = sc_;
    const Node& root = root_;
    if (root.Has("simulation")) {
      const Node s = root.Child("simulation");
      s.Keys({"dt_s", "substeps", "iterations", "settle_s", "settle_dt_s", "settle_max_iterations",
              "settle_tolerance_n", "settle_move_tolerance_mm", "contact_margin_mm", "max_speed_m_s",
              "stop_at_first_violation", "guide_exclusion", "ignore_contacts", "gravity_m_s2"});
      sc.run.gravity = s.Vector3("gravity_m_s2", sc.run.gravity);
      sc.run.step.dt = s.Positive("dt_s", sc.run.step.dt);
      sc.run.step.substeps = s.Integer("substeps", sc.run.step.substeps);
      if (sc.run.step.substeps < 1) s.Child("substeps").Fail("must be >= 1");
      if (sc.run.step.substeps > ScenarioLimits::kMaxSubsteps)
        s.Child("substeps")
            .Fail("must be <= " + std::to_string(ScenarioLimits::kMaxSubsteps) + ", got " +
                  std::to_string(sc.run.step.substeps));
      sc.run.step.iterations = s.Integer("iterations", sc.run.step.iterations);
      if (sc.run.step.iterations < 1) s.Child("iterations").Fail("must be >= 1");
      if (sc.run.step.iterations > ScenarioLimits::kMaxIterations)
        s.Child("iterations")
            .Fail("must be <= " + std::to_string(ScenarioLimits::kMaxIterations) + ", got " +
                  std::to_string(sc.run.step.iterations));
      sc.run.step.contact_iterations = std::max(sc.run.step.contact_iterations, sc.run.step.iterations);
      EquilibriumOptions& eq = sc.run.equilibrium;
      sc.run.settle_time = s.NonNegative("settle_s", sc.run.settle_time);
      eq.first_step = s.Positive("settle_dt_s", eq.first_step);
      if (eq.first_step > eq.max_step) s.Child("settle_dt_s").Fail("must be <= " + std::to_string(eq.max_step));
      eq.max_iterations = s.Integer("settle_max_iterations", eq.max_iterations);
      if (eq.max_iterations < 1) s.Child("settle_max_iterations").Fail("must be >= 1");
      if (eq.max_iterations > ScenarioLimits::kMaxSettleIterations)
        s.Child("settle_max_iterations")
            .Fail("must be <= " + std::to_string(ScenarioLimits::kMaxSettleIterations) + ", got " +
                  std::to_string(eq.max_iterations));
      if (sc.run.settle_time / eq.first_step > static_cast<double>(ScenarioLimits::kMaxSettleSteps))
        s.Child("settle_s")
            .Fail(Node::Str(sc.run.settle_time) + " s in steps of settle_dt_s = " + Node::Str(eq.first_step) +
                  " s is more than the limit of " + std::to_string(ScenarioLimits::kMaxSettleSteps) +
                  " settling steps");
      eq.force_tolerance = s.Positive("settle_tolerance_n", eq.force_tolerance);
      eq.move_tolerance = s.Positive("settle_move_tolerance_mm", eq.move_tolerance * 1e3) * 1e-3;
      sc.run.contact.margin = s.NonNegative("contact_margin_mm", sc.run.contact.margin * 1e3) * 1e-3;
      sc.run.step.max_speed = s.Positive("max_speed_m_s", sc.run.step.max_speed);
      sc.stop_at_first_violation = s.Bool("stop_at_first_violation", sc.stop_at_first_violation);
      sc.run.guide_exclusion = s.Integer("guide_exclusion", sc.run.guide_exclusion);
      if (sc.run.guide_exclusion < 0) s.Child("guide_exclusion").Fail("must be >= 0");
      if (s.Has("ignore_contacts"))
        for (const Node& n : s.Child("ignore_contacts").Items()) sc.run.ignored_obstacles.push_back(n.String());
    }
  }

  // Motions: CSV time series, transit poses or generated pick-and-place cycles.
  void Motions() {
    Scenario& sc = sc_;
    const Node& root = root_;
    const std::string& base_dir = base_dir_;
    const int dofs = sc.robot->num_dofs();
    for (const Node& m : root.Required("motions").Items()) {
      m.Keys({"name", "csv", "poses", "seed_deg", "pick_and_place"});
      MotionSpec ms;
      ms.name = m.Required("name").Name();
      for (const MotionSpec& o : sc.motions)
        if (o.name == ms.name) m.Child("name").Fail("duplicate motion name '" + ms.name + "'");
      const int kinds = m.Has("csv") + m.Has("poses") + m.Has("pick_and_place");
      if (kinds != 1) m.Fail("give exactly one of 'csv', 'poses' and 'pick_and_place'");
      ms.seed_deg = m.Has("seed_deg") ? JointVector(m.Child("seed_deg"), dofs) : Eigen::VectorXd::Zero(dofs);
      if (m.Has("csv")) {
        ms.kind = MotionSpec::Kind::kCsv;
        ms.csv = ResolveFile(m.Child("csv"), base_dir);
        sc.input_files.push_back(ms.csv);
      } else if (m.Has("poses")) {
        ms.kind = MotionSpec::Kind::kTransit;
        for (const Node& p : m.Child("poses").Items()) {
          p.Keys({"name", "joints_deg", "xyz_mm", "rpy_deg", "dwell_s"});
          TransitPose tp;
          tp.name = p.String("name", "");
          tp.dwell_s = p.NonNegative("dwell_s", 0.0);
          if (p.Has("joints_deg") == p.Has("xyz_mm")) p.Fail("give exactly one of 'joints_deg' and 'xyz_mm'");
          if (p.Has("joints_deg")) {
            tp.joints_deg = JointVector(p.Child("joints_deg"), dofs);
          } else {
            tp.cartesian = true;
            tp.xyz_mm = p.Child("xyz_mm").Vector3();
            tp.rpy_deg = p.Vector3("rpy_deg", Vec3::Zero());
          }
          ms.poses.push_back(tp);
        }
        if (ms.poses.empty()) m.Child("poses").Fail("empty list");
        if (!m.Has("seed_deg") && !ms.poses.front().cartesian) ms.seed_deg = ms.poses.front().joints_deg;
      } else {
        ms.kind = MotionSpec::Kind::kPickAndPlace;
        const Node pp = m.Child("pick_and_place");
        pp.Keys({"yaw_deg", "start_deg", "dwell_s"});
        const Eigen::VectorXd start = JointVector(pp.Required("start_deg"), dofs);
        ms.poses = PickAndPlacePoses(start, pp.Required("yaw_deg").Number(), pp.NonNegative("dwell_s", 0.2));
        ms.seed_deg = start;
      }
      sc.motions.push_back(ms);
    }
    if (sc.motions.empty()) root.Child("motions").Fail("empty list");
  }

  // The cable's properties, and the stiffness-to-inertia limit of docs/RELIABILITY.md.
  void Cable() {
    Scenario& sc = sc_;
    const Node& root = root_;
    if (root.Has("cable")) {
      const Node c = root.Child("cable");
      c.Keys({"pitch_mm", "cylinder_length_mm", "diameter_mm", "mass_per_m_kg", "stiffness_xyz_n_per_m",
              "stiffness_twist_nm_per_rad", "stiffness_bend_nm_per_rad", "damping_xyz_ns_per_m",
              "damping_rot_nms_per_rad", "friction"});
      CableProperties& p = sc.cable;
      p.pitch = c.Positive("pitch_mm", p.pitch * 1e3) * 1e-3;
      p.cylinder_length = c.Positive("cylinder_length_mm", p.cylinder_length * 1e3) * 1e-3;
      p.diameter = c.Positive("diameter_mm", p.diameter * 1e3) * 1e-3;
      p.mass_per_length = c.Positive("mass_per_m_kg", p.mass_per_length);
      p.stiffness_xyz = c.Positive("stiffness_xyz_n_per_m", p.stiffness_xyz);
      p.stiffness_twist = c.Positive("stiffness_twist_nm_per_rad", p.stiffness_twist);
      p.stiffness_bend = c.Positive("stiffness_bend_nm_per_rad", p.stiffness_bend);
      p.damping_xyz = c.NonNegative("damping_xyz_ns_per_m", p.damping_xyz);
      p.damping_rot = c.NonNegative("damping_rot_nms_per_rad", p.damping_rot);
      p.friction = c.NonNegative("friction", p.friction);
      if (p.cylinder_length > p.pitch) c.Child("cylinder_length_mm").Fail("longer than pitch_mm");
    }
    sc.run.contact.friction = sc.cable.friction;
    {
      // The springs against the inertia they act on (a clamp-face joint lumps twice the spring,
      // cable/cable.cpp) at the longest step the solvers take (docs/RELIABILITY.md, "Limits").
      const CableProperties& p = sc.cable;
      const double h = std::max(sc.run.equilibrium.max_step, sc.run.step.dt);
      const double m = p.mass_per_length * p.pitch, r = 0.5 * p.diameter;
      const double i_twist = 0.5 * m * r * r, i_bend = m * (3 * r * r + p.pitch * p.pitch) / 12.0;
      const Node c = root.Child("cable");
      auto check = [&](const char* key, double k, double inertia, double power) {
        const double ratio = 2.0 * k * std::pow(h, power) / inertia;
        if (!(std::isfinite(ratio) && ratio <= ScenarioLimits::kMaxStiffnessRatio))
          c.Child(key).Fail(Node::Str(k) + " against the sub-segment's inertia " + Node::Str(inertia) +
                            " (from mass_per_m_kg, pitch_mm, diameter_mm) gives a ratio " + Node::Str(ratio) +
                            " at the solver's longest step " + Node::Str(h) + " s, more than the limit " +
                            Node::Str(ScenarioLimits::kMaxStiffnessRatio) + ": the model would lose every digit");
      };
      check("stiffness_xyz_n_per_m", p.stiffness_xyz, m, 2);
      check("stiffness_twist_nm_per_rad", p.stiffness_twist, i_twist, 2);
      check("stiffness_bend_nm_per_rad", p.stiffness_bend, i_bend, 2);
      check("damping_xyz_ns_per_m", p.damping_xyz, m, 1);
      check("damping_rot_nms_per_rad", p.damping_rot, std::min(i_twist, i_bend), 1);
    }
  }

  // Guides in cable order, each with its candidate configurations.
  void Guides() {
    Scenario& sc = sc_;
    const Node& root = root_;
    const RobotModel& robot = *sc.robot;
    for (const Node& g : root.Required("guides").Items()) {
      g.Keys({"name", "link", "candidates", "fixed"});
      GuideSpec gs;
      gs.name = g.Required("name").Name();
      for (const GuideSpec& o : sc.guides)
        if (o.name == gs.name) g.Child("name").Fail("duplicate guide name '" + gs.name + "'");
      gs.link = g.Required("link").String();
      try {
        gs.link_index = robot.LinkIndex(gs.link);
      } catch (const std::exception& e) {
        g.Child("link").Fail(e.what());
      }
      gs.candidates = GuideCandidates(g);
      sc.guides.push_back(gs);
    }
    if (sc.guides.size() < 2) root.Child("guides").Fail("at least two guides are needed");
  }

  // R, the thresholds of Conditions 1-3 and the tie-break order of d*.
  void Thresholds() {
    Scenario& sc = sc_;
    const Node& root = root_;
    sc.robustness = root.Integer("robustness_r", sc.robustness);
    if (sc.robustness < 0) root.Child("robustness_r").Fail("must be >= 0, got " + std::to_string(sc.robustness));
    if (root.Has("thresholds")) {
      const Node t = root.Child("thresholds");
      t.Keys({"impulse_ns", "stretch_percent", "curvature_mm"});
      sc.thresholds.impulse = t.NonNegative("impulse_ns", sc.thresholds.impulse);
      sc.thresholds.stretch = t.Positive("stretch_percent", sc.thresholds.stretch * 100) / 100.0;
      sc.thresholds.curvature = t.NonNegative("curvature_mm", sc.thresholds.curvature * 1e3) * 1e-3;
    }
    if (root.Has("tie_break")) {
      sc.tie_break.clear();
      for (const Node& t : root.Child("tie_break").Items()) {
        const std::string s = t.String();
        if (s == "impulse")
          sc.tie_break.push_back(Margin::kImpulse);
        else if (s == "stretch")
          sc.tie_break.push_back(Margin::kStretch);
        else if (s == "curvature")
          sc.tie_break.push_back(Margin::kCurvature);
        else
          t.Fail("expected impulse, stretch or curvature, got '" + s + "'");
        if (std::count(sc.tie_break.begin(), sc.tie_break.end(), sc.tie_break.back()) > 1)
          t.Fail("'" + s + "' given twice");
      }
    }
  }

  // Segments: C_n joins guides n and n+1 in the order the guides are listed.
  void Segments() {
    Scenario& sc = sc_;
    const Node& root = root_;
    const auto segs = root.Required("segments").Items();
    if (segs.size() + 1 != sc.guides.size())
      root.Child("segments")
          .Fail(std::to_string(segs.size()) + " segments for " + std::to_string(sc.guides.size()) +
                " guides (a cable through N guides has N - 1 segments)");
    for (size_t i = 0; i < segs.size(); ++i) {
      const Node& s = segs[i];
      s.Keys({"name", "from", "to", "sub_segments"});
      SegmentSpec ss;
      ss.name = s.Required("name").Name();
      for (const SegmentSpec& o : sc.segments)
        if (o.name == ss.name) s.Child("name").Fail("duplicate segment name '" + ss.name + "'");
      // "whole" names the whole-cable mode's part in pvs.csv, its checkpoint and the fault
      // injection's MOTION:PART:INDEX: no segment takes it.
      if (ss.name == "whole")
        s.Child("name").Fail("'whole' is the whole-cable mode's name; call the segment otherwise");
      ss.from = static_cast<int>(i);
      ss.to = static_cast<int>(i) + 1;
      if (s.Has("from") && s.Child("from").String() != sc.guides[i].name)
        s.Child("from").Fail("segment " + std::to_string(i) + " must start at guide '" + sc.guides[i].name +
                             "', got '" + s.Child("from").String() + "'");
      if (s.Has("to") && s.Child("to").String() != sc.guides[i + 1].name)
        s.Child("to").Fail("segment " + std::to_string(i) + " must end at guide '" + sc.guides[i + 1].name +
                           "', got '" + s.Child("to").String() + "'");
      const Node r = s.Required("sub_segments");
      r.Keys({"min", "max", "step"});
      const int lo = r.Required("min").Integer(), hi = r.Required("max").Integer(), step = r.Integer("step", 1);
      if (lo < 2) r.Child("min").Fail("must be >= 2, got " + std::to_string(lo));
      if (hi < lo) r.Child("max").Fail("must be >= min (" + std::to_string(lo) + "), got " + std::to_string(hi));
      if (step < 1) r.Child("step").Fail("must be >= 1, got " + std::to_string(step));
      if (hi > ScenarioLimits::kMaxSubSegments)
        r.Child("max").Fail("must be <= " + std::to_string(ScenarioLimits::kMaxSubSegments) + ", got " +
                            std::to_string(hi));
      if ((hi - lo) / step + 1 > ScenarioLimits::kMaxSubSegmentCandidates)
        r.Fail(std::to_string((hi - lo) / step + 1) + " candidates, more than the limit " +
               std::to_string(ScenarioLimits::kMaxSubSegmentCandidates));
      if ((hi - lo) % step != 0)
        r.Fail("max - min (" + std::to_string(hi - lo) + ") is not a multiple of step " + std::to_string(step));
      for (int v = lo; v <= hi; v += step) ss.sub_segments.push_back(v);
      if (static_cast<int>(ss.sub_segments.size()) < 2 * sc.robustness + 1)
        r.Fail(std::to_string(ss.sub_segments.size()) +
               " candidates leave no room for R = " + std::to_string(sc.robustness) + " on both sides (need at least " +
               std::to_string(2 * sc.robustness + 1) + ")");
      const long long pvs = static_cast<long long>(ss.sub_segments.size()) *
                            static_cast<long long>(sc.guides[i].candidates.size()) *
                            static_cast<long long>(sc.guides[i + 1].candidates.size());
      if (pvs > ScenarioLimits::kMaxPvs)
        s.Fail(std::to_string(pvs) + " PVs (S candidates x both guides' configurations), more than the limit " +
               std::to_string(ScenarioLimits::kMaxPvs));
      sc.segments.push_back(ss);
    }
  }

  // Programs: named sets of the motions, each optimised as one (docs/SCENARIO.md, "programs").
  void Programs() {
    Scenario& sc = sc_;
    const Node& root = root_;
    if (!root.Has("programs")) return;
    for (const Node& p : root.Child("programs").Items()) {
      p.Keys({"name", "motions"});
      ProgramSpec ps;
      ps.name = p.Required("name").Name();
      for (const ProgramSpec& o : sc.programs)
        if (o.name == ps.name) p.Child("name").Fail("duplicate program name '" + ps.name + "'");
      for (const Node& m : p.Required("motions").Items()) {
        const std::string name = m.String();
        int index = -1;
        try {
          index = sc.MotionIndex(name);
        } catch (const std::exception& e) {
          m.Fail(e.what());
        }
        if (std::find(ps.motions.begin(), ps.motions.end(), index) != ps.motions.end())
          m.Fail("motion '" + name + "' listed twice");
        ps.motions.push_back(index);
      }
      if (ps.motions.empty()) p.Child("motions").Fail("empty list");
      sc.programs.push_back(ps);
    }
  }

  // Optional fixed cable for `simulate`.
  void Simulate() {
    Scenario& sc = sc_;
    const Node& root = root_;
    if (root.Has("simulate")) {
      const Node s = root.Child("simulate");
      s.Keys({"motion", "sub_segments", "guides", "snapshot_times_s", "markers", "marker_times"});
      SimulateSpec& sim = sc.simulate;
      sim.present = true;
      sim.motion = s.Required("motion").String();
      try {
        sc.MotionIndex(sim.motion);
      } catch (const std::exception& e) {
        s.Child("motion").Fail(e.what());
      }
      const Node subs = s.Required("sub_segments");
      for (const SegmentSpec& seg : sc.segments) {
        const int v = subs.Required(seg.name).Integer();
        if (v < 2) subs.Child(seg.name).Fail("must be >= 2");
        if (v > ScenarioLimits::kMaxSubSegments)
          subs.Child(seg.name).Fail("must be <= " + std::to_string(ScenarioLimits::kMaxSubSegments) + ", got " +
                                    std::to_string(v));
        sim.sub_segments.push_back(v);
      }
      const Node gs = s.Child("guides");
      {
        std::set<std::string> names;
        for (const GuideSpec& g : sc.guides) names.insert(g.name);
        if (s.Has("guides")) gs.Keys(names);
        std::set<std::string> seg_names;
        for (const SegmentSpec& seg : sc.segments) seg_names.insert(seg.name);
        subs.Keys(seg_names);
      }
      for (const GuideSpec& g : sc.guides) {
        if (s.Has("guides") && gs.Has(g.name)) {
          const Node c = gs.Child(g.name);
          c.Keys({"xyz_mm", "rpy_deg"});
          sim.guides.push_back({c.Vector3("xyz_mm", Vec3::Zero()) * 1e-3, c.Vector3("rpy_deg", Vec3::Zero()) * kDeg});
        } else {
          sim.guides.push_back(g.candidates.front());
        }
      }
      if (s.Has("snapshot_times_s"))
        for (const Node& t : s.Child("snapshot_times_s").Items()) {
          const double v = t.Number();
          if (v < 0) t.Fail("must be >= 0");
          sim.snapshot_times.push_back(v);
        }
      {
        std::vector<double> sorted = sim.snapshot_times;
        std::sort(sorted.begin(), sorted.end());
        if (const auto twice = std::adjacent_find(sorted.begin(), sorted.end()); twice != sorted.end())
          s.Child("snapshot_times_s").Fail(Node::Str(*twice) + " given twice");
      }
      ParseSimulateMarkers(s, sc);
    }
  }

  // Checks across sections: ignored obstacles name a link or fixture; the run settings hold.
  void Final() {
    Scenario& sc = sc_;
    const Node& root = root_;
    const RobotModel& robot = *sc.robot;
    for (size_t i = 0; i < sc.run.ignored_obstacles.size(); ++i) {
      const std::string& name = sc.run.ignored_obstacles[i];
      bool known = false;
      for (const RobotLink& l : robot.links) known = known || l.name == name;
      for (const Fixture& f : sc.fixtures) known = known || f.name == name;
      if (!known)
        root.Child("simulation")
            .Child("ignore_contacts[" + std::to_string(i) + "]")
            .Fail("no link or fixture named '" + name + "'");
    }
    try {
      sc.run.Validate();
    } catch (const std::exception& e) {
      root.Child("simulation").Fail(e.what());
    }
  }

  Scenario& sc_;
  const Node root_;
  const std::string base_dir_;
  UrdfLoadOptions urdf_options_;  // the search roots, shared by the robot's and the fixtures' meshes
};

}  // namespace

Scenario LoadScenario(const std::string& path) {
  if (!fs::is_regular_file(path)) throw std::runtime_error("scenario '" + path + "': file not found");
  std::vector<YAML::Node> docs;
  try {
    docs = YAML::LoadAllFromFile(path);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error("scenario '" + path + "': not valid YAML: " + e.what());
  }
  // A second document (after '---' or '...') would be read by nothing: refused, not ignored (a
  // trailing empty one, from a closing '---', is no document).
  while (docs.size() > 1 && docs.back().IsNull()) docs.pop_back();
  if (docs.empty() || (docs.size() == 1 && docs[0].IsNull()))
    throw std::runtime_error("scenario '" + path + "': empty (no YAML document)");
  if (docs.size() > 1)
    throw std::runtime_error("scenario '" + path + "': " + std::to_string(docs.size()) +
                             " YAML documents (separated by '---' or '...'); a scenario is one");
  const YAML::Node root_yaml = docs[0];
  Scenario sc;
  sc.file = path;
  sc.input_files.push_back(path);
  CheckDuplicateKeys(root_yaml, "", path);
  ScenarioLoader(sc, root_yaml).Load();
  return sc;
}

std::vector<std::string> Scenario::Inputs() const {
  std::vector<std::string> inputs = input_files;
  inputs.insert(inputs.end(), input_folders.begin(), input_folders.end());
  return inputs;
}

int Scenario::ProgramIndex(const std::string& name) const {
  for (size_t i = 0; i < programs.size(); ++i)
    if (programs[i].name == name) return static_cast<int>(i);
  std::string list;
  for (const ProgramSpec& p : programs) list += (list.empty() ? "" : ", ") + p.name;
  throw std::runtime_error("scenario '" + file + "': no program '" + name +
                           "' (programs: " + (list.empty() ? "none" : list) + ")");
}

}  // namespace cablepath
