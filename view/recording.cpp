#include "view/recording.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <set>
#include <stdexcept>

namespace cablepath {

void CableChoice::Validate(const Scenario& sc) const {
  const std::string where = "scenario '" + sc.file + "': cable '" + label + "': ";
  if (guides.size() < 2) throw std::invalid_argument(where + "needs at least two guides");
  if (configs.size() != guides.size())
    throw std::invalid_argument(where + std::to_string(configs.size()) + " configurations for " +
                                std::to_string(guides.size()) + " guides");
  if (sub_segments.size() + 1 != guides.size() || segments.size() != sub_segments.size())
    throw std::invalid_argument(where + std::to_string(sub_segments.size()) + " segments for " +
                                std::to_string(guides.size()) + " guides");
  for (size_t g = 0; g < guides.size(); ++g) {
    if (guides[g] < 0 || guides[g] >= static_cast<int>(sc.guides.size()))
      throw std::invalid_argument(where + "no guide " + std::to_string(guides[g]));
    const GuideSpec& spec = sc.guides[guides[g]];
    if (configs[g] == -1 && sc.simulate.present) continue;  // the simulate section's pose
    if (configs[g] < 0 || configs[g] >= static_cast<int>(spec.candidates.size()))
      throw std::invalid_argument(where + "guide " + spec.name + " has no candidate " + std::to_string(configs[g]) +
                                  " (it has " + std::to_string(spec.candidates.size()) + ")");
  }
  for (size_t n = 0; n < segments.size(); ++n) {
    if (segments[n] < 0 || segments[n] >= static_cast<int>(sc.segments.size()))
      throw std::invalid_argument(where + "no segment " + std::to_string(segments[n]));
    const SegmentSpec& s = sc.segments[segments[n]];
    if (s.from != guides[n] || s.to != guides[n + 1])
      throw std::invalid_argument(where + "segment " + s.name + " does not run between guides " +
                                  sc.guides[guides[n]].name + " and " + sc.guides[guides[n + 1]].name);
    if (sub_segments[n] < 2)
      throw std::invalid_argument(where + "segment " + s.name + ": sub_segments = " + std::to_string(sub_segments[n]) +
                                  " (at least 2)");
  }
}

void RecordOptions::Validate() const {
  if (!(sample_rate > 0) || !std::isfinite(sample_rate))
    throw std::invalid_argument("view: sample_rate [Hz] = " + std::to_string(sample_rate) + " (must be > 0)");
  if (!(chart_window > 0) || !std::isfinite(chart_window))
    throw std::invalid_argument("view: chart_window [s] = " + std::to_string(chart_window) + " (must be > 0)");
}

CableChoice SimulateChoice(const Scenario& sc) {
  if (!sc.simulate.present)
    throw std::invalid_argument("scenario '" + sc.file + "': key 'simulate': missing (the fixed cable to simulate)");
  CableChoice c;
  c.label = "simulate";
  c.detail = "the scenario's fixed cable (its simulate section)";
  // The simulate section lists every guide and segment; its configurations are not candidates,
  // so RecordCable reads them from sc.simulate (configs hold -1).
  for (size_t g = 0; g < sc.guides.size(); ++g) c.guides.push_back(static_cast<int>(g));
  c.configs.assign(sc.guides.size(), -1);
  c.sub_segments = sc.simulate.sub_segments;
  for (size_t n = 0; n < sc.segments.size(); ++n) c.segments.push_back(static_cast<int>(n));
  return c;
}

namespace {

// The guide frames of a choice: candidates, or the simulate section's poses (configs of -1).
std::vector<GuideFrame> FramesOf(const Scenario& sc, const CableChoice& c) {
  std::vector<GuideFrame> out;
  for (size_t g = 0; g < c.guides.size(); ++g) {
    const GuideSpec& spec = sc.guides[c.guides[g]];
    const GuideConfig& cfg = c.configs[g] < 0 ? sc.simulate.guides[c.guides[g]] : spec.candidates[c.configs[g]];
    out.push_back({spec.name, spec.link_index, cfg.ToPose()});
  }
  return out;
}

}  // namespace

Recording RecordCable(const Scenario& sc, const Motion& motion, const CableChoice& choice,
                      const RecordOptions& options) {
  options.Validate();
  choice.Validate(sc);
  Recording rec;
  rec.choice = choice;
  rec.guides = FramesOf(sc, choice);
  rec.dt = motion.dt;
  // A rate above the step rate samples every step (and no more: the grid below once counted up
  // to rate x duration, and --rate-hz 1e9 ran for minutes).
  rec.sample_rate = std::min(options.sample_rate, 1.0 / motion.dt);
  for (size_t n = 0; n < choice.sub_segments.size(); ++n)
    rec.segment_of.insert(rec.segment_of.end(), choice.sub_segments[n], static_cast<int>(n));

  RunOptions run = sc.run;
  if (options.stop_at_first_violation) {
    run.stop_impulse = sc.thresholds.impulse;
    run.stop_stretch = sc.thresholds.stretch;
    run.stop_curvature = sc.thresholds.curvature;
  } else {
    run.stop_impulse = INFINITY;
    run.stop_stretch = INFINITY;
    run.stop_curvature = -1.0;
  }

  // The sample grid: steps nearest to multiples of 1 / rate, and the last step.
  const long long last = static_cast<long long>(motion.q.size()) - 1;
  std::set<long long> grid;
  for (long long s = 0;; ++s) {
    const long long k = std::llround(static_cast<double>(s) / rec.sample_rate / motion.dt);
    if (k > last) break;
    grid.insert(k);
  }
  grid.insert(last);

  // Running extremes, with the same comparisons as RunCable, so that their samples are the
  // steps RunRecord names.
  double best_impulse = 0, best_stretch = 0, best_curvature = 0;
  bool first = true;
  CableSample at_impulse, at_stretch, at_curvature;
  std::vector<CableSample> samples;
  const long long per_window = std::max<long long>(1, std::llround(options.chart_window / motion.dt));
  rec.trace.window = per_window * motion.dt;
  long long in_window = 0;

  auto capture = [&](double t, long long k, const Cable& cable, const ChainState& s, const StepResult& step) {
    CableSample c;
    c.time = t;
    c.step = k;
    const int n = cable.sub_segments();
    c.X_WS.resize(n);
    c.curvature.resize(n);
    c.stretch.resize(n);
    c.impulse.resize(n);
    for (int i = 0; i < n; ++i) {
      const int b = cable.BodyOf(i);
      c.X_WS[i] = Pose{s.p[b], s.q[b]};
      // Joint j joins bodies j and j + 1; a sub-segment's neighbours are guides or sub-segments.
      c.curvature[i] = std::min(JointCurvatureRadius(cable, s, b - 1), JointCurvatureRadius(cable, s, b));
      c.stretch[i] = std::max(JointStretch(cable, s, b - 1), JointStretch(cable, s, b));
      c.impulse[i] = step.impulse[b];
    }
    return c;
  };

  auto observer = [&](double t, const Cable& cable, const ChainState& s, const StepResult& step,
                      const CableMetrics& m) {
    const long long k = std::llround(t / motion.dt);
    if (first || m.max_impulse > best_impulse) at_impulse = capture(t, k, cable, s, step);
    if (first || m.max_stretch > best_stretch) at_stretch = capture(t, k, cable, s, step);
    if (first || m.min_curvature_radius < best_curvature) at_curvature = capture(t, k, cable, s, step);
    if (first || m.max_impulse > best_impulse) best_impulse = m.max_impulse;
    if (first || m.max_stretch > best_stretch) best_stretch = m.max_stretch;
    if (first || m.min_curvature_radius < best_curvature) best_curvature = m.min_curvature_radius;
    first = false;
    if (grid.count(k)) samples.push_back(capture(t, k, cable, s, step));
    // The chart: extremes per window of `per_window` steps.
    ConditionTrace& tr = rec.trace;
    if (in_window == 0) {
      tr.time.push_back(t);
      tr.max_impulse.push_back(m.max_impulse);
      tr.max_stretch.push_back(m.max_stretch);
      tr.min_curvature.push_back(m.min_curvature_radius);
    } else {
      tr.time.back() = t;
      tr.max_impulse.back() = std::max(tr.max_impulse.back(), m.max_impulse);
      tr.max_stretch.back() = std::max(tr.max_stretch.back(), m.max_stretch);
      tr.min_curvature.back() = std::min(tr.min_curvature.back(), m.min_curvature_radius);
    }
    in_window = (in_window + 1) % per_window;
  };
  const auto world = std::make_shared<const CollisionWorld>(sc.robot.get(), sc.fixtures);
  rec.record = RunCable(*sc.robot, world, sc.cable, rec.guides, choice.sub_segments, motion, run, observer);

  // Merge the extremes' steps into the grid's samples (one sample per step).
  if (!first) {
    for (CableSample* e : {&at_impulse, &at_stretch, &at_curvature}) samples.push_back(*e);
  }
  std::stable_sort(samples.begin(), samples.end(),
                   [](const CableSample& a, const CableSample& b) { return a.step < b.step; });
  for (CableSample& s : samples)
    if (rec.samples.empty() || rec.samples.back().step != s.step) rec.samples.push_back(std::move(s));
  return rec;
}

}  // namespace cablepath
