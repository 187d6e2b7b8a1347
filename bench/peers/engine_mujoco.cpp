// MuJoCo (Debian's libmujoco, 2.2.x, no cable plugin) on the two scenes.
//
// The cable is a serial chain of bodies in reduced (joint) coordinates: each sub-segment's
// joint is three hinges about its x (twist), y and z (bending) axes at the joint point, with
// MuJoCo's joint stiffness and damping set to the paper's kappa and zeta (twice at a clamp face,
// as in cablepath). Three hinges rather than one ball joint because MuJoCo's ball-joint spring is
// isotropic, and Eq. 1 has kappa_phi = 21 kappa_theta. Translation is rigid (the paper's
// kappa_x = 1e7 N/m stretches a 300 mm cable under its own weight by 2e-8 m). Hinge angles are
// intrinsic x-y-z Euler angles of the relative rotation; cablepath's 2 vec(q) agrees with them
// to third order in the per-joint angle (a few degrees here).
//
// Scene (b): the chain hangs from guide A (fixed); its far end is a body behind the last
// clamp joint, welded by an equality constraint to a mocap body that follows guide B (MuJoCo's
// way to prescribe a pose inside a kinematic loop).
#include <mujoco/mujoco.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "bench/peers/scene.h"

namespace cablepath::peers {
namespace {

std::string Vec(const Vec3& v) {
  std::ostringstream os;
  os.precision(17);
  os << v.x() << ' ' << v.y() << ' ' << v.z();
  return os.str();
}
std::string QuatStr(const Quat& q) {
  std::ostringstream os;
  os.precision(17);
  os << q.w() << ' ' << q.x() << ' ' << q.y() << ' ' << q.z();
  return os.str();
}

// Three hinges of one virtual joint at `pos` (child frame).
void Hinges(std::ostringstream& x, const std::string& name, const Vec3& pos, const JointConstants& j) {
  const char* axes[3] = {"1 0 0", "0 1 0", "0 0 1"};
  const double k[3] = {j.k_twist, j.k_bend, j.k_bend};
  for (int a = 0; a < 3; ++a)
    x << "<joint name='" << name << "xyz"[a] << "' type='hinge' axis='" << axes[a] << "' pos='" << Vec(pos)
      << "' stiffness='" << k[a] << "' damping='" << j.c_rot << "'/>\n";
}

constexpr double kEndMass = 1.0;      // kg, the body welded to guide B (scene b)
constexpr double kEndInertia = 1e-3;  // kg m^2

// The model: `hanging` adds guide A's body, the far clamp joint, the end body and its weld.
std::string Xml(const CableProperties& p, double gravity, const Setting& s, bool hanging, const Pose& guide_a,
                const Pose& guide_b) {
  const double h = p.pitch, m = SubMass(p);
  const Vec3 I = SubInertia(p);
  std::ostringstream x;
  x.precision(17);
  x << "<mujoco model='cable'>\n<compiler angle='radian' inertiafromgeom='false'/>\n"
    << "<option timestep='" << s.dt << "' gravity='0 0 " << -gravity << "' integrator='"
    << (s.variant == 0 ? "Euler" : "implicit") << "' iterations='" << s.iterations
    << "' tolerance='1e-10'>\n<flag contact='disable'/>\n</option>\n<worldbody>\n";
  if (hanging) x << "<body name='ga' pos='" << Vec(guide_a.p) << "' quat='" << QuatStr(guide_a.q) << "'>\n";
  for (int k = 0; k < kSubSegments; ++k) {
    const Vec3 pos = k == 0 ? Vec3(0.5 * h, 0, 0) : Vec3(h, 0, 0);
    x << "<body name='s" << k << "' pos='" << Vec(pos) << "'>\n<inertial pos='0 0 0' mass='" << m << "' diaginertia='"
      << Vec(I) << "'/>\n";
    Hinges(x, "j" + std::to_string(k), Vec3(-0.5 * h, 0, 0), Joint(p, k == 0));
  }
  if (hanging) {
    // The end body carries guide B's pose through the weld. MuJoCo's soft constraints act in
    // acceleration space, so a weld on a body as light as a sub-segment (3e-9 kg m^2) is 1e6
    // times softer than the clamp joint's springs behind it and lets the end turn by 1 rad;
    // a guide-like 1 kg, 1e-3 kg m^2 body (its weight cancelled by an applied force) keeps it.
    x << "<body name='gb' pos='" << Vec(Vec3(0.5 * h, 0, 0)) << "'>\n<inertial pos='0 0 0' mass='" << kEndMass
      << "' diaginertia='" << kEndInertia << ' ' << kEndInertia << ' ' << kEndInertia << "'/>\n";
    Hinges(x, "jb", Vec3::Zero(), Joint(p, true));
    x << "</body>\n";
  }
  for (int k = 0; k < kSubSegments; ++k) x << "</body>\n";
  if (hanging) {
    x << "</body>\n<body name='gbm' mocap='true' pos='" << Vec(guide_b.p) << "' quat='" << QuatStr(guide_b.q)
      << "'/>\n";
  }
  x << "</worldbody>\n";
  if (hanging)
    x << "<equality><weld body1='gb' body2='gbm' relpose='0 0 0 1 0 0 0' solref='" << 2 * s.dt
      << " 1' solimp='0.99 0.999 0.001'/></equality>\n";
  x << "</mujoco>\n";
  return x.str();
}

struct ModelData {
  mjModel* m = nullptr;
  mjData* d = nullptr;
  ~ModelData() {
    if (d) mj_deleteData(d);
    if (m) mj_deleteModel(m);
  }
};

void Load(ModelData& md, const std::string& xml) {
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  if (mj_makeEmptyFileVFS(vfs.get(), "cable.xml", static_cast<int>(xml.size())) != 0)
    throw std::runtime_error("MuJoCo: cannot create the model in the virtual file system");
  std::memcpy(vfs->filedata[vfs->nfile - 1], xml.data(), xml.size());
  char err[1000] = "";
  md.m = mj_loadXML("cable.xml", vfs.get(), err, sizeof(err));
  mj_deleteVFS(vfs.get());
  if (!md.m) throw std::runtime_error(std::string("MuJoCo: model not loaded: ") + err);
  md.d = mj_makeData(md.m);
}

int Body(const mjModel* m, const std::string& name) {
  const int id = mj_name2id(m, mjOBJ_BODY, name.c_str());
  if (id < 0) throw std::runtime_error("MuJoCo: no body " + name);
  return id;
}

Vec3 Pos(const mjData* d, int b) { return Vec3(d->xpos[3 * b], d->xpos[3 * b + 1], d->xpos[3 * b + 2]); }
Quat Ori(const mjData* d, int b) {
  return Quat(d->xquat[4 * b], d->xquat[4 * b + 1], d->xquat[4 * b + 2], d->xquat[4 * b + 3]);
}

bool Diverged(const mjModel* m, const mjData* d) {
  if (d->warning[mjWARN_BADQACC].number > 0 || d->warning[mjWARN_BADQPOS].number > 0 ||
      d->warning[mjWARN_BADQVEL].number > 0)
    return true;
  for (int i = 0; i < m->nq; ++i)
    if (!std::isfinite(d->qpos[i])) return true;
  return false;
}

Outcome RunCantilever(const CantileverScene& sc, const Setting& set, double cap) {
  ModelData md;
  Load(md, Xml(sc.props, sc.gravity, set, false, Pose{}, Pose{}));
  mj_forward(md.m, md.d);
  const long steps = std::lround(sc.duration / set.dt);
  Outcome out;
  const LoopTimer timer;
  for (long i = 0; i < steps; ++i) {
    mj_step(md.m, md.d);
    if ((i & 255) == 255) {
      if (Diverged(md.m, md.d)) {
        out.failure = "diverged";
        return out;
      }
      if (timer.TooSlow(i, steps, cap)) {
        out.failure = "too slow";
        return out;
      }
    }
  }
  out.wall_s = timer.Elapsed();
  out.sim_s = steps * set.dt;
  if (Diverged(md.m, md.d)) {
    out.failure = "diverged";
    return out;
  }
  mj_kinematics(md.m, md.d);
  const int last = Body(md.m, "s" + std::to_string(kSubSegments - 1));
  out.tip = Pos(md.d, last) + Ori(md.d, last) * Vec3(0.5 * sc.props.pitch, 0, 0);
  out.ok = true;
  return out;
}

Outcome RunHanging(const HangingScene& sc, const Setting& set, double cap) {
  ModelData md;
  Load(md, Xml(sc.props, sc.gravity, set, true, sc.guide_a, sc.b_start));
  mjModel* m = md.m;
  mjData* d = md.d;
  // Start state: hinge angles from the shared equilibrium's relative rotations.
  std::vector<int> body(kSubSegments);
  for (int k = 0; k < kSubSegments; ++k) body[k] = Body(m, "s" + std::to_string(k));
  for (int k = 0; k <= kSubSegments; ++k) {
    const Quat parent = sc.start[k].q, child = sc.start[k + 1].q;
    const Vec3 e = EulerXYZ((parent.conjugate() * child).toRotationMatrix());
    const std::string j = k < kSubSegments ? "j" + std::to_string(k) : std::string("jb");
    for (int a = 0; a < 3; ++a) {
      const int id = mj_name2id(m, mjOBJ_JOINT, (j + "xyz"[a]).c_str());
      if (id < 0) throw std::runtime_error("MuJoCo: no joint " + j);
      d->qpos[m->jnt_qposadr[id]] = e[a];
    }
  }
  const int end = Body(m, "gb");
  d->xfrc_applied[6 * end + 2] = kEndMass * sc.gravity;  // the end body's weight, cancelled
  mj_forward(m, d);
  const long steps = std::lround(sc.duration() / set.dt);
  const long per_sample = std::lround(sc.sample_dt / set.dt);
  Outcome out;
  const LoopTimer timer;
  for (long i = 0; i < steps; ++i) {
    const Pose g = sc.GuideB((i + 1) * set.dt);
    for (int a = 0; a < 3; ++a) d->mocap_pos[a] = g.p[a];
    d->mocap_quat[0] = g.q.w();
    d->mocap_quat[1] = g.q.x();
    d->mocap_quat[2] = g.q.y();
    d->mocap_quat[3] = g.q.z();
    mj_step(m, d);
    if ((i + 1) % per_sample == 0) {
      if (Diverged(m, d)) {
        out.failure = "diverged";
        return out;
      }
      mj_kinematics(m, d);
      std::vector<Vec3> c(kSubSegments);
      for (int k = 0; k < kSubSegments; ++k) c[k] = Pos(d, body[k]);
      out.samples.push_back(std::move(c));
    }
    if ((i & 255) == 255 && timer.TooSlow(i, steps, cap)) {
      out.failure = "too slow";
      return out;
    }
  }
  out.wall_s = timer.Elapsed();
  out.sim_s = steps * set.dt;
  out.ok = true;
  return out;
}

}  // namespace

Engine MujocoEngine() {
  // MuJoCo's warnings (printed, and appended to MUJOCO_LOG.TXT) are silenced: an unstable run is
  // detected from d->warning's counters and reported as "diverged".
  mju_user_warning = [](const char*) {};
  Engine e;
  e.name = std::string("MuJoCo ") + mj_versionString();
  // Semi-implicit Euler (joint damping implicit) first, then the implicit-in-velocity integrator.
  for (double dt : {20e-3, 10e-3, 5e-3, 2e-3, 1e-3, 5e-4, 2e-4, 1e-4, 5e-5, 2e-5, 1e-5})
    for (int variant : {0, 1}) e.settings.push_back(Setting{dt, 100, variant, variant == 0 ? "Euler" : "implicit"});
  e.cantilever = RunCantilever;
  e.hanging = RunHanging;
  return e;
}

}  // namespace cablepath::peers
