// Contact detection for a 60-sub-segment cable against the Viper 850's links and a few fixtures,
// for a cable lying along the arm (near) and one far from it; beside the solver's own step.
#include <benchmark/benchmark.h>

#include <memory>

#include "cable/cable.h"
#include "collision/cable_contacts.h"
#include "robot/urdf_loader.h"

namespace cablepath {
namespace {

struct Cell {
  RobotModel robot = LoadUrdf(std::string(CABLEPATH_SOURCE_DIR) + "/data/robots/viper850/viper850.urdf");
  std::shared_ptr<const CollisionWorld> world;
  std::vector<Pose> X_WL;
  Cell() {
    std::vector<Fixture> fx(3);
    fx[0] = {"pick_table", GeometryType::kBox, Vec3(0.3, 0.3, 0.12), nullptr,
             Pose{Vec3(0.5, 0, 0.06), Quat::Identity()}};
    fx[1] = {"place_table", GeometryType::kBox, Vec3(0.3, 0.3, 0.12), nullptr,
             Pose{Vec3(0.4, 0.4, 0.06), Quat::Identity()}};
    fx[2] = {"floor", GeometryType::kBox, Vec3(2, 2, 0.02), nullptr, Pose{Vec3(0, 0, -0.01), Quat::Identity()}};
    world = std::make_shared<const CollisionWorld>(&robot, fx);
    Eigen::VectorXd q(6);
    q << 0, -M_PI / 2, M_PI, 0, M_PI / 2, 0;
    X_WL = robot.ForwardKinematics(q);
  }
};

Cell& TheCell() {
  static Cell c;
  return c;
}

// near = 1: the cable hangs from the forearm's attachment frame p4 to the receptacle g6;
// near = 0: the same cable 1 m to the side of the arm.
void BM_ContactDetect(benchmark::State& st) {
  Cell& c = TheCell();
  const bool near = st.range(0) == 1;
  const Cable cable = Cable::BetweenGuides(CableProperties{}, 60, Vec3(0, 0, -9.8));
  Pose a = c.X_WL[c.robot.LinkIndex("p4")], b = c.X_WL[c.robot.LinkIndex("g6")];
  if (!near) {
    a.p.y() += 1.0;
    b.p.y() += 1.0;
  }
  ChainState s = ChainState::AtRest(cable.InitialPoses(a, b));
  CableContacts contacts(c.world, cable, ContactOptions{});
  contacts.SetLinkPoses(c.X_WL, 1e-3);
  std::vector<ContactPlane> out;
  out.reserve(1024);
  int64_t queries = 0;
  for (auto _ : st) {
    out.clear();
    contacts.Detect(cable.model(), s, out);
    queries += contacts.last_narrow_queries();
    benchmark::DoNotOptimize(out.data());
  }
  st.SetItemsProcessed(st.iterations() * 60);
  st.counters["narrow_per_step"] = static_cast<double>(queries) / st.iterations();
  st.counters["contacts"] = static_cast<double>(out.size());
  st.counters["us_per_step"] = benchmark::Counter(static_cast<double>(st.iterations()) * 1e-6,
                                                  benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_ContactDetect)->Arg(1)->Arg(0)->ArgName("near");

}  // namespace
}  // namespace cablepath
