// Contacts between a cable and obstacles: resting on a box, pushed out of a box it started inside,
// the plane of an axis inside a cylinder, a sub-segment on a face held at both ends, clearing
// everything, dragged across an edge, and determinism across threads on a box and on a mesh (FCL).
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <thread>

#include "cable/cable.h"
#include "collision/cable_contacts.h"

namespace cablepath {
namespace {

constexpr double kG = 9.8;

std::shared_ptr<const CollisionWorld> BoxWorld(const Vec3& size, const Vec3& centre) {
  Fixture box;
  box.name = "box";
  box.size = size;
  box.X_WF.p = centre;
  return std::make_shared<const CollisionWorld>(nullptr, std::vector<Fixture>{box});
}

// Deepest penetration (m, >= 0) of any sub-segment capsule into an axis-aligned box (top face).
double Penetration(const Cable& cable, const ChainState& s, double top_z, double radius) {
  double worst = 0.0;
  for (int k = 0; k < cable.sub_segments(); ++k) {
    const int b = cable.BodyOf(k);
    const Vec3 axis = s.q[b] * Vec3(0.5 * cable.properties().pitch, 0, 0);
    const double low = std::min((s.p[b] + axis).z(), (s.p[b] - axis).z()) - radius;
    worst = std::max(worst, top_z - low);
  }
  return worst;
}

// Guide frame at p with the cable axis along +x and z down (the initial curve bulges along z).
Pose Guide(const Vec3& p) { return Pose{p, Quat(Eigen::AngleAxisd(M_PI, Vec3::UnitX()))}; }
// The same with z along +y: the initial curve bulges sideways, level with the guides.
Pose SideGuide(const Vec3& p) { return Pose{p, Quat(Eigen::AngleAxisd(-M_PI / 2, Vec3::UnitX()))}; }

struct Draped {
  Cable cable;
  ChainState state;
  ChainWorkspace ws;
  StepResult last;  // the outputs of the last step
  CableContacts contacts;
  Draped(std::shared_ptr<const CollisionWorld> world, int n, const Pose& a, const Pose& b)
      : cable(Cable::BetweenGuides(CableProperties{}, n, Vec3(0, 0, -kG))),
        state(ChainState::AtRest(cable.InitialPoses(a, b))),
        ws(cable.model()),
        contacts(world, cable, ContactOptions{}) {}
  void Run(double seconds, const StepOptions& opt = StepOptions{}) {
    const int steps = static_cast<int>(std::lround(seconds / opt.dt));
    for (int k = 0; k < steps; ++k)
      ASSERT_TRUE(Step(cable.model(), state, opt, ws, last, &contacts).ok()) << state.status.message;
  }
};

TEST(Contact, CableLaidOverBoxComesToRestOnIt) {
  // A 300 mm cable between two guides 150 mm apart, 10 mm above a box top, laid out level with
  // the guides (6 mm clear of the box): it falls onto the box and rests on it.
  const double top = 0.0;
  auto world = BoxWorld(Vec3(0.3, 0.3, 0.1), Vec3(0.075, 0, top - 0.05));
  const Pose a = SideGuide(Vec3(0, 0, 0.01));
  const Pose b = SideGuide(Vec3(0.15, 0, 0.01));
  Draped d(world, 60, a, b);
  d.Run(4.0);
  const CableMetrics m = MeasureCable(d.cable, d.state, d.last);
  EXPECT_GT(m.max_impulse, 0.0);
  const double r = 0.5 * d.cable.properties().diameter;
  EXPECT_LT(Penetration(d.cable, d.state, top, r), 0.5e-3);
  // At rest the box carries part of the weight, never more than all of it (the guides carry the
  // rest through tension and bending).
  double total = 0.0;
  for (double imp : d.last.impulse) total += imp;
  const double weight_step = 0.08 * 0.3 * kG * 1e-3;  // N s per 1 ms step, whole cable
  EXPECT_GT(total, 0.05 * weight_step);
  EXPECT_LT(total, 1.0 * weight_step);
}

TEST(Contact, CableRestsOnAMeshAsOnTheSameBox) {
  // The same cell with the box given as a 12-triangle mesh (FCL's BVH path): the cable rests on it.
  const std::string path =
      (std::filesystem::temp_directory_path() / ("cablepath_cube_" + std::to_string(::getpid()) + ".obj")).string();
  {
    std::ofstream obj(path);
    for (int i = 0; i < 8; ++i)
      obj << "v " << ((i & 1) ? 0.15 : -0.15) << " " << ((i & 2) ? 0.15 : -0.15) << " " << ((i & 4) ? 0.05 : -0.05)
          << "\n";
    // Two triangles per face, outward winding (1-based indices).
    obj << "f 1 3 2\nf 2 3 4\nf 5 6 7\nf 6 8 7\nf 1 2 5\nf 2 6 5\n"
           "f 3 7 4\nf 4 7 8\nf 1 5 3\nf 3 5 7\nf 2 4 6\nf 4 8 6\n";
  }
  Fixture mesh;
  mesh.name = "mesh_box";
  mesh.type = GeometryType::kMesh;
  mesh.mesh = std::make_shared<const TriangleMesh>(LoadMesh(path));
  mesh.X_WF.p = Vec3(0.075, 0, -0.05);
  std::filesystem::remove(path);
  auto world = std::make_shared<const CollisionWorld>(nullptr, std::vector<Fixture>{mesh});
  Draped d(world, 60, SideGuide(Vec3(0, 0, 0.01)), SideGuide(Vec3(0.15, 0, 0.01)));
  d.Run(4.0);
  EXPECT_GT(MeasureCable(d.cable, d.state, d.last).max_impulse, 0.0);
  EXPECT_LT(Penetration(d.cable, d.state, 0.0, 0.5 * d.cable.properties().diameter), 0.5e-3);
  EXPECT_EQ(d.contacts.failed_queries(), 0);
}

// The cable laid out level below the top of an obstacle (its axes inside, so the contacts come
// from the deepest point of each axis, not its distance): it is pushed up out of the obstacle
// and rests on it. `inside` measures the deepest penetration of any capsule.
// Resting on it, not fallen through it: the middle sub-segment (above the obstacle's top, at
// x = 0.075) ends up above `top`.
template <typename Inside>
void CheckPushedOut(std::shared_ptr<const CollisionWorld> world, double guide_z, double top, const Inside& inside) {
  Draped d(world, 60, SideGuide(Vec3(0, 0, guide_z)), SideGuide(Vec3(0.15, 0, guide_z)));
  const double r = 0.5 * d.cable.properties().diameter;
  ASSERT_GT(inside(d.cable, d.state, r), r + 2e-3);  // started with the axes inside
  d.Run(4.0);
  EXPECT_GT(MeasureCable(d.cable, d.state, d.last).max_impulse, 0.0);
  EXPECT_LT(inside(d.cable, d.state, r), 0.5e-3);
  const Vec3 middle = d.state.p[d.cable.BodyOf(d.cable.sub_segments() / 2)];
  EXPECT_NEAR(middle.x(), 0.075, 0.01);
  EXPECT_GT(middle.z(), top);
  EXPECT_EQ(d.contacts.failed_queries(), 0);
}

TEST(Contact, CableStartedInsideABoxIsPushedOutOfIt) {
  // Box x in [0.03, 0.12] (the guides stay outside it), top at z = 6 mm; the cable 3 mm below.
  const Vec3 half(0.045, 0.15, 0.05), centre(0.075, 0, 0.006 - 0.05);
  // Penetration of a capsule: r minus its axis's signed distance from the box, sampled along it.
  auto inside = [&](const Cable& c, const ChainState& s, double r) {
    double worst = 0.0;
    for (int k = 0; k < c.sub_segments(); ++k) {
      const int b = c.BodyOf(k);
      const Vec3 half_axis = s.q[b] * Vec3(0.5 * c.properties().pitch, 0, 0);
      for (int i = 0; i <= 10; ++i) {
        const Vec3 p = (s.p[b] + (i / 5.0 - 1.0) * half_axis - centre).cwiseAbs() - half;
        const double sd = p.maxCoeff() > 0.0 ? p.cwiseMax(0.0).norm() : p.maxCoeff();
        worst = std::max(worst, r - sd);
      }
    }
    return worst;
  };
  CheckPushedOut(BoxWorld(2.0 * half, centre), 0.003, 0.006, inside);
}

TEST(Contact, AxisInsideACylinderGetsThePlaneOfItsDeepestPoint) {
  // A cylinder of radius 40 mm along y (a robot link's geometry) with its axis through
  // (0.075, y, -0.034), and one sub-segment put inside it, its axis along x from x = 0.0825 to
  // 0.0875 at z = -0.004. Expected, by hand: the deepest point of that axis is its end nearest the
  // cylinder's axis, x = 0.0825; the plane's normal points from the cylinder's axis to it; the
  // capsule's surface below it is (radius - distance + r) inside. The other end gets its plane
  // the same way.
  const double radius = 0.04;
  const Vec3 axis_point(0.075, 0, -0.034);
  RobotModel robot;
  robot.name = "one_cylinder";
  CollisionGeometry cyl;
  cyl.type = GeometryType::kCylinder;
  cyl.size = Vec3(radius, 0.3, 0);
  cyl.X_LG = Pose{axis_point, Quat(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitX()))};
  robot.links.push_back(RobotLink{"base", -1, {cyl}});
  auto world = std::make_shared<const CollisionWorld>(&robot, std::vector<Fixture>{});
  Draped d(world, 60, SideGuide(Vec3(0, 0, 0.1)), SideGuide(Vec3(0.15, 0, 0.1)));
  const int k = 30, b = d.cable.BodyOf(k);
  d.state.p[b] = Vec3(0.085, 0.0, -0.004);
  d.state.q[b] = Quat::Identity();  // the sub-segment's axis is its body x
  std::vector<ContactPlane> planes;
  d.contacts.Detect(d.cable.model(), d.state, planes);
  std::vector<const ContactPlane*> mine;
  for (const ContactPlane& c : planes)
    if (c.body == b) mine.push_back(&c);
  // Two planes: the deepest point's, then the other end's (inside too, 32.5 mm from the axis,
  // nearest to the same face, the curved one).
  ASSERT_EQ(mine.size(), 2u);
  const double r = 0.5 * d.cable.properties().diameter;
  const Vec3 ends[2] = {Vec3(0.0825, 0.0, -0.004), Vec3(0.0875, 0.0, -0.004)};
  for (int e = 0; e < 2; ++e) {
    const ContactPlane& plane = *mine[e];
    const Vec3 out = Vec3(ends[e].x() - axis_point.x(), 0.0, ends[e].z() - axis_point.z());
    EXPECT_NEAR((plane.normal - out.normalized()).norm(), 0.0, 1e-12) << e;
    EXPECT_NEAR(ContactDepth(d.state, plane), out.norm() - radius - r, 1e-12) << e;
    EXPECT_NEAR((d.state.p[b] + d.state.q[b] * plane.r_local - (ends[e] - r * out.normalized())).norm(), 0.0, 1e-12)
        << e;
  }
  EXPECT_EQ(d.contacts.failed_queries(), 0);
}

TEST(Contact, SubSegmentLyingOnAFaceGetsAPlaneAtEachEnd) {
  // One sub-segment level with a box's top, its axis 1 mm above the top plus the radius (the
  // capsule 1 mm clear, inside the 2 mm margin) or 1 mm below the top (the axis inside), tilted by
  // +-1e-4 rad: each gives a plane at each end of its axis, so the contact does not jump from one
  // end to the other as the tilt changes sign. Expected by hand: normal +z, each end's gap its
  // height above the top less the radius.
  auto world = BoxWorld(Vec3(0.3, 0.3, 0.1), Vec3(0.075, 0, -0.05));
  Draped d(world, 60, SideGuide(Vec3(0, 0, 0.1)), SideGuide(Vec3(0.15, 0, 0.1)));
  const int b = d.cable.BodyOf(30);
  const double r = 0.5 * d.cable.properties().diameter, half = 0.5 * d.cable.properties().pitch;
  for (double height : {r + 1e-3, -1e-3})
    for (double tilt : {-1e-4, 1e-4}) {
      d.state.p[b] = Vec3(0.075, 0.0, height);
      d.state.q[b] = Quat(Eigen::AngleAxisd(tilt, Vec3::UnitY()));
      std::vector<ContactPlane> planes;
      d.contacts.Detect(d.cable.model(), d.state, planes);
      std::vector<double> gaps;
      for (const ContactPlane& c : planes) {
        if (c.body != b) continue;
        EXPECT_NEAR((c.normal - Vec3::UnitZ()).norm(), 0.0, 1e-12);
        gaps.push_back(ContactDepth(d.state, c));
      }
      ASSERT_EQ(gaps.size(), 2u) << height << " " << tilt;
      std::sort(gaps.begin(), gaps.end());
      // The ends are at heights height -+ half sin(tilt).
      EXPECT_NEAR(gaps[0], height - r - half * std::sin(std::abs(tilt)), 1e-12) << height << " " << tilt;
      EXPECT_NEAR(gaps[1], height - r + half * std::sin(std::abs(tilt)), 1e-12) << height << " " << tilt;
    }
}

TEST(Contact, CableClearingEverythingHasZeroImpulse) {
  auto world = BoxWorld(Vec3(0.3, 0.2, 0.1), Vec3(0.075, 0, -0.5));
  Draped d(world, 40, Guide(Vec3(0, 0, 0.02)), Guide(Vec3(0.15, 0, 0.02)));
  double max_impulse = 0.0;
  for (int k = 0; k < 2000; ++k) {
    ASSERT_TRUE(Step(d.cable.model(), d.state, StepOptions{}, d.ws, d.last, &d.contacts).ok());
    max_impulse = std::max(max_impulse, MeasureCable(d.cable, d.state, d.last).max_impulse);
  }
  EXPECT_EQ(max_impulse, 0.0);
  EXPECT_EQ(d.contacts.last_narrow_queries(), 0);  // the broad phase leaves the far box out
}

TEST(Contact, CableDraggedAcrossEdgeDoesNotTunnel) {
  // The cable rests on a thin plate (10 mm); its guides then sweep it sideways at 0.5 m/s across the
  // plate's edge and past it. No sub-segment may ever end up below the plate's top while over it.
  const double top = 0.0, thick = 0.01;
  auto world = BoxWorld(Vec3(0.4, 0.2, thick), Vec3(0.075, 0, top - 0.5 * thick));
  Pose a = SideGuide(Vec3(0, -0.03, 0.01)), b = SideGuide(Vec3(0.15, -0.03, 0.01));
  Draped d(world, 36, a, b);
  d.Run(1.0);
  const double r = 0.5 * d.cable.properties().diameter;
  const StepOptions opt;
  double worst = 0.0;
  for (int k = 0; k < 500; ++k) {  // 0.25 m sideways in 0.5 s, past the edge at y = 0.1
    a.p.y() += 0.5 * opt.dt;
    b.p.y() += 0.5 * opt.dt;
    d.state.kinematic_target.front() = a;
    d.state.kinematic_target.back() = b;
    ASSERT_TRUE(Step(d.cable.model(), d.state, opt, d.ws, &d.contacts).ok());
    for (int s = 0; s < d.cable.sub_segments(); ++s) {
      const Vec3& p = d.state.p[d.cable.BodyOf(s)];
      if (std::abs(p.y()) < 0.1 - r && p.x() > -0.125 && p.x() < 0.275) worst = std::max(worst, top - (p.z() - r));
    }
  }
  EXPECT_LT(worst, 1e-3);
  // Past the edge it falls off (slowly: the paper's damping) and hangs below the top.
  d.Run(2.0);
  EXPECT_LT(d.state.p[d.cable.BodyOf(18)].z(), top - 0.01);
}

// A cylinder of radius r along y as a closed triangle mesh (n facets around), centred at its origin.
std::shared_ptr<const TriangleMesh> CylinderMesh(double r, double length, int n) {
  auto mesh = std::make_shared<TriangleMesh>();
  for (int side = 0; side < 2; ++side)
    for (int k = 0; k < n; ++k) {
      const double a = 2 * M_PI * (k + 0.5) / n;
      mesh->vertices.push_back(Vec3(r * std::cos(a), (side ? 0.5 : -0.5) * length, r * std::sin(a)));
    }
  mesh->vertices.push_back(Vec3(0, -0.5 * length, 0));
  mesh->vertices.push_back(Vec3(0, 0.5 * length, 0));
  for (int k = 0; k < n; ++k) {
    const int k1 = (k + 1) % n;
    // Outward winding: the sides, then the caps at -y and +y.
    mesh->triangles.push_back(Eigen::Vector3i(k, n + k, k1));
    mesh->triangles.push_back(Eigen::Vector3i(k1, n + k, n + k1));
    mesh->triangles.push_back(Eigen::Vector3i(2 * n, k, k1));
    mesh->triangles.push_back(Eigen::Vector3i(2 * n + 1, n + k1, n + k));
  }
  mesh->aabb_min = Vec3(-r, -0.5 * length, -r);
  mesh->aabb_max = Vec3(r, 0.5 * length, r);
  return mesh;
}

// That cylinder as a fixture centred at c: the cable meets slanted facets and their edges,
// through FCL's mesh (BVH) path.
std::shared_ptr<const CollisionWorld> CylinderMeshWorld(double r, double length, int n, const Vec3& c) {
  Fixture f;
  f.name = "pipe";
  f.type = GeometryType::kMesh;
  f.mesh = CylinderMesh(r, length, n);
  f.X_WF.p = c;
  return std::make_shared<const CollisionWorld>(nullptr, std::vector<Fixture>{f});
}

struct DrapedRun {
  std::vector<double> values;  // every body's position and orientation, then every impulse
  double impulse = 0;          // summed over the run, N s
  int64_t narrow_queries = 0;
  int64_t failed_queries = 0;
};

DrapedRun RunDraped(std::shared_ptr<const CollisionWorld> world) {
  Draped d(world, 30, Guide(Vec3(0, 0, 0.04)), Guide(Vec3(0.12, 0, 0.04)));
  DrapedRun out;
  for (int k = 0; k < 500; ++k) {
    Step(d.cable.model(), d.state, StepOptions{}, d.ws, d.last, &d.contacts);
    out.narrow_queries += d.contacts.last_narrow_queries();
    for (double i : d.last.impulse) out.impulse += i;
  }
  EXPECT_TRUE(d.state.status.ok()) << d.state.status.message;
  for (int i = 0; i < d.cable.model().num_bodies(); ++i) {
    out.values.insert(out.values.end(), d.state.p[i].data(), d.state.p[i].data() + 3);
    out.values.insert(out.values.end(), d.state.q[i].coeffs().data(), d.state.q[i].coeffs().data() + 4);
  }
  out.values.insert(out.values.end(), d.last.impulse.begin(), d.last.impulse.end());
  out.failed_queries = d.contacts.failed_queries();
  return out;
}

// The same draped cable run serially twice and on two threads at once: bit-identical. On a box
// (the closed-form distance) and on a mesh (FCL's GJK distance and BVH collision queries).
void ExpectDrapedRunsBitIdentical(const std::shared_ptr<const CollisionWorld>& world) {
  const DrapedRun serial_a = RunDraped(world);
  const DrapedRun serial_b = RunDraped(world);
  DrapedRun t1, t2;
  std::thread x([&] { t1 = RunDraped(world); });
  std::thread y([&] { t2 = RunDraped(world); });
  x.join();
  y.join();
  EXPECT_GT(serial_a.impulse, 0.0);  // it touched
  EXPECT_GT(serial_a.narrow_queries, 0);
  EXPECT_EQ(serial_a.failed_queries, 0);
  const size_t n = serial_a.values.size();
  for (const DrapedRun* r : std::initializer_list<const DrapedRun*>{&serial_b, &t1, &t2}) {
    ASSERT_EQ(r->values.size(), n);
    EXPECT_EQ(0, std::memcmp(serial_a.values.data(), r->values.data(), sizeof(double) * n));
    EXPECT_EQ(0, std::memcmp(&serial_a.impulse, &r->impulse, sizeof(double)));
    EXPECT_EQ(serial_a.narrow_queries, r->narrow_queries);
  }
}

TEST(Determinism, ContactResultsBitIdenticalForOneAndTwoThreads) {
  ExpectDrapedRunsBitIdentical(BoxWorld(Vec3(0.3, 0.2, 0.1), Vec3(0.06, 0, -0.05)));
}

TEST(Determinism, MeshContactResultsBitIdenticalForOneAndTwoThreads) {
  // A 24-facet pipe of radius 30 mm under the cable's middle, its top at z = 0.
  ExpectDrapedRunsBitIdentical(CylinderMeshWorld(0.03, 0.2, 24, Vec3(0.06, 0, -0.03)));
}

TEST(Determinism, ContactsMadeOnOtherThreadsLeaveAMovingMeshsBoundsAlone) {
  // FCL's CollisionObject constructor recomputes its geometry's local bounds in place
  // (computeLocalAABB: the radius passes through 0 and its square on the way), and a world's
  // geometry is shared by every thread's contacts. A pipe of 4000 facets (8002 vertices: a long
  // recomputation) on a robot's link, tilted by a milliradian (so that its world box comes from
  // that radius) and moved to its pose at every step (SetLinkPoses: its box formed again), under
  // a draped cable: the planes of 2000 steps on this thread, while another thread keeps making
  // contacts of its own, are those of contacts made alone.
  RobotModel robot;
  robot.name = "pipe_on_a_link";
  CollisionGeometry pipe;
  pipe.type = GeometryType::kMesh;
  pipe.mesh = CylinderMesh(0.03, 0.2, 4000);
  robot.links.push_back(RobotLink{"base", -1, {pipe}});
  const auto world = std::make_shared<const CollisionWorld>(&robot, std::vector<Fixture>{});
  const std::vector<Pose> X_WL{Pose{Vec3(0.06, 0, -0.03), Quat(Eigen::AngleAxisd(1e-3, Vec3::UnitX()))}};
  Draped d(world, 30, Guide(Vec3(0, 0, 0.04)), Guide(Vec3(0.12, 0, 0.04)));
  d.contacts.SetLinkPoses(X_WL, 1e-3);
  d.Run(0.3);
  auto planes = [&](CableContacts& c) {
    std::vector<ContactPlane> out;
    c.SetLinkPoses(X_WL, 1e-3);
    c.Detect(d.cable.model(), d.state, out);
    return out;
  };
  CableContacts made_alone(world, d.cable, ContactOptions{});
  const std::vector<ContactPlane> alone = planes(made_alone);
  ASSERT_FALSE(alone.empty());
  auto same = [&](const std::vector<ContactPlane>& got) {
    if (got.size() != alone.size()) return false;
    for (size_t k = 0; k < got.size(); ++k)
      if (got[k].body != alone[k].body || got[k].point != alone[k].point || got[k].normal != alone[k].normal ||
          got[k].r_local != alone[k].r_local)
        return false;
    return true;
  };
  CableContacts mine(world, d.cable, ContactOptions{});
  std::atomic<bool> stop{false};
  std::thread other([&] {
    while (!stop.load()) CableContacts(world, d.cable, ContactOptions{});
  });
  int differ = 0;
  for (int k = 0; k < 2000; ++k) differ += !same(planes(mine));
  stop = true;
  other.join();
  EXPECT_EQ(differ, 0) << "of 2000 steps";
}

}  // namespace
}  // namespace cablepath
