// Time per PV of the default study (motion yaw0): a handful of C3 and C4 candidates simulated as
// the optimizer does (settle, motion, stop at the first violation; the links' poses formed once
// per motion), and the same without stopping.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "optimize/pipeline.h"

namespace cablepath {
namespace {

struct Study {
  Scenario sc = LoadScenario(std::string(CABLEPATH_SOURCE_DIR) + "/data/scenarios/viper850-pick-place.yaml");
  Motion motion = sc.BuildMotion(sc.motions[sc.MotionIndex("yaw0")]);
  std::shared_ptr<const CollisionWorld> world = std::make_shared<const CollisionWorld>(sc.robot.get(), sc.fixtures);
  // The links' poses at every motion step, formed once per motion as the optimizer does.
  std::vector<std::vector<Pose>> link_poses = LinkPosesOverMotion(*sc.robot, motion);
};

Study& TheStudy() {
  static Study s;
  return s;
}

// One segment of the study and the run options: range(0) segment (0 = C3, 1 = C4); range(1): 1 =
// stop at the first violation.
struct Segment {
  const SegmentSpec& seg;
  const GuideSpec& ga;
  const GuideSpec& gb;
  RunOptions opt;
  Segment(const Study& s, const benchmark::State& st)
      : seg(s.sc.segments[st.range(0)]),
        ga(s.sc.guides[seg.from]),
        gb(s.sc.guides[seg.to]),
        opt(RunOptionsOf(s, st.range(1) != 0)) {}
  // The study's run options; `stop`: stop at the first violation, as the optimizer does.
  static RunOptions RunOptionsOf(const Study& s, bool stop) {
    RunOptions o = s.sc.run;
    if (stop) {
      o.stop_impulse = s.sc.thresholds.impulse;
      o.stop_stretch = s.sc.thresholds.stretch;
      o.stop_curvature = s.sc.thresholds.curvature;
    }
    return o;
  }
};

// ms_per_motion: one PV's whole motion at the run's cost per motion step, its start states
// included (so an upper bound where many PVs end at t = 0).
void WholeMotionCounter(benchmark::State& st, const Study& s, int64_t steps) {
  const double motion_steps = static_cast<double>(s.motion.q.size() - 1);
  if (steps > 0)
    st.counters["ms_per_motion"] = benchmark::Counter(static_cast<double>(steps) / motion_steps * 1e-3,
                                                      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_Pv(benchmark::State& st) {
  Study& s = TheStudy();
  const Segment g(s, st);
  const auto& [seg, ga, gb, opt] = g;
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
    const RunRecord r = RunCable(*s.sc.robot, s.world, s.sc.cable, guides, {seg.sub_segments[i]}, s.motion, opt,
                                 StepObserver{}, &s.link_poses);
    steps += r.steps;
  }
  st.counters["steps_per_pv"] = static_cast<double>(steps) / st.iterations();
  st.counters["pv_per_s"] = benchmark::Counter(static_cast<double>(st.iterations()), benchmark::Counter::kIsRate);
  WholeMotionCounter(st, s, steps);
}
BENCHMARK(BM_Pv)
    ->Args({0, 1})
    ->Args({1, 1})
    ->Args({0, 0})
    ->Args({1, 0})
    ->ArgNames({"segment", "stop"})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(12);

// Group k of `group` PVs between guides ga and gb, in the benchmarks' fixed rotation through the
// candidates: PV p = group k + l takes ga's candidate 7 p and gb's 11 p.
std::vector<CableJob> RotatedJobs(const GuideSpec& ga, const GuideSpec& gb, int group, int k) {
  std::vector<CableJob> jobs;
  for (int l = 0; l < group; ++l) {
    const int p = group * k + l;
    jobs.push_back({{{ga.name, ga.link_index, ga.candidates[(7 * p) % ga.candidates.size()].ToPose()},
                     {gb.name, gb.link_index, gb.candidates[(11 * p) % gb.candidates.size()].ToPose()}},
                    nullptr});
  }
  return jobs;
}

// range(0), range(1) as for BM_Pv; range(3) PVs of one length (one cable build) with as many
// guide configurations per iteration (16 or 64, RunCables running at most kCablesAtOnce of them at
// once, the next starting as others end, as the optimizer's pool feeds them): range(2) = 1 runs
// each alone (RunCable), 4 runs them together (RunCables: the motions of those that get past
// t = 0 stepped four at a time in the lanes of StepBatch). Iteration k takes the segment's k-th
// length (two iterations: its two shortest). The records are the same; ms_per_pv is one PV's
// share.
void BM_PvTogether(benchmark::State& st) {
  Study& s = TheStudy();
  const Segment g(s, st);
  const auto& [seg, ga, gb, opt] = g;
  const bool together = st.range(2) > 1;
  const int group = static_cast<int>(st.range(3));
  int k = 0;
  int64_t steps = 0;
  for (auto _ : st) {
    const std::vector<int> subs{seg.sub_segments[k % static_cast<int>(seg.sub_segments.size())]};
    const std::vector<CableJob> jobs = RotatedJobs(ga, gb, group, k);
    ++k;
    if (together) {
      for (const RunRecord& r : RunCables(*s.sc.robot, s.world, s.sc.cable, jobs, subs, s.motion, opt, &s.link_poses))
        steps += r.steps;
    } else {
      for (const CableJob& j : jobs)
        steps += RunCable(*s.sc.robot, s.world, s.sc.cable, j.guides, subs, s.motion, opt, StepObserver{},
                          &s.link_poses)
                     .steps;
    }
  }
  const double pvs = static_cast<double>(st.iterations()) * group;
  st.counters["steps_per_pv"] = static_cast<double>(steps) / pvs;
  st.counters["ms_per_pv"] = benchmark::Counter(pvs * 1e-3, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  WholeMotionCounter(st, s, steps);
}
BENCHMARK(BM_PvTogether)
    ->Args({0, 0, 1, 4 * kBatchLanes})
    ->Args({0, 0, kBatchLanes, 4 * kBatchLanes})
    ->Args({1, 0, 1, 4 * kBatchLanes})
    ->Args({1, 0, kBatchLanes, 4 * kBatchLanes})
    ->Args({0, 0, kBatchLanes, 16 * kBatchLanes})
    ->Args({1, 0, kBatchLanes, 16 * kBatchLanes})
    ->ArgNames({"segment", "stop", "lanes", "group"})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(2);

// What the C4 figure costs in joint solves: C4 (lying on the arm; range(1) = 1 stops at the
// first violation, 0 runs the whole motion) with `contact_iterations` = range(0) (the step's
// default is 4: while a contact pushes, a substep alternates four joint solves with the contact
// pass and ends with a fifth). The same 64 PVs each iteration: C4's middle length (64
// sub-segments) at the guide configurations of BM_PvTogether's group:64 rotation, run at most
// kCablesAtOnce at once in four lanes. `verdicts_changed`: of the 64 PVs, how many take another
// verdict (status, or any of the three conditions at the scenario's thresholds) than with the
// default 4, the run that the study makes; `stretch_change_pct` and `curvature_change_mm`: the
// largest change in a PV's max stretch (percentage points) and in its least bend radius, over the
// PVs where both runs stepped and both values are finite (with stop = 1 the two runs may have
// stopped at different steps). About a minute in all (the whole-motion runs).
void BM_ContactIterations(benchmark::State& st) {
  Study& s = TheStudy();
  const SegmentSpec& seg = s.sc.segments[1];
  const GuideSpec& ga = s.sc.guides[seg.from];
  const GuideSpec& gb = s.sc.guides[seg.to];
  RunOptions opt = Segment::RunOptionsOf(s, st.range(1) != 0);
  const std::vector<CableJob> jobs = RotatedJobs(ga, gb, 16 * kBatchLanes, 0);
  const std::vector<int> subs{seg.sub_segments[seg.sub_segments.size() / 2]};
  // A PV's verdict as pvs.csv's `violated` gives it: its status and the conditions it fails.
  auto verdict = [&](const RunRecord& r) {
    std::string violated;
    MeetsConditions(r, s.sc.thresholds, &violated);
    return violated;
  };
  // The default's records, formed once for each stop setting.
  static std::map<int64_t, std::vector<RunRecord>> references;
  if (!references.count(st.range(1)))
    references[st.range(1)] = RunCables(*s.sc.robot, s.world, s.sc.cable, jobs, subs, s.motion, opt, &s.link_poses);
  const std::vector<RunRecord>& reference = references[st.range(1)];
  opt.step.contact_iterations = static_cast<int>(st.range(0));
  int64_t steps = 0;
  int changed = 0;
  double stretch_change = 0.0, curvature_change = 0.0;
  for (auto _ : st) {
    const std::vector<RunRecord> records = RunCables(*s.sc.robot, s.world, s.sc.cable, jobs, subs, s.motion, opt,
                                                     &s.link_poses);
    changed = 0;
    for (size_t k = 0; k < records.size(); ++k) {
      const RunRecord &r = records[k], &ref = reference[k];
      steps += r.steps;
      changed += verdict(r) != verdict(ref);
      const bool finite = std::isfinite(r.max_stretch.value) && std::isfinite(ref.max_stretch.value) &&
                          std::isfinite(r.min_curvature.value) && std::isfinite(ref.min_curvature.value);
      if (r.steps > 0 && ref.steps > 0 && finite) {
        stretch_change = std::max(stretch_change, 100.0 * std::abs(r.max_stretch.value - ref.max_stretch.value));
        curvature_change = std::max(curvature_change, 1e3 * std::abs(r.min_curvature.value - ref.min_curvature.value));
      }
    }
  }
  st.counters["verdicts_changed"] = changed;
  st.counters["stretch_change_pct"] = stretch_change;
  st.counters["curvature_change_mm"] = curvature_change;
  WholeMotionCounter(st, s, steps);
}
BENCHMARK(BM_ContactIterations)
    ->ArgsProduct({{1, 2, 3, 4, 6, 8}, {0, 1}})
    ->ArgNames({"contact_iterations", "stop"})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

// What a PV costs over the whole motion clear of the arm and the fixtures: no contact's push at
// any step (Condition 1 holds throughout; Conditions 2 and 3 are not applied). With the paper's
// Impulse_th = 0 a PV stops at its first push (Eq. 3), so every PV that the study steps to the
// motion's end is of this kind (and also passes Conditions 2 and 3: the study steps fewer of
// them that far); BM_PvTogether's whole-motion runs instead step PVs pressed against the arm,
// which the study never does at that threshold. range(0) segment (0 = C3, 1 = C4), range(1) its
// length by index in the segment's list. The PVs: the first 16 distinct guide configurations of
// the segment's grid, in order (guide a's candidate, then guide b's), that get through the whole
// motion without a push (searched once, 64 at a time, in runs that stop at a PV's first push),
// stepped over the whole motion as the optimizer does (RunCables, four lanes). `pvs`: how many
// were found (fewer than 16 where the grid holds fewer); ms_per_motion as for BM_PvTogether:
// the mean over them.
void BM_PvClear(benchmark::State& st) {
  Study& s = TheStudy();
  const SegmentSpec& seg = s.sc.segments[st.range(0)];
  const GuideSpec& ga = s.sc.guides[seg.from];
  const GuideSpec& gb = s.sc.guides[seg.to];
  const std::vector<int> subs{seg.sub_segments[st.range(1)]};
  const RunOptions opt = Segment::RunOptionsOf(s, false);
  RunOptions search = opt;
  search.stop_impulse = 0.0;  // stop at the first push
  constexpr size_t kWanted = 4 * kBatchLanes;
  const int64_t motion_steps = static_cast<int64_t>(s.motion.q.size()) - 1;
  const size_t grid = ga.candidates.size() * gb.candidates.size();
  std::vector<CableJob> clear;
  for (size_t first = 0; first < grid && clear.size() < kWanted; first += 64) {
    std::vector<CableJob> jobs;
    for (size_t p = first; p < std::min(grid, first + 64); ++p) {
      const size_t a = p / gb.candidates.size(), b = p % gb.candidates.size();
      jobs.push_back(
          {{{ga.name, ga.link_index, ga.candidates[a].ToPose()}, {gb.name, gb.link_index, gb.candidates[b].ToPose()}},
           nullptr});
    }
    const std::vector<RunRecord> records = RunCables(*s.sc.robot, s.world, s.sc.cable, jobs, subs, s.motion, search,
                                                     &s.link_poses);
    for (size_t p = 0; p < jobs.size() && clear.size() < kWanted; ++p)
      if (records[p].status == RunStatus::kOk && records[p].steps == motion_steps &&
          records[p].max_impulse.value == 0.0)
        clear.push_back(jobs[p]);
  }
  if (clear.empty()) {
    st.SkipWithError("no PV of the segment's grid is clear of the arm over the whole motion");
    return;
  }
  int64_t steps = 0;
  for (auto _ : st)
    for (const RunRecord& r : RunCables(*s.sc.robot, s.world, s.sc.cable, clear, subs, s.motion, opt, &s.link_poses))
      steps += r.steps;
  st.counters["pvs"] = static_cast<double>(clear.size());
  st.counters["sub_segments"] = subs[0];
  WholeMotionCounter(st, s, steps);
}
BENCHMARK(BM_PvClear)
    ->Args({0, 1})
    ->Args({0, 10})
    ->Args({1, 4})
    ->Args({1, 5})
    ->Args({1, 6})
    ->Args({1, 8})
    ->Args({1, 12})
    ->ArgNames({"segment", "length"})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(2);

}  // namespace
}  // namespace cablepath
