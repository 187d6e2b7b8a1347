// The step's per-body stages on the arrays (engine/body_stages.h, engine/contact_pass.h) against
// the stages they stand for: engine/math.h's quaternion helpers and engine/solver.cpp's Predict,
// UpdateVelocities, CheckState and SolveContacts on a ChainState. The reference is the Eigen form; the arrays' form must give its bits
// exactly (memcmp), for one chain (double) and for four lanes (Pack), each lane its own input.
#include "engine/body_stages.h"
#include "engine/contact_pass.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "engine/chain.h"
#include "engine/math.h"
#include "engine/scratch.h"
#include "engine/stages.h"

#pragma GCC diagnostic ignored "-Wpsabi"  // Packs by value in the test's own helpers

namespace cablepath {
namespace {

using internal::Array;
using internal::ContactLambda;
using internal::CoreArrays;
using lanes::Pack;

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// Random unit quaternions, rotation vectors over many scales, positions and velocities.
struct Sampler {
  std::mt19937_64 rng{20261215};
  std::uniform_real_distribution<double> u{-1.0, 1.0};
  Quat Rotation() {
    Quat q(u(rng), u(rng), u(rng), u(rng));
    q.normalize();
    return q;
  }
  Vec3 Vector(double scale) { return scale * Vec3(u(rng), u(rng), u(rng)); }
  double Scale() { return std::pow(10.0, -6.0 + 6.0 * (0.5 + 0.5 * u(rng))); }  // 1e-6 .. 1
};

std::array<double, 4> Coeffs(const Quat& q) { return {q.x(), q.y(), q.z(), q.w()}; }

TEST(BodyStages, QuaternionProductRotationAndDeltaGiveEigensBits) {
  Sampler s;
  for (int trial = 0; trial < 2000; ++trial) {
    // Four inputs, one per lane; the double form on lane 0's.
    Quat a[4], b[4];
    Vec3 dtheta[4];
    std::array<Pack, 4> pa, pb, pq;
    Pack pd[3];
    for (int l = 0; l < 4; ++l) {
      a[l] = s.Rotation();
      b[l] = s.Rotation();
      dtheta[l] = s.Vector(s.Scale());
      for (int k = 0; k < 4; ++k) {
        pa[k][l] = Coeffs(a[l])[k];
        pb[k][l] = Coeffs(b[l])[k];
      }
      for (int k = 0; k < 3; ++k) pd[k][l] = dtheta[l][k];
    }
    const std::array<Pack, 4> prod = internal::bodies::EigenQuatMul(pa, pb);
    pq = pb;
    internal::bodies::ApplyRotation(pq, pd);
    // RotationDelta(a, b): 2 vec(a b^*) the short way.
    const std::array<Pack, 4> delta = internal::core::ShortWay(
        internal::bodies::EigenQuatMul(pa, internal::core::Conj(pb)));
    for (int l = 0; l < 4; ++l) {
      const std::string what = "trial " + std::to_string(trial) + ", lane " + std::to_string(l);
      const Quat ref_prod = a[l] * b[l];
      Quat ref_rot = b[l];
      ApplyRotation(ref_rot, dtheta[l]);
      const Vec3 ref_delta = RotationDelta(a[l], b[l]);
      for (int k = 0; k < 4; ++k) {
        ASSERT_TRUE(SameBits(prod[k][l], Coeffs(ref_prod)[k])) << what << ", product " << k;
        ASSERT_TRUE(SameBits(pq[k][l], Coeffs(ref_rot)[k])) << what << ", rotated " << k;
      }
      for (int k = 0; k < 3; ++k) ASSERT_TRUE(SameBits(2.0 * delta[k][l], ref_delta[k])) << what << ", delta " << k;
    }
    // One chain: the same helpers over double.
    std::array<double, 4> q1 = Coeffs(b[0]);
    const double d1[3] = {dtheta[0][0], dtheta[0][1], dtheta[0][2]};
    internal::bodies::ApplyRotation(q1, d1);
    Quat ref = b[0];
    ApplyRotation(ref, dtheta[0]);
    for (int k = 0; k < 4; ++k) ASSERT_TRUE(SameBits(q1[k], Coeffs(ref)[k])) << "trial " << trial << ", double " << k;
  }
}

// A hanging rope: a clamp (kinematic), free bodies with a tip force (no torque: on its centre).
ChainModel Rope(int n) {
  std::vector<BodySpec> bodies(n + 1);
  bodies[0].kinematic = true;
  for (int i = 1; i <= n; ++i) {
    bodies[i].mass = 4e-4 * (1.0 + 0.01 * i);
    bodies[i].inertia = Vec3(3e-9, 1e-8, 1e-8);
  }
  bodies[n].force = Vec3(0.001, -0.002, -0.01);
  std::vector<JointSpec> joints(n);
  for (auto& j : joints) {
    j.anchor_a = Vec3(0.0025, 0, 0);
    j.anchor_b = Vec3(-0.0025, 0, 0);
    j.stiffness << 1e7, 1e7, 1e7, 1.5, 7.1e-2, 7.1e-2;
    j.damping << 5e2, 5e2, 5e2, 5e-2, 5e-2, 5e-2;
  }
  joints[0].anchor_a = Vec3::Zero();
  return ChainModel(bodies, joints, Vec3(0, 0, -9.8));
}

ChainState RandomState(int nb, Sampler& s) {
  ChainState st = ChainState::AtRest(std::vector<Pose>(nb));
  for (int i = 0; i < nb; ++i) {
    st.p[i] = s.Vector(0.5);
    st.q[i] = s.Rotation();
    st.v[i] = s.Vector(s.Scale());
    st.w[i] = s.Vector(10.0 * s.Scale());
  }
  return st;
}

template <class V>
void Load(const ChainState& s, CoreArrays<V>& ca, int l) {
  for (size_t i = 0; i < s.p.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      lanes::Put(ca.p[i][k], l, s.p[i][k]);
      lanes::Put(ca.v[i][k], l, s.v[i][k]);
      lanes::Put(ca.w[i][k], l, s.w[i][k]);
    }
    for (int k = 0; k < 4; ++k) lanes::Put(ca.q[i][k], l, s.q[i].coeffs()[k]);
  }
}

// Lane l of the arrays is the state `s` (p, q, v, w) and the poses before (p_prev, q_prev).
template <class V>
void ExpectLaneIs(const ChainModel& m, const CoreArrays<V>& ca, int l, const ChainState& s, const internal::Scratch& ws,
                  const std::string& what) {
  for (int i = 0; i < m.num_bodies(); ++i) {
    for (int k = 0; k < 3; ++k) {
      EXPECT_TRUE(SameBits(lanes::Get(ca.p[i][k], l), s.p[i][k])) << what << ", p body " << i;
      EXPECT_TRUE(SameBits(lanes::Get(ca.v[i][k], l), s.v[i][k])) << what << ", v body " << i;
      EXPECT_TRUE(SameBits(lanes::Get(ca.w[i][k], l), s.w[i][k])) << what << ", w body " << i;
      EXPECT_TRUE(SameBits(lanes::Get(ca.p_prev[i][k], l), ws.p_prev[i][k])) << what << ", p_prev body " << i;
    }
    for (int k = 0; k < 4; ++k) {
      EXPECT_TRUE(SameBits(lanes::Get(ca.q[i][k], l), s.q[i].coeffs()[k])) << what << ", q body " << i;
      EXPECT_TRUE(SameBits(lanes::Get(ca.q_prev[i][k], l), ws.q_prev[i].coeffs()[k])) << what << ", q_prev " << i;
    }
  }
}

// Predict then (the poses moved as a joint solve would) Velocities, on four lanes and on one
// chain, against the stages on each ChainState. The kinematic clamp keeps its pose in the arrays
// (the step writes its prescribed one); the reference's is set to the same.
TEST(BodyStages, PredictAndVelocitiesGiveTheStagesBits) {
  const ChainModel m = Rope(24);
  const int nb = m.num_bodies();
  const double h = 1e-3;
  Sampler s;
  CoreArrays<Pack> ca(nb, m.num_joints());
  CoreArrays<double> one(nb, m.num_joints());
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<ChainState> ref;
    std::vector<internal::Scratch> ws;
    for (int l = 0; l < 4; ++l) {
      ref.push_back(RandomState(nb, s));
      ws.emplace_back(m);
      Load(ref[l], ca, l);
      for (int i = 0; i < nb; ++i) ws[l].kin_start[i] = Pose{ref[l].p[i], ref[l].q[i]};
      ref[l].kinematic_target = std::vector<Pose>(ws[l].kin_start.begin(), ws[l].kin_start.end());
    }
    Load(ref[0], one, 0);
    internal::bodies::Predict(m, ca, h);
    internal::bodies::Predict(m, one, h);
    for (int l = 0; l < 4; ++l) {
      stages::Predict(m, ref[l], ws[l], h, 1.0);
      ref[l].p[0] = ws[l].kin_start[0].p;
      ref[l].q[0] = ws[l].kin_start[0].q;
    }
    for (int l = 0; l < 4; ++l) ExpectLaneIs(m, ca, l, ref[l], ws[l], "predict, lane " + std::to_string(l));
    ExpectLaneIs(m, one, 0, ref[0], ws[0], "predict, one chain");
    // The poses moved (as by the joint solve), then the velocities.
    for (int l = 0; l < 4; ++l)
      for (int i = 1; i < nb; ++i) {
        ref[l].p[i] += s.Vector(1e-4);
        ApplyRotation(ref[l].q[i], s.Vector(1e-2));
      }
    for (int l = 0; l < 4; ++l) Load(ref[l], ca, l);
    Load(ref[0], one, 0);
    internal::bodies::Velocities(m, ca, h);
    internal::bodies::Velocities(m, one, h);
    for (int l = 0; l < 4; ++l) stages::UpdateVelocities(m, ref[l], ws[l], h);
    for (int l = 0; l < 4; ++l) ExpectLaneIs(m, ca, l, ref[l], ws[l], "velocities, lane " + std::to_string(l));
    ExpectLaneIs(m, one, 0, ref[0], ws[0], "velocities, one chain");
    if (HasFailure()) return;
  }
}

// Every lane CheckState would stop is marked (a NaN, an infinity, a speed or a distance just past
// its bound), and a lane clearly inside its bounds is not.
TEST(BodyStages, UncheckedMarksEveryLaneTheCheckWouldStop) {
  const ChainModel m = Rope(8);
  const int nb = m.num_bodies();
  StepOptions o;
  o.max_speed = 50.0;
  o.max_distance = 20.0;
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  Sampler s;
  // Cases: lane 0 inside its bounds; then one value made bad in one body.
  auto variant = [&](int c, ChainState& st) {
    const int i = 1 + c % (nb - 1);
    const double over = 1.0 + 1e-12;
    switch (c % 6) {
      case 0:
        st.v[i] = Vec3(o.max_speed * over, 0, 0);
        break;
      case 1:
        st.p[i] = Vec3(0, 0, -o.max_distance * over);
        break;
      case 2:
        st.q[i].coeffs()[c % 4] = nan;
        break;
      case 3:
        st.w[i][c % 3] = inf;
        break;
      case 4:
        st.v[i] = Vec3(0, o.max_speed * (1.0 - 1e-6), 0);
        break;  // inside
      default:
        st.p[i][c % 3] = -inf;
        break;
    }
  };
  for (int c = 0; c < 24; ++c) {
    CoreArrays<Pack> ca(nb, m.num_joints());
    std::vector<ChainState> st;
    for (int l = 0; l < 4; ++l) {
      ChainState x = ChainState::AtRest(std::vector<Pose>(nb));
      for (int i = 0; i < nb; ++i) x.p[i] = s.Vector(1.0), x.v[i] = s.Vector(1.0), x.w[i] = s.Vector(1.0);
      if (l == c % 4) variant(c, x);
      st.push_back(x);
      Load(x, ca, l);
    }
    const lanes::PackMask marked = internal::bodies::Unchecked(m, ca, o.max_speed, o.max_distance);
    // One chain: the case's state alone.
    CoreArrays<double> one(nb, m.num_joints());
    Load(st[c % 4], one, 0);
    EXPECT_EQ(internal::bodies::Unchecked(m, one, o.max_speed, o.max_distance), c % 6 != 4) << "case " << c;
    for (int l = 0; l < 4; ++l) {
      ChainState checked = st[l];
      stages::CheckState(m, checked, o);
      const std::string what = "case " + std::to_string(c) + ", lane " + std::to_string(l);
      if (!checked.status.ok()) {
        EXPECT_TRUE(lanes::Holds(marked, l)) << what << ": " << checked.status.message;
      }
      if (l == c % 4 && c % 6 != 4) {
        EXPECT_FALSE(checked.status.ok()) << what;  // the case is a bad one
      }
      if (l != c % 4 || c % 6 == 4) {
        EXPECT_TRUE(checked.status.ok()) << what << ": " << checked.status.message;
        EXPECT_FALSE(lanes::Holds(marked, l)) << what;
      }
    }
  }
}

// The helpers that give Eigen's bits without Eigen's types, on this build's own target: EigenSum3
// (a 3-vector's dot product and squared norm) for doubles and packs, and the contact pass's
// cross product, quaternion rotation and matrix-vector product, each lane its own input, against
// Eigen's by memcmp. A build whose Eigen sums in another order fails here.
TEST(BodyStages, EigenOrderHelpersGiveEigensBits) {
  Sampler s;
  namespace c = internal::contacts;
  for (int trial = 0; trial < 2000; ++trial) {
    Vec3 a[4], b[4];
    Quat q[4];
    Mat3 m[4];
    c::P3 pa, pb;
    c::P4 pq;
    std::array<Pack, 9> pm;
    for (int l = 0; l < 4; ++l) {
      a[l] = s.Vector(s.Scale());
      b[l] = s.Vector(s.Scale());
      q[l] = s.Rotation();
      for (int r = 0; r < 3; ++r)
        for (int k = 0; k <= r; ++k) m[l](r, k) = m[l](k, r) = s.u(s.rng) * s.Scale();
      for (int k = 0; k < 3; ++k) {
        pa[k][l] = a[l][k];
        pb[k][l] = b[l][k];
      }
      for (int k = 0; k < 4; ++k) pq[k][l] = Coeffs(q[l])[k];
      for (int k = 0; k < 9; ++k) pm[k][l] = m[l](k / 3, k % 3);
    }
    const double d0 = EigenSum3(a[0].x() * b[0].x(), a[0].y() * b[0].y(), a[0].z() * b[0].z());
    const double n0 = EigenSum3(a[0].x() * a[0].x(), a[0].y() * a[0].y(), a[0].z() * a[0].z());
    ASSERT_TRUE(SameBits(d0, a[0].dot(b[0]))) << "trial " << trial;
    ASSERT_TRUE(SameBits(n0, a[0].squaredNorm())) << "trial " << trial;
    const Pack dot = c::EigenDot(pa, pb);
    const c::P3 cross = c::Cross(pa, pb), rot = c::EigenRotate(pq, pa), mv = c::EigenMulVec(pm, pa);
    for (int l = 0; l < 4; ++l) {
      ASSERT_TRUE(SameBits(dot[l], a[l].dot(b[l]))) << "trial " << trial << ", lane " << l;
      const Vec3 want_cross = a[l].cross(b[l]), want_rot = q[l] * a[l], want_mv = m[l] * a[l];
      for (int k = 0; k < 3; ++k) {
        ASSERT_TRUE(SameBits(cross[k][l], want_cross[k])) << "trial " << trial << ", lane " << l;
        ASSERT_TRUE(SameBits(rot[k][l], want_rot[k])) << "trial " << trial << ", lane " << l;
        ASSERT_TRUE(SameBits(mv[k][l], want_mv[k])) << "trial " << trial << ", lane " << l << ", row " << k;
      }
    }
  }
}

// The contact pass on the arrays (engine/contact_pass.h: four contacts on four bodies at once)
// against SolveContacts on the ChainState, over three passes in a row (the multipliers carried),
// for one chain (double) and for lane `l` of four (the other lanes other chains'). Contacts: up to
// 40, several on one body, penetrating or within a margin, with and without friction, the
// multipliers zero or left from earlier iterations, moving obstacles, and the push limit reached.
TEST(BodyStages, ContactPassGivesSolveContactsBits) {
  const ChainModel m = Rope(12);
  const int nb = m.num_bodies();
  const double h = 1e-3, max_push = 2e-5;
  Sampler s;
  std::uniform_int_distribution<int> body(1, nb - 1), count(0, 40), coin(0, 3);
  int pushed = 0, grouped = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const int l = trial % 4;
    ChainState ref = RandomState(nb, s);
    internal::Scratch ws(m);
    CoreArrays<Pack> ca(nb, m.num_joints());
    CoreArrays<double> one(nb, m.num_joints());
    for (int other = 0; other < 4; ++other) Load(RandomState(nb, s), ca, other);
    for (int i = 0; i < nb; ++i) {
      ws.p_prev[i] = ref.p[i] - s.Vector(1e-4);
      ws.q_prev[i] = ref.q[i];
      ApplyRotation(ws.q_prev[i], s.Vector(1e-2));
      // A symmetric positive definite inverse inertia, as the joint solve forms it.
      Mat3 a = Mat3::Zero();
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c <= r; ++c) a(r, c) = a(c, r) = (r == c ? 2e8 : 0.0) + 5e7 * s.u(s.rng);
      ws.inv_inertia_world[i] = a;
    }
    Load(ref, ca, l);
    Load(ref, one, 0);
    for (int i = 0; i < nb; ++i) {
      for (int k = 0; k < 3; ++k) {
        lanes::Put(ca.p_prev[i][k], l, ws.p_prev[i][k]);
        lanes::Put(one.p_prev[i][k], 0, ws.p_prev[i][k]);
      }
      for (int k = 0; k < 4; ++k) {
        lanes::Put(ca.q_prev[i][k], l, ws.q_prev[i].coeffs()[k]);
        lanes::Put(one.q_prev[i][k], 0, ws.q_prev[i].coeffs()[k]);
      }
      for (int k = 0; k < 9; ++k) {
        lanes::Put(ca.inv_inertia[i][k], l, ws.inv_inertia_world[i](k / 3, k % 3));
        lanes::Put(one.inv_inertia[i][k], 0, ws.inv_inertia_world[i](k / 3, k % 3));
      }
    }
    const int n = count(s.rng);
    ws.contacts.clear();
    ws.contact_lambda.clear();
    for (int k = 0; k < n; ++k) {
      ContactPlane c;
      c.body = coin(s.rng) == 0 && k > 0 ? ws.contacts[k - 1].body : body(s.rng);
      c.r_local = Vec3((coin(s.rng) % 2 ? 0.0025 : -0.0025), 0.001 * s.u(s.rng), 0.001 * s.u(s.rng));
      c.normal = s.Vector(1.0).normalized();
      const Vec3 x = ref.p[c.body] + ref.q[c.body] * c.r_local;
      c.point = x - (1e-4 * s.u(s.rng)) * c.normal;  // depth -1e-4 .. 1e-4
      if (coin(s.rng) == 0) c.obstacle_velocity = s.Vector(0.05);
      c.friction = coin(s.rng) == 0 ? 0.0 : 0.3;
      ws.contacts.push_back(c);
      ContactLambda lam;
      if (coin(s.rng) == 0) lam = {1e-9 * (1.0 + s.u(s.rng)), 1e-10 * (1.0 + s.u(s.rng))};
      ws.contact_lambda.push_back(lam);
    }
    std::vector<ContactLambda> lam_pack = ws.contact_lambda, lam_one = ws.contact_lambda;
    std::vector<internal::contacts::Group> groups;
    std::vector<int> last;
    internal::contacts::Schedule(ws.contacts, nb, groups, last);
    grouped += static_cast<int>(groups.size()) < n;
    // The other lanes' poses, which the pass must leave as they are.
    const Array<std::array<Pack, 3>> other_p = ca.p;
    const Array<std::array<Pack, 4>> other_q = ca.q;
    for (int pass = 0; pass < 3; ++pass) {
      const bool want = stages::SolveContacts(m, ref, ws, h, max_push);
      const bool got_pack = internal::contacts::Pass(m, ca, l, ws.contacts, lam_pack, groups, h, max_push);
      const bool got_one = internal::contacts::Pass(m, one, 0, ws.contacts, lam_one, groups, h, max_push);
      pushed += want;
      const std::string what = "trial " + std::to_string(trial) + ", pass " + std::to_string(pass);
      EXPECT_EQ(got_pack, want) << what;
      EXPECT_EQ(got_one, want) << what;
      ExpectLaneIs(m, ca, l, ref, ws, what + ", lane " + std::to_string(l));
      ExpectLaneIs(m, one, 0, ref, ws, what + ", one chain");
      for (int k = 0; k < n; ++k) {
        EXPECT_TRUE(SameBits(lam_pack[k].n, ws.contact_lambda[k].n) && SameBits(lam_pack[k].t, ws.contact_lambda[k].t))
            << what << ", contact " << k;
        EXPECT_TRUE(SameBits(lam_one[k].n, ws.contact_lambda[k].n) && SameBits(lam_one[k].t, ws.contact_lambda[k].t))
            << what << ", contact " << k << ", one chain";
      }
      for (int i = 0; i < nb; ++i)
        for (int other = 0; other < 4; ++other) {
          if (other == l) continue;
          for (int k = 0; k < 3; ++k) EXPECT_TRUE(SameBits(ca.p[i][k][other], other_p[i][k][other])) << what;
          for (int k = 0; k < 4; ++k) EXPECT_TRUE(SameBits(ca.q[i][k][other], other_q[i][k][other])) << what;
        }
      if (HasFailure()) return;
    }
  }
  EXPECT_GT(pushed, 300);
  EXPECT_GT(grouped, 200);
}

// Schedule: every contact once, at most four per group on four different bodies (the unused
// slots last), and each body's contacts in their order in later and later groups.
TEST(BodyStages, ContactScheduleKeepsEachBodysOrder) {
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    const int nb = 1 + static_cast<int>(rng() % 30);
    std::vector<ContactPlane> planes(rng() % 120);
    for (ContactPlane& c : planes) c.body = static_cast<int>(rng() % nb);
    std::vector<internal::contacts::Group> groups;
    std::vector<int> last;
    internal::contacts::Schedule(planes, nb, groups, last);
    std::vector<int> group_of(planes.size(), -1);
    for (size_t g = 0; g < groups.size(); ++g) {
      std::vector<int> bodies;
      bool open = false;  // an unused slot seen: every later one is unused too
      for (int k : groups[g]) {
        if (k < 0) {
          open = true;
          continue;
        }
        ASSERT_FALSE(open) << "group " << g << ": a contact after an unused slot";
        ASSERT_EQ(group_of[k], -1) << "contact " << k << " twice";
        group_of[k] = static_cast<int>(g);
        for (int b : bodies) ASSERT_NE(b, planes[k].body) << "group " << g;
        bodies.push_back(planes[k].body);
      }
      ASSERT_FALSE(bodies.empty()) << "empty group " << g;
    }
    for (size_t k = 0; k < planes.size(); ++k) {
      ASSERT_GE(group_of[k], 0) << "contact " << k << " left out";
      for (size_t e = 0; e < k; ++e) {
        if (planes[e].body != planes[k].body) continue;
        ASSERT_LT(group_of[e], group_of[k]) << k << " after " << e;
      }
    }
  }
}

}  // namespace
}  // namespace cablepath
