// Time per PV of the default study (motion yaw0): a handful of C3 and C4 candidates simulated as
// the optimizer does (settle, motion, stop at the first violation), and the same without stopping.
#include <benchmark/benchmark.h>

#include "optimize/pipeline.h"

namespace cablepath {
namespace {

struct Study {
  Scenario sc = LoadScenario(std::string(CABLEPATH_SOURCE_DIR) + "/data/scenarios/viper850-pick-place.yaml");
  Motion motion = sc.BuildMotion(sc.motions[sc.MotionIndex("yaw0")]);
  std::shared_ptr<const CollisionWorld> world = std::make_shared<const CollisionWorld>(sc.robot.get(), sc.fixtures);
};

Study& TheStudy() {
  static Study s;
  return s;
}

// range(0): segment (0 = C3, 1 = C4); range(1): 1 = stop at first violation.
void BM_Pv(benchmark::State& st) {
  Study& s = TheStudy();
  const int n = static_cast<int>(st.range(0));
  const SegmentSpec& seg = s.sc.segments[n];
  const GuideSpec& ga = s.sc.guides[seg.from];
  const GuideSpec& gb = s.sc.guides[seg.to];
  RunOptions opt = s.sc.run;
  if (st.range(1)) {
    opt.stop_impulse = s.sc.thresholds.impulse;
    opt.stop_stretch = s.sc.thresholds.stretch;
    opt.stop_curvature = s.sc.thresholds.curvature;
  }
  int k = 0;
  int64_t steps = 0;
  for (auto _ : st) {
    // A fixed rotation through the candidates so that every run sees the same mix.
    const int i = k % static_cast<int>(seg.sub_segments.size());
    const int j = (7 * k) % static_cast<int>(ga.candidates.size());
    const int c = (11 * k) % static_cast<int>(gb.candidates.size());
    ++k;
    const std::vector<GuideFrame> guides{{ga.name, ga.link_index, ga.candidates[j].ToPose()},
                                         {gb.name, gb.link_index, gb.candidates[c].ToPose()}};
    const RunRecord r = RunCable(*s.sc.robot, s.world, s.sc.cable, guides, {seg.sub_segments[i]}, s.motion, opt);
    steps += r.steps;
  }
  st.counters["steps_per_pv"] = static_cast<double>(steps) / st.iterations();
  st.counters["pv_per_s"] = benchmark::Counter(static_cast<double>(st.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Pv)
    ->Args({0, 1})
    ->Args({1, 1})
    ->Args({0, 0})
    ->Args({1, 0})
    ->ArgNames({"segment", "stop"})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(12);

}  // namespace
}  // namespace cablepath
