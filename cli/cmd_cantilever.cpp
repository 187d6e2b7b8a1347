// `cablepath cantilever`: the Appendix experiment on the command line. Millimetres at this edge,
// SI inside.
#include <cstdio>
#include <iostream>

#include "cable/cantilever.h"
#include "cli/parse.h"
#include "cli/commands.h"

namespace cablepath::cli {

int Cantilever(const std::vector<std::string>& argv) {
  const std::string usage =
      "usage: cablepath cantilever --length-mm L --mass-per-m M --bend-stiffness K [--segment-mm 5] "
      "[--tip-load-n P] [--dt S] [--max-time S] [--json]";
  CLI::App app(
      "A clamped cable settling under gravity (the Appendix's cantilever experiment), against the "
      "elastica reference.\n" +
          usage,
      "cablepath cantilever");
  std::string length, mass, bend, segment, tip, dt, max_time;
  bool json = false;
  app.add_option("--length-mm", length, "cable length L [mm] (required)");
  app.add_option("--mass-per-m", mass, "mass per length [kg/m] (required)");
  app.add_option("--bend-stiffness", bend, "bending stiffness of one pitch [N m/rad] (required)");
  app.add_option("--segment-mm", segment, "pitch of the sub-segments [mm] (default 5)");
  app.add_option("--tip-load-n", tip, "vertical load at the free end [N] (default 0)");
  app.add_option("--dt", dt, "time step [s] (default 0.002)");
  app.add_option("--max-time", max_time, "longest simulated settling [s] (default 60)");
  app.add_flag("--json", json, "one JSON line instead of the table");
  if (const int rc = Parse(app, argv, usage); rc >= 0) return rc;
  auto required = [&](const char* option, const std::string& text) {
    if (text.empty()) throw std::invalid_argument("missing required option " + std::string(option) + "\n" + usage);
    return Number(option, text);
  };
  CableProperties props;
  props.pitch = NumberOr("--segment-mm", segment, 5.0) * 1e-3;
  props.cylinder_length = 0.7 * props.pitch;
  props.mass_per_length = required("--mass-per-m", mass);
  props.stiffness_bend = required("--bend-stiffness", bend);
  CantileverRun run;
  run.length = required("--length-mm", length) * 1e-3;
  run.tip_load = NumberOr("--tip-load-n", tip, 0.0);
  run.step.dt = NumberOr("--dt", dt, 2e-3);
  run.max_time = NumberOr("--max-time", max_time, 60.0);
  const CantileverResult r = RunCantilever(props, run);
  if (!r.status.ok()) {
    std::cerr << "cablepath cantilever: simulation failed: " << r.status.message << "\n";
    return 3;
  }
  if (json) {
    std::printf(
        "{\"sub_segments\": %d, \"tip_drop_mm\": %.6f, \"tip_reach_mm\": %.6f, "
        "\"reference_drop_mm\": %.6f, \"reference_reach_mm\": %.6f, \"settled\": %s, "
        "\"settle_time_s\": %.4f}\n",
        r.sub_segments, r.tip_drop * 1e3, r.tip_reach * 1e3, r.reference_drop * 1e3, r.reference_reach * 1e3,
        r.settled ? "true" : "false", r.settle_time);
  } else {
    std::printf("cantilever: %d sub-segments, L = %.1f mm\n", r.sub_segments, run.length * 1e3);
    std::printf("  tip drop   %10.3f mm   (elastica %10.3f mm)\n", r.tip_drop * 1e3, r.reference_drop * 1e3);
    std::printf("  tip reach  %10.3f mm   (elastica %10.3f mm)\n", r.tip_reach * 1e3, r.reference_reach * 1e3);
    std::printf("  settled    %s after %.2f s simulated\n", r.settled ? "yes" : "NO", r.settle_time);
  }
  return r.settled ? 0 : 4;
}

}  // namespace cablepath::cli
