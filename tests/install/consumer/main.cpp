// Embeds the installed solver: hangs a short cantilever and checks that it sags.
#include <cstdio>

#include "cable/cable.h"

int main() {
  using namespace cablepath;
  CableProperties props;
  const Cable seg = Cable::Cantilever(props, 10, Vec3(0, 0, -9.8));
  ChainState state = ChainState::AtRest(seg.StraightPoses(Pose{}));
  ChainWorkspace ws(seg.model());
  StepOptions opt;
  for (int i = 0; i < 100; ++i) Step(seg.model(), state, opt, ws);
  const double z = state.p.back().z();
  std::printf("consumer: tip body z = %.6f m after %d steps\n", z, 100);
  return (state.status.ok() && z < 0.0) ? 0 : 1;
}
