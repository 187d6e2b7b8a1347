// `cablepath cantilever`: the Appendix experiment on the command line. Millimetres at this edge,
// SI inside.
#include <cstdio>
#include <iostream>

#include "cable/cantilever.h"
#include "cli/args.h"
#include "cli/commands.h"

namespace cablepath::cli {

int Cantilever(const std::vector<std::string>& argv) {
  const Args a(argv,
               {"--length-mm", "--mass-per-m", "--bend-stiffness", "--segment-mm", "--tip-load-n",
                "--dt", "--max-time"},
               {"--json"});
  CableProperties props;
  props.pitch = a.Number("--segment-mm", 5.0) * 1e-3;
  props.cylinder_length = 0.7 * props.pitch;
  props.mass_per_length = a.RequiredNumber("--mass-per-m");
  props.stiffness_bend = a.RequiredNumber("--bend-stiffness");
  CantileverRun run;
  run.length = a.RequiredNumber("--length-mm") * 1e-3;
  run.tip_load = a.Number("--tip-load-n", 0.0);
  run.step.dt = a.Number("--dt", 2e-3);
  run.max_time = a.Number("--max-time", 60.0);
  const CantileverResult r = RunCantilever(props, run);
  if (!r.status.ok()) {
    std::cerr << "cablepath cantilever: simulation failed: " << r.status.message << "\n";
    return 3;
  }
  if (a.Flag("--json")) {
    std::printf(
        "{\"sub_segments\": %d, \"tip_drop_mm\": %.6f, \"tip_reach_mm\": %.6f, "
        "\"reference_drop_mm\": %.6f, \"reference_reach_mm\": %.6f, \"settled\": %s, "
        "\"settle_time_s\": %.4f}\n",
        r.sub_segments, r.tip_drop * 1e3, r.tip_reach * 1e3, r.reference_drop * 1e3,
        r.reference_reach * 1e3, r.settled ? "true" : "false", r.settle_time);
  } else {
    std::printf("cantilever: %d sub-segments, L = %.1f mm\n", r.sub_segments, run.length * 1e3);
    std::printf("  tip drop   %10.3f mm   (elastica %10.3f mm)\n", r.tip_drop * 1e3,
                r.reference_drop * 1e3);
    std::printf("  tip reach  %10.3f mm   (elastica %10.3f mm)\n", r.tip_reach * 1e3,
                r.reference_reach * 1e3);
    std::printf("  settled    %s after %.2f s simulated\n", r.settled ? "yes" : "NO", r.settle_time);
  }
  return r.settled ? 0 : 4;
}

}  // namespace cablepath::cli
