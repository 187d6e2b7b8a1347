// cablepath python tests: the C++ side of the Python module's bit-for-bit comparisons. Runs,
// through the C++ API directly, the cases the Python tests run through the module, and prints
// every number with %.17g (enough digits to round-trip a double exactly).
//   python_reference cantilever   the `cablepath cantilever --length-mm 100 --mass-per-m 0.08
//                                 --bend-stiffness 0.071` run
//   python_reference cable        a 20-sub-segment cable between two guides, one of them moving,
//                                 stepped 500 times
#include <cstdio>
#include <string>
#include <vector>

#include "cable/cable.h"
#include "cable/cantilever.h"

namespace {

using cablepath::Vec3;

int Cantilever() {
  cablepath::CableProperties props;
  props.pitch = 5.0 * 1e-3;
  props.cylinder_length = 0.7 * props.pitch;
  props.mass_per_length = 0.08;
  props.stiffness_bend = 0.071;
  cablepath::CantileverRun run;
  run.length = 100.0 * 1e-3;
  run.step.dt = 2e-3;
  run.max_time = 60.0;
  const cablepath::CantileverResult r = cablepath::RunCantilever(props, run);
  std::printf("sub_segments %d\n", r.sub_segments);
  std::printf("tip_drop %.17g\ntip_reach %.17g\n", r.tip_drop, r.tip_reach);
  std::printf("reference_drop %.17g\nreference_reach %.17g\n", r.reference_drop, r.reference_reach);
  std::printf("settled %d\nsettle_time %.17g\n", r.settled ? 1 : 0, r.settle_time);
  return r.status.ok() ? 0 : 1;
}

// Guide B's pose at step k of 500: moving 10 mm along x and 20 mm up, turned 30 deg about y
// (the quaternion's digits as written in the Python test).
cablepath::Pose GuideB(int k) {
  const double f = k / 500.0;
  return cablepath::Pose{Vec3(0.08 + 0.01 * f, 0.0, 0.02 * f),
                         cablepath::Quat(0.96592582628906831, 0.0, 0.25881904510252074, 0.0)};
}

int CableBetweenGuides() {
  const cablepath::CableProperties props;
  const cablepath::Cable cable = cablepath::Cable::BetweenGuides(props, 20, Vec3(0, 0, -9.8));
  const std::vector<cablepath::Pose> guides = {cablepath::Pose{}, GuideB(0)};
  cablepath::ChainState state = cablepath::ChainState::AtRest(cable.InitialPoses(guides));
  cablepath::ChainWorkspace ws(cable.model());
  cablepath::StepResult result(cable.model());
  const cablepath::StepOptions options;
  for (int k = 1; k <= 500; ++k) {
    state.kinematic_target[cable.GuideBody(1)] = GuideB(k);
    cablepath::Step(cable.model(), state, options, ws, result);
  }
  for (int s = 0; s < cable.sub_segments(); ++s) {
    const int b = cable.BodyOf(s);
    std::printf("pose %d %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n", s, state.p[b].x(), state.p[b].y(),
                state.p[b].z(), state.q[b].w(), state.q[b].x(), state.q[b].y(), state.q[b].z());
  }
  const cablepath::CableMetrics m = cablepath::MeasureCable(cable, state, result);
  std::printf("max_stretch %.17g %d\n", m.max_stretch, m.max_stretch_joint);
  std::printf("min_curvature_radius %.17g %d\n", m.min_curvature_radius, m.min_curvature_joint);
  for (int j = 0; j < cable.model().num_joints(); ++j)
    std::printf("joint %d %.17g %.17g\n", j, cablepath::JointStretch(cable, state, j),
                cablepath::JointCurvatureRadius(cable, state, j));
  std::printf("time %.17g\n", state.time);
  return state.status.ok() ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string what = argc == 2 ? argv[1] : "";
  if (what == "cantilever") return Cantilever();
  if (what == "cable") return CableBetweenGuides();
  std::fprintf(stderr, "usage: python_reference cantilever|cable\n");
  return 2;
}
