// `cablepath simulate SCENARIO.yaml [--out DIR]`: the scenario's fixed cable (its `simulate`
// section) over one motion. Writes DIR/metrics.csv (per step), DIR/snapshots.csv (sub-segment
// poses at the chosen times) and DIR/markers.csv (the markers at the marker times, for
// `cablepath compare-markers`); DIR defaults to out/simulate.
#include <cmath>
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "calibrate/markers.h"
#include "cli/parse.h"
#include "cli/commands.h"
#include "optimize/pipeline.h"
#include "optimize/report.h"
#include "optimize/scenario.h"
#include "optimize/study.h"

namespace cablepath::cli {

int Simulate(const std::vector<std::string>& argv) {
  const std::string usage = "usage: cablepath simulate SCENARIO.yaml [--out DIR]";
  CLI::App app(
      "The scenario's fixed cable (its simulate section) over one motion: per-step metrics, "
      "snapshots of the sub-segments and the markers' positions.\n" +
          usage,
      "cablepath simulate");
  std::vector<std::string> positional;
  std::string out = "out/simulate";
  app.add_option("scenario", positional, "the scenario (YAML)");
  app.add_option("--out", out, "folder for metrics.csv, snapshots.csv and markers.csv (default out/simulate)");
  if (const int rc = Parse(app, argv, usage); rc >= 0) return rc;
  if (positional.size() != 1) throw std::invalid_argument(usage);
  CheckValue("--out", out);
  const Scenario sc = LoadScenario(positional[0]);
  const std::vector<std::string> inputs = sc.Inputs();
  for (const char* f : {"", "/metrics.csv", "/snapshots.csv", "/markers.csv"})
    CheckOutputPath("--out", out + f, inputs);
  for (const char* f : {"/metrics.csv", "/snapshots.csv", "/markers.csv"}) CheckOutputFile("--out", out + f);
  if (std::filesystem::exists(out) && !std::filesystem::is_directory(out))
    throw std::invalid_argument("option --out: '" + out + "' exists and is not a folder");
  const FixedCable fixed = SimulateSetup(sc);
  const Motion& motion = fixed.motion;
  const auto& world = fixed.world;
  const std::vector<GuideFrame>& guides = fixed.guides;
  std::ostringstream metrics, snaps;
  metrics << "time_s,max_impulse_ns,impulse_sub_segment,max_stretch_percent,stretch_joint,min_curvature_mm,"
             "curvature_joint\n";
  snaps << "time_s,sub_segment,x_mm,y_mm,z_mm,qw,qx,qy,qz\n";
  const std::vector<double>& pending = sc.simulate.snapshot_times;
  sc.CheckSnapshotTimes(motion);
  // Markers: at the step nearest each marker time (docs/SCENARIO.md).
  const std::vector<double> marker_times = sc.MarkerTimes(motion);
  std::vector<bool> marker_written(marker_times.size(), false);
  std::ostringstream markers;
  markers << MarkerCsvHeader();
  auto observer = [&](double t, const Cable& cable, const ChainState& s, const StepResult&, const CableMetrics& m) {
    char line[256];
    std::snprintf(line, sizeof line, "%.6f,%.9g,%d,%.9g,%d,%.9g,%d\n", t, m.max_impulse, m.max_impulse_sub_segment,
                  m.max_stretch * 100, m.max_stretch_joint, m.min_curvature_radius * 1e3, m.min_curvature_joint);
    metrics << line;
    for (size_t i = 0; i < pending.size(); ++i) {
      if (std::abs(pending[i] - t) > 0.5 * sc.run.step.dt) continue;
      for (int k = 0; k < cable.sub_segments(); ++k) {
        const int b = cable.BodyOf(k);
        std::snprintf(line, sizeof line, "%.6f,%d,%.6f,%.6f,%.6f,%.9f,%.9f,%.9f,%.9f\n", t, k, s.p[b].x() * 1e3,
                      s.p[b].y() * 1e3, s.p[b].z() * 1e3, s.q[b].w(), s.q[b].x(), s.q[b].y(), s.q[b].z());
        snaps << line;
      }
    }
    for (size_t i = 0; i < marker_times.size(); ++i) {
      const double t_step = std::round(marker_times[i] / sc.run.step.dt) * sc.run.step.dt;
      if (marker_written[i] || std::abs(t_step - t) > 0.5 * sc.run.step.dt) continue;
      marker_written[i] = true;
      for (const MarkerSpec& mk : sc.simulate.markers)
        markers << MarkerCsvRow(sc.simulate.marker_times[i].label, t, mk, sc.segments[mk.segment].name,
                                MarkerPosition(cable, s, mk));
    }
  };
  const RunRecord r = RunCable(*sc.robot, world, sc.cable, guides, sc.simulate.sub_segments, motion, sc.run, observer);
  std::filesystem::create_directories(out);
  WriteFilesAtomically({{out + "/metrics.csv", metrics.str()},
                        {out + "/snapshots.csv", snaps.str()},
                        {out + "/markers.csv", markers.str()}});
  std::string violated;
  const bool ok = MeetsConditions(r, sc.thresholds, &violated);
  std::printf("simulate %s over motion %s (%.3f s, %lld steps)\n", sc.file.c_str(), motion.name.c_str(),
              motion.duration(), static_cast<long long>(r.steps));
  if (r.status != RunStatus::kOk) std::printf("  status: %s\n", r.message.c_str());
  std::printf("  max impulse   %.6g N s at %.3f s, sub-segment %d\n", r.max_impulse.value, r.max_impulse.time,
              r.max_impulse.index);
  std::printf("  max stretch   %.4f %% at %.3f s, joint %d\n", r.max_stretch.value * 100, r.max_stretch.time,
              r.max_stretch.index);
  std::printf("  min curvature %.2f mm at %.3f s, joint %d\n", r.min_curvature.value * 1e3, r.min_curvature.time,
              r.min_curvature.index);
  std::printf("  conditions: %s\n", ok ? "all met" : ("violated: " + violated).c_str());
  for (size_t i = 0; i < marker_times.size(); ++i)
    if (!marker_written[i])
      std::printf("  markers: none at %s (%.3f s): the run ended before it\n",
                  sc.simulate.marker_times[i].label.c_str(), marker_times[i]);
  const size_t times_written = static_cast<size_t>(std::count(marker_written.begin(), marker_written.end(), true));
  std::printf("  wrote %s/metrics.csv, %s/snapshots.csv and %s/markers.csv (%zu markers at %zu times)\n", out.c_str(),
              out.c_str(), out.c_str(), sc.simulate.markers.size(), times_written);
  // A cable that could not be simulated through the motion (too short, not settled, diverged): its
  // files are written (what was measured is kept) and the exit status says so, as cantilever's.
  return r.status == RunStatus::kOk ? 0 : 3;
}

}  // namespace cablepath::cli
