// cablepath cable: the Appendix experiment. One end clamped horizontally, the cable settles under
// gravity (and an optional tip load), and the tip drop is compared with the elastica.
#pragma once

#include "cable/properties.h"
#include "engine/solver.h"

namespace cablepath {

struct CantileverRun {
  double length = 0.1;      // m, free length from the clamp face (a multiple of the pitch)
  double tip_load = 0.0;    // N, downwards, at the free end
  double gravity = 9.8;     // m/s^2 (the Appendix uses 9.8)
  double max_time = 30.0;   // s, simulated time allowed to settle
  double speed_tol = 1e-5;  // m/s, settled when every body is slower for 40 ms (and 20 steps)
  StepOptions step;         // solver options for the settling run
  // Throws std::invalid_argument naming the field and value.
  void Validate(const CableProperties& props) const;
};

struct CantileverResult {
  int sub_segments = 0;
  double tip_drop = 0.0;        // m, positive downwards
  double tip_reach = 0.0;       // m, horizontal distance from the clamp face
  double reference_drop = 0.0;  // m, inextensible elastica
  double reference_reach = 0.0;
  bool settled = false;
  double settle_time = 0.0;  // s, simulated
  SimStatus status;
};

CantileverResult RunCantilever(const CableProperties& props, const CantileverRun& run);

}  // namespace cablepath
