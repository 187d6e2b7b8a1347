// Bullet (Debian's libbullet, double precision) on the two scenes.
//
// The paper's model is PhysX's: rigid bodies in maximal coordinates joined by D6 joints whose six
// axes are springs, solved by the engine's iterative (PGS) constraint solver. Bullet's analogue is
// btGeneric6DofSpring2Constraint between btRigidBody sub-segments, solved by its sequential
// impulse (PGS) solver; that is what is built here. (Bullet's Featherstone btMultiBody is a
// reduced-coordinate chain like MuJoCo's, already covered by MuJoCo.)
//
// The springs: btGeneric6DofSpring2Constraint's own spring rows are explicit (force from the
// start-of-step state, or clamped to m / (16 dt^2) when `limitIfNeeded`); with the paper's
// damping of 5e-2 N m s/rad on a sub-segment of 5e-9 kg m^2 an explicit damper needs
// dt < 1e-7 s, and the clamped spring is 200 times softer than kappa_theta at 1 ms. So every axis
// is a locked row (lower = upper = 0) made compliant by ERP and CFM, the implicit spring-damper of
// ODE and of PhysX's drives: ERP = h k / (h k + c), CFM = 1 / (h (h k + c)) in impulse units.
// Bullet scales a row's CFM by the row's own effective mass (it solves
// (J W J^T + diag(A_i cfm_i)) P = ...), so the subclass below sets cfm_i = CFM / A_i per row, with
// A_i = J_i W J_i^T from the row's Jacobian, every step.
#include <btBulletDynamicsCommon.h>

#include <chrono>
#include <cmath>
#include <memory>
#include <vector>

#include "bench/peers/scene.h"

namespace cablepath::peers {
namespace {

btVector3 Bt(const Vec3& v) { return btVector3(v.x(), v.y(), v.z()); }
Vec3 Ei(const btVector3& v) { return Vec3(v.x(), v.y(), v.z()); }
btTransform Bt(const Pose& p) { return btTransform(btQuaternion(p.q.x(), p.q.y(), p.q.z(), p.q.w()), Bt(p.p)); }

// A 6-DoF joint whose six locked rows are Eq. 1's springs and dampers (implicit, see above).
class SpringJoint : public btGeneric6DofSpring2Constraint {
 public:
  SpringJoint(btRigidBody& a, btRigidBody& b, const btTransform& fa, const btTransform& fb, const JointConstants& j,
              double h)
      : btGeneric6DofSpring2Constraint(a, b, fa, fb, RO_XYZ) {
    // Rows in the order getInfo2 emits them: angular x, y, z, then linear x, y, z.
    const double k[6] = {j.k_twist, j.k_bend, j.k_bend, j.k_lin, j.k_lin, j.k_lin};
    const double c[6] = {j.c_rot, j.c_rot, j.c_rot, j.c_lin, j.c_lin, j.c_lin};
    for (int r = 0; r < 6; ++r) {
      const int axis = r < 3 ? r + 3 : r - 3;  // Bullet's axis index: 0-2 linear, 3-5 angular
      setLimit(axis, 0, 0);
      setParam(BT_CONSTRAINT_STOP_ERP, h * k[r] / (h * k[r] + c[r]), axis);
      cfm_[r] = 1.0 / (h * (h * k[r] + c[r]));
    }
  }
  void getInfo2(btConstraintInfo2* info) override {
    btGeneric6DofSpring2Constraint::getInfo2(info);
    const btRigidBody& a = getRigidBodyA();
    const btRigidBody& b = getRigidBodyB();
    for (int r = 0; r < 6; ++r) {
      const int s = r * info->rowskip;
      const btVector3 la(info->m_J1linearAxis[s], info->m_J1linearAxis[s + 1], info->m_J1linearAxis[s + 2]);
      const btVector3 aa(info->m_J1angularAxis[s], info->m_J1angularAxis[s + 1], info->m_J1angularAxis[s + 2]);
      const btVector3 lb(info->m_J2linearAxis[s], info->m_J2linearAxis[s + 1], info->m_J2linearAxis[s + 2]);
      const btVector3 ab(info->m_J2angularAxis[s], info->m_J2angularAxis[s + 1], info->m_J2angularAxis[s + 2]);
      const double A = a.getInvMass() * la.length2() + aa.dot(a.getInvInertiaTensorWorld() * aa) +
                       b.getInvMass() * lb.length2() + ab.dot(b.getInvInertiaTensorWorld() * ab);
      info->cfm[s] = cfm_[r] / A;
    }
  }

 private:
  double cfm_[6];
};

// A Bullet world with the cable's bodies and joints.
struct World {
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher{&config};
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btDiscreteDynamicsWorld world{&dispatcher, &broadphase, &solver, &config};
  btSphereShape shape{0.004};
  std::vector<std::unique_ptr<btRigidBody>> bodies;
  std::vector<std::unique_ptr<SpringJoint>> joints;

  World(double gravity, int iterations) {
    world.setGravity(btVector3(0, 0, -gravity));
    world.getSolverInfo().m_numIterations = iterations;
  }
  ~World() {
    for (auto& j : joints) world.removeConstraint(j.get());
    for (auto& b : bodies) world.removeRigidBody(b.get());
  }
  // mass 0: static (or kinematic with `kinematic`).
  btRigidBody* Add(double mass, const Vec3& inertia, const Pose& pose, bool kinematic = false) {
    btRigidBody::btRigidBodyConstructionInfo ci(mass, nullptr, &shape, Bt(inertia));
    ci.m_startWorldTransform = Bt(pose);
    auto b = std::make_unique<btRigidBody>(ci);
    if (kinematic) b->setCollisionFlags(b->getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
    b->setActivationState(DISABLE_DEACTIVATION);
    world.addRigidBody(b.get(), 1, 0);  // no collisions: the scenes have no contact
    bodies.push_back(std::move(b));
    return bodies.back().get();
  }
  void Join(btRigidBody* a, btRigidBody* b, const Vec3& anchor_a, const Vec3& anchor_b, const JointConstants& j,
            double h) {
    btTransform fa, fb;
    fa.setIdentity();
    fb.setIdentity();
    fa.setOrigin(Bt(anchor_a));
    fb.setOrigin(Bt(anchor_b));
    joints.push_back(std::make_unique<SpringJoint>(*a, *b, fa, fb, j, h));
    world.addConstraint(joints.back().get(), true);
  }
};

bool Finite(const btRigidBody* b) {
  const btVector3 p = b->getCenterOfMassPosition();
  return std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z()) && p.length() < 100.0;
}

// Bodies: clamp/guide A, S sub-segments at `poses[1..S]`, optionally guide B (kinematic).
std::vector<btRigidBody*> Build(World& w, const CableProperties& p, const std::vector<Pose>& poses, bool guide_b,
                                double h_step) {
  const double h = p.pitch;
  std::vector<btRigidBody*> b;
  b.push_back(w.Add(0.0, Vec3::Zero(), poses[0]));
  for (int k = 0; k < kSubSegments; ++k) {
    b.push_back(w.Add(SubMass(p), SubInertia(p), poses[k + 1]));
    const Vec3 anchor_a = k == 0 ? Vec3::Zero() : Vec3(0.5 * h, 0, 0);
    w.Join(b[k], b[k + 1], anchor_a, Vec3(-0.5 * h, 0, 0), Joint(p, k == 0), h_step);
  }
  if (guide_b) {
    b.push_back(w.Add(0.0, Vec3::Zero(), poses[kSubSegments + 1], true));
    w.Join(b[kSubSegments], b[kSubSegments + 1], Vec3(0.5 * h, 0, 0), Vec3::Zero(), Joint(p, true), h_step);
  }
  return b;
}

Outcome RunCantilever(const CantileverScene& sc, const Setting& set, double cap) {
  World w(sc.gravity, set.iterations);
  std::vector<Pose> poses(kSubSegments + 1);
  for (int k = 0; k < kSubSegments; ++k) poses[k + 1].p = Vec3((k + 0.5) * sc.props.pitch, 0, 0);
  const std::vector<btRigidBody*> b = Build(w, sc.props, poses, false, set.dt);
  const long steps = std::lround(sc.duration / set.dt);
  Outcome out;
  const LoopTimer timer;
  for (long i = 0; i < steps; ++i) {
    w.world.stepSimulation(set.dt, 0);
    if ((i & 255) == 255) {
      if (!Finite(b[kSubSegments])) {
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
  if (!Finite(b[kSubSegments])) {
    out.failure = "diverged";
    return out;
  }
  out.tip = Ei(b[kSubSegments]->getCenterOfMassTransform() * btVector3(0.5 * sc.props.pitch, 0, 0));
  out.ok = true;
  return out;
}

Outcome RunHanging(const HangingScene& sc, const Setting& set, double cap) {
  World w(sc.gravity, set.iterations);
  const std::vector<btRigidBody*> b = Build(w, sc.props, sc.start, true, set.dt);
  btRigidBody* guide_b = b.back();
  const long steps = std::lround(sc.duration() / set.dt);
  const long per_sample = std::lround(sc.sample_dt / set.dt);
  Outcome out;
  const LoopTimer timer;
  for (long i = 0; i < steps; ++i) {
    // The kinematic guide's velocity is Bullet's (new - old pose) / dt (saveKinematicState).
    guide_b->setWorldTransform(Bt(sc.GuideB((i + 1) * set.dt)));
    w.world.stepSimulation(set.dt, 0);
    if ((i + 1) % per_sample == 0) {
      if (!Finite(b[kSubSegments])) {
        out.failure = "diverged";
        return out;
      }
      std::vector<Vec3> c(kSubSegments);
      for (int k = 0; k < kSubSegments; ++k) c[k] = Ei(b[k + 1]->getCenterOfMassPosition());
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

Engine BulletEngine() {
  Engine e;
  e.name = "Bullet " + std::to_string(btGetVersion() / 100) + "." + std::to_string(btGetVersion() % 100);
  const double dts[] = {20e-3, 10e-3, 5e-3, 2e-3, 1e-3, 5e-4, 2e-4, 1e-4, 5e-5, 2e-5, 1e-5};
  // PGS needs about N^2 iterations on a stiff chain of N bodies (measured: 2 and 5 sub-segments
  // converge to cablepath's statics at 1000 iterations, 60 do not at 30 000).
  const int iters[] = {10, 30, 100, 300, 1000, 3000, 10000, 30000};
  // Cheapest first: by iterations per simulated second.
  for (double dt : dts)
    for (int it : iters) e.settings.push_back(Setting{dt, it, 0, "6Dof2 ERP/CFM, PGS"});
  std::stable_sort(e.settings.begin(), e.settings.end(),
                   [](const Setting& a, const Setting& b) { return a.iterations / a.dt < b.iterations / b.dt; });
  e.cantilever = RunCantilever;
  e.hanging = RunHanging;
  return e;
}

}  // namespace cablepath::peers
