// cablepath python: scenarios, and `simulate` and `optimize` on them, through the same library
// calls as `cablepath simulate` and `cablepath optimize --no-view --no-supervisor` (cli/).
//
// optimize writes DIR/result.json, DIR/pvs.csv and DIR/programs.csv exactly as the command does
// (RunStudyAndWrite) and returns their text; the package (cablepath/__init__.py) reads them into
// Python objects.
#include <pybind11/stl.h>

#include <filesystem>
#include <memory>
#include <optional>

#include "calibrate/markers.h"
#include "optimize/files.h"
#include "optimize/pipeline.h"
#include "optimize/report.h"
#include "optimize/study.h"
#include "optimize/scenario.h"
#include "python/bindings.h"

namespace cablepath::python {
namespace {

// What the simulate command writes, as arrays (SI units) instead of CSV files.
struct SimulateResult {
  std::string motion;
  double duration = 0.0;  // s
  RunRecord record;
  bool conditions_met = false;
  std::string violated;
  // Per step of the motion (t = 0 first).
  std::vector<double> time, max_impulse, max_stretch, min_curvature_radius;
  std::vector<int> impulse_sub_segment, stretch_joint, curvature_joint;
  // Sub-segment poses at the scenario's snapshot times: (time, poses).
  std::vector<std::pair<double, std::vector<Pose>>> snapshots;
  struct MarkerRow {
    std::string pose, marker, segment;
    double time = 0.0, arc = 0.0;  // s, m
    Vec3 p_W = Vec3::Zero();       // m
  };
  std::vector<MarkerRow> markers;
  std::vector<std::string> markers_missing;  // marker times after the run's end
};

// `cablepath simulate`'s run (cli/cmd_simulate.cpp): the scenario's fixed cable over its motion.
SimulateResult Simulate(const Scenario& sc) {
  const FixedCable fixed = SimulateSetup(sc);
  const Motion& motion = fixed.motion;
  const auto& world = fixed.world;
  const std::vector<GuideFrame>& guides = fixed.guides;
  SimulateResult out;
  out.motion = motion.name;
  out.duration = motion.duration();
  const double dt = sc.run.step.dt;
  const std::vector<double> marker_times = sc.MarkerTimes(motion);
  sc.CheckSnapshotTimes(motion);
  std::vector<bool> marker_written(marker_times.size(), false);
  auto observer = [&](double t, const Cable& cable, const ChainState& s, const StepResult&, const CableMetrics& m) {
    out.time.push_back(t);
    out.max_impulse.push_back(m.max_impulse);
    out.impulse_sub_segment.push_back(m.max_impulse_sub_segment);
    out.max_stretch.push_back(m.max_stretch);
    out.stretch_joint.push_back(m.max_stretch_joint);
    out.min_curvature_radius.push_back(m.min_curvature_radius);
    out.curvature_joint.push_back(m.min_curvature_joint);
    for (const double ts : sc.simulate.snapshot_times) {
      if (std::abs(ts - t) > 0.5 * dt) continue;
      std::vector<Pose> poses;
      for (int k = 0; k < cable.sub_segments(); ++k) poses.push_back(Pose{s.p[cable.BodyOf(k)], s.q[cable.BodyOf(k)]});
      out.snapshots.emplace_back(t, std::move(poses));
    }
    // Markers at the step nearest each marker time (docs/SCENARIO.md).
    for (size_t i = 0; i < marker_times.size(); ++i) {
      const double t_step = std::round(marker_times[i] / dt) * dt;
      if (marker_written[i] || std::abs(t_step - t) > 0.5 * dt) continue;
      marker_written[i] = true;
      for (const MarkerSpec& mk : sc.simulate.markers)
        out.markers.push_back({sc.simulate.marker_times[i].label, mk.name, sc.segments[mk.segment].name, t, mk.arc,
                               MarkerPosition(cable, s, mk)});
    }
  };
  out.record = RunCable(*sc.robot, world, sc.cable, guides, sc.simulate.sub_segments, motion, sc.run, observer);
  out.conditions_met = MeetsConditions(out.record, sc.thresholds, &out.violated);
  for (size_t i = 0; i < marker_times.size(); ++i)
    if (!marker_written[i]) out.markers_missing.push_back(sc.simulate.marker_times[i].label);
  return out;
}

// `cablepath optimize --no-view --no-supervisor` (cli/cmd_optimize.cpp): every motion and then
// every program, or the motion or program named; with `out`, result.json, pvs.csv, programs.csv
// and the checkpoint in that folder, as the command writes them (optimize/study.h).
ResultTexts Optimize(const Scenario& sc, const std::optional<std::string>& out,
                     const std::optional<std::string>& motion, const std::optional<std::string>& program, int threads,
                     bool exhaustive, bool whole_cable, bool progress) {
  OptimizeOptions opt;
  if (threads < 0 || threads > ScenarioLimits::kMaxThreads)
    throw std::invalid_argument("option threads: expected a whole number from 0 to " +
                                std::to_string(ScenarioLimits::kMaxThreads) + ", got " + std::to_string(threads));
  opt.threads = threads;
  opt.progress = progress;
  opt.exhaustive = exhaustive;
  const StudyPlan plan = PlanStudy(sc, motion.value_or(""), program.value_or(""), whole_cable, "");
  std::optional<DirectoryLock> lock;
  if (out) {
    PrepareStudyFolder(sc, plan, *out, "out");
    lock.emplace(*out);
    opt.checkpoint_dir = *out + "/checkpoint";
  }
  return RunStudyAndWrite(sc, plan, opt, out ? *out : std::string()).texts;
}

template <class T>
py::array_t<T> ToArray(const std::vector<T>& v) {
  py::array_t<T> a(static_cast<py::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

py::dict SimulateDict(const SimulateResult& r) {
  py::dict metrics;
  metrics["time"] = ToArray(r.time);
  metrics["max_impulse"] = ToArray(r.max_impulse);
  metrics["impulse_sub_segment"] = ToArray(r.impulse_sub_segment);
  metrics["max_stretch"] = ToArray(r.max_stretch);
  metrics["stretch_joint"] = ToArray(r.stretch_joint);
  metrics["min_curvature_radius"] = ToArray(r.min_curvature_radius);
  metrics["curvature_joint"] = ToArray(r.curvature_joint);
  py::list snapshots;
  for (const auto& [t, poses] : r.snapshots) snapshots.append(py::make_tuple(t, ArrayFromPoses(poses)));
  py::list markers;
  for (const auto& mk : r.markers) {
    py::dict row;
    row["pose"] = mk.pose;
    row["time"] = mk.time;
    row["marker"] = mk.marker;
    row["segment"] = mk.segment;
    row["arc"] = mk.arc;
    row["position"] = ArrayFromVec3(mk.p_W);
    markers.append(row);
  }
  py::dict d;
  d["motion"] = r.motion;
  d["duration"] = r.duration;
  d["record"] = r.record;
  d["conditions_met"] = r.conditions_met;
  d["violated"] = r.violated;
  d["metrics"] = metrics;
  d["snapshots"] = snapshots;
  d["markers"] = markers;
  d["markers_missing"] = r.markers_missing;
  return d;
}

}  // namespace

void BindStudy(py::module_& m) {
  py::class_<Extreme>(m, "Extreme", "Where and when an extreme occurred (sim/cable_run.h).")
      .def_readonly("value", &Extreme::value)
      .def_readonly("time", &Extreme::time, "s from the start of the motion")
      .def_readonly("index", &Extreme::index, "sub-segment (impulse) or joint (stretch, curvature)")
      .def("__repr__", [](const Extreme& e) {
        return "Extreme(value=" + std::to_string(e.value) + ", time=" + std::to_string(e.time) +
               ", index=" + std::to_string(e.index) + ")";
      });
  py::class_<RunRecord>(m, "RunRecord", "One cable over one motion: the extremes of Conditions 1-3 (SI units).")
      .def_property_readonly("status", [](const RunRecord& r) { return std::string(RunStatusName(r.status)); })
      .def_readonly("message", &RunRecord::message)
      .def_readonly("max_impulse", &RunRecord::max_impulse, "N s")
      .def_readonly("max_stretch", &RunRecord::max_stretch, "ratio")
      .def_readonly("min_curvature", &RunRecord::min_curvature, "m")
      .def_readonly("steps", &RunRecord::steps)
      .def_readonly("stopped_early", &RunRecord::stopped_early)
      .def_readonly("settle_iterations", &RunRecord::settle_iterations)
      .def_readonly("settle_residual", &RunRecord::settle_residual, "N")
      .def_readonly("failed_contact_queries", &RunRecord::failed_contact_queries);

  py::class_<Scenario, std::shared_ptr<Scenario>>(m, "Scenario", "A loaded and validated scenario (docs/SCENARIO.md).")
      .def_readonly("file", &Scenario::file)
      .def_readonly("input_files", &Scenario::input_files)
      .def_property_readonly("motions",
                             [](const Scenario& sc) {
                               std::vector<std::string> names;
                               for (const MotionSpec& mo : sc.motions) names.push_back(mo.name);
                               return names;
                             })
      .def_property_readonly("guides",
                             [](const Scenario& sc) {
                               std::vector<std::string> names;
                               for (const GuideSpec& g : sc.guides) names.push_back(g.name);
                               return names;
                             })
      .def_property_readonly("segments",
                             [](const Scenario& sc) {
                               py::list segs;
                               for (const SegmentSpec& s : sc.segments) {
                                 py::dict d;
                                 d["name"] = s.name;
                                 d["from"] = sc.guides[s.from].name;
                                 d["to"] = sc.guides[s.to].name;
                                 d["sub_segments"] = s.sub_segments;
                                 segs.append(d);
                               }
                               return segs;
                             })
      .def_property_readonly(
          "cable", [](const Scenario& sc) { return sc.cable; }, "a copy of its CableProperties")
      .def_readonly("robustness", &Scenario::robustness, "R")
      .def_property_readonly("has_simulate", [](const Scenario& sc) { return sc.simulate.present; });

  m.def(
      "load_scenario", [](const std::string& path) { return std::make_shared<Scenario>(LoadScenario(path)); },
      py::arg("path"), "Loads and validates a scenario. Raises RuntimeError naming the file, the key and the value.");
  m.def(
      "simulate",
      [](const Scenario& sc) {
        std::optional<SimulateResult> r;
        {
          py::gil_scoped_release release;
          r = Simulate(sc);
        }
        return SimulateDict(*r);
      },
      py::arg("scenario"),
      "The scenario's fixed cable (its simulate section) over its motion, as `cablepath simulate` runs it: a dict "
      "with the record, per-step metrics (NumPy arrays, SI), snapshots and markers.");
  m.def(
      "_optimize",
      [](const Scenario& sc, const std::optional<std::string>& out, const std::optional<std::string>& motion,
         const std::optional<std::string>& program, int threads, bool exhaustive, bool whole_cable, bool progress) {
        ResultTexts o;
        {
          py::gil_scoped_release release;
          o = Optimize(sc, out, motion, program, threads, exhaustive, whole_cable, progress);
        }
        return py::make_tuple(o.result_json, o.pvs_csv, o.programs_csv);
      },
      py::arg("scenario"), py::arg("out"), py::arg("motion"), py::arg("program"), py::arg("threads"),
      py::arg("exhaustive"), py::arg("whole_cable"), py::arg("progress"),
      "D0 -> D1 -> D2 -> D3 -> d* as `cablepath optimize --no-view`: returns (result.json, pvs.csv, programs.csv) "
      "as text, and with `out` writes them (and the checkpoint) there.");
}

}  // namespace cablepath::python
