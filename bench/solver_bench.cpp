// The cable solver's cost: one 1 ms step of a hanging cable, and settling a cantilever, for 20, 60
// and 200 sub-segments. Items are sub-segment-steps.
#include <benchmark/benchmark.h>

#include "cable/cable.h"
#include "engine/equilibrium.h"
#include "engine/settle.h"

namespace cablepath {
namespace {

// A cable between two guides, warmed up for 0.2 s so that the step sees a sagging, moving cable.
struct HangingCable {
  explicit HangingCable(int n)
      : seg(Cable::BetweenGuides(CableProperties{}, n, Vec3(0, 0, -9.8))),
        state(ChainState::AtRest(seg.InitialPoses(Pose{}, Pose{Vec3(0.7 * n * 0.005, 0, 0), Quat::Identity()}))),
        ws(seg.model()) {
    for (int k = 0; k < 200; ++k) Step(seg.model(), state, opt, ws);
  }
  Cable seg;
  ChainState state;
  ChainWorkspace ws;
  StepOptions opt;
};

void BM_Step(benchmark::State& st) {
  const int n = static_cast<int>(st.range(0));
  HangingCable c(n);
  const ChainState start = c.state;
  int64_t k = 0;
  for (auto _ : st) {
    // Restore the warmed-up state every 1000 steps so that all batches measure the same motion.
    if (++k % 1000 == 0) c.state = start;
    Step(c.seg.model(), c.state, c.opt, c.ws);
    benchmark::DoNotOptimize(c.state.p.data());
  }
  st.SetItemsProcessed(st.iterations() * n);
  st.counters["us_per_step"] = benchmark::Counter(static_cast<double>(st.iterations()) * 1e-6,
                                                  benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_Step)->Arg(20)->Arg(60)->Arg(200);

// Four such cables stepped together (StepBatch: one per SIMD lane), the same motion each. Time and
// items per cable-step: us_per_step is one cable's share of a batch step, to set against BM_Step.
void BM_StepBatch(benchmark::State& st) {
  const int n = static_cast<int>(st.range(0));
  HangingCable c(n);
  std::vector<ChainState> states(kBatchLanes, c.state);
  const std::vector<ChainState> start = states;
  std::vector<ChainState*> ptrs;
  for (ChainState& s : states) ptrs.push_back(&s);
  BatchWorkspace ws(c.seg.model());
  int64_t k = 0;
  for (auto _ : st) {
    if (++k % 1000 == 0) states = start;
    StepBatch(c.seg.model(), ptrs, c.opt, ws);
    benchmark::DoNotOptimize(states[0].p.data());
  }
  st.SetItemsProcessed(st.iterations() * n * kBatchLanes);
  st.counters["us_per_step"] = benchmark::Counter(static_cast<double>(st.iterations()) * kBatchLanes * 1e-6,
                                                  benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_StepBatch)->Arg(20)->Arg(60)->Arg(200);

void BM_SettleCantilever(benchmark::State& st) {
  const int n = static_cast<int>(st.range(0));
  const Cable seg = Cable::Cantilever(CableProperties{}, n, Vec3(0, 0, -9.8));
  const ChainState start = ChainState::AtRest(seg.StraightPoses(Pose{}));
  ChainWorkspace ws(seg.model());
  StepOptions opt;
  int64_t steps = 0;
  for (auto _ : st) {
    ChainState s = start;
    Settle(seg.model(), s, opt, ws, 20.0, 1e-5);
    steps += s.step;
  }
  st.SetItemsProcessed(steps * n);
  st.counters["steps"] = static_cast<double>(steps) / st.iterations();
}
BENCHMARK(BM_SettleCantilever)->Arg(20)->Arg(60)->Arg(200)->Unit(benchmark::kMillisecond);

// The start state of a PV (engine/equilibrium.h): the static equilibrium of n sub-segments from
// the initial curve, between guides 0.7 n l_ss apart (a sag), or with the far guide turned by
// 90 deg about the vertical (a 3-D quarter turn). Counters: implicit steps per solve.
void BM_Equilibrium(benchmark::State& st) {
  const int n = static_cast<int>(st.range(0));
  const bool turned = st.range(1) != 0;
  const Cable seg = Cable::BetweenGuides(CableProperties{}, n, Vec3(0, 0, -9.8));
  const Quat q_b = turned ? Quat(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitZ())) : Quat::Identity();
  const ChainState start = ChainState::AtRest(seg.InitialPoses(Pose{}, Pose{Vec3(0.7 * n * 0.005, 0, 0), q_b}));
  ChainWorkspace ws(seg.model());
  int64_t iterations = 0, converged = 0;
  for (auto _ : st) {
    ChainState s = start;
    const EquilibriumReport r = Equilibrate(seg.model(), s, EquilibriumOptions{}, ws);
    iterations += r.iterations;
    converged += r.converged;
    benchmark::DoNotOptimize(s.p.data());
  }
  st.counters["iterations"] = static_cast<double>(iterations) / st.iterations();
  st.counters["converged"] = static_cast<double>(converged) / st.iterations();
}
BENCHMARK(BM_Equilibrium)->Args({20, 0})->Args({60, 0})->Args({200, 0})->Args({60, 1})->Unit(benchmark::kMillisecond);

// The initial curve of a PV (Cable::InitialPoses): n sub-segments between guides 0.7 n l_ss
// apart, both along x (range(1) = 0: the Hermite curve is too short and bulges, its bulge found
// by bisection, as for most of the study's PVs), or 0.9 n l_ss apart with the guides turned by
// +-60 deg about the vertical (1: long enough without a bulge, its tangent scale found by
// bisection).
void BM_InitialPoses(benchmark::State& st) {
  const int n = static_cast<int>(st.range(0));
  const bool turned = st.range(1) != 0;
  const Cable seg = Cable::BetweenGuides(CableProperties{}, n, Vec3(0, 0, -9.8));
  const double turn = turned ? M_PI / 3 : 0.0;
  const std::vector<Pose> guides{Pose{Vec3::Zero(), Quat(Eigen::AngleAxisd(turn, Vec3::UnitZ()))},
                                 Pose{Vec3((turned ? 0.9 : 0.7) * n * 0.005, 0, 0),
                                      Quat(Eigen::AngleAxisd(-turn, Vec3::UnitZ()))}};
  bool bulged = false;
  for (auto _ : st) {
    const std::vector<Pose> poses = seg.InitialPoses(guides, {0.0}, &bulged);
    benchmark::DoNotOptimize(poses.data());
  }
  st.counters["bulged"] = bulged;
}
BENCHMARK(BM_InitialPoses)->Args({60, 0})->Args({60, 1})->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace cablepath
