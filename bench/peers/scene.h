// cablepath_peers: the two scenes every engine simulates, and the discrete cable model they share.
//
// The model is cablepath's (docs/MODEL.md): S rigid sub-segments of one pitch, joined by the
// paper's 6-DoF virtual joints (Eq. 1); a joint at a clamp face lumps half a pitch, so its springs
// and dampers are twice the internal ones (cable/cable.cpp, CableJoint). Rotation axes of a joint:
// x twist (kappa_phi), y and z bending (kappa_theta = kappa_psi), in the frame of its first body.
#pragma once

#include <chrono>
#include <functional>
#include <string>
#include <vector>

#include "cable/properties.h"
#include "engine/math.h"

namespace cablepath::peers {

constexpr int kSubSegments = 60;  // the paper's 300 mm torsion cable (Appendix, N = 60)

// One discrete joint as every engine must build it (cablepath's own numbers).
struct JointConstants {
  double k_lin, k_twist, k_bend;  // N/m, N m/rad, N m/rad
  double c_lin, c_rot;            // N s/m, N m s/rad
};
inline JointConstants Joint(const CableProperties& p, bool clamp) {
  const double f = clamp ? 2.0 : 1.0;
  return {f * p.stiffness_xyz, f * p.stiffness_twist, f * p.stiffness_bend, f * p.damping_xyz, f * p.damping_rot};
}
// A sub-segment's mass and principal inertia (cable/cable.cpp, SubSegmentBody).
inline double SubMass(const CableProperties& p) { return p.mass_per_length * p.pitch; }
inline Vec3 SubInertia(const CableProperties& p) {
  const double m = SubMass(p), r = 0.5 * p.diameter, l = p.pitch;
  return Vec3(0.5 * m * r * r, m * (3 * r * r + l * l) / 12.0, m * (3 * r * r + l * l) / 12.0);
}

// Scene (a): clamped horizontally at the origin along +x, released straight at rest, gravity -z;
// the tip (far end of the last sub-segment) after `duration` s is compared with the elastica.
struct CantileverScene {
  CableProperties props;
  double gravity = 9.8;   // m/s^2 (Appendix)
  double duration = 0.0;  // s simulated, set by MakeCantilever
  double length() const { return kSubSegments * props.pitch; }
};

// Scene (b): hanging between guide A (fixed, at the origin, x along +x) and guide B (at
// `b_start`, x along +x), from the static equilibrium; guide B moves over `motion_s` seconds by a
// minimum-jerk profile to `b_end`, then holds for `hold_s`. Sub-segment centres are sampled every
// `sample_dt` s.
struct HangingScene {
  CableProperties props;
  double gravity = 9.8;
  Pose guide_a, b_start, b_end;
  double motion_s = 2.0, hold_s = 0.5, sample_dt = 0.1;
  std::vector<Pose> start;  // poses of all bodies (guide A, S sub-segments, guide B) at rest
  double length() const { return kSubSegments * props.pitch; }
  double duration() const { return motion_s + hold_s; }
  int samples() const;  // number of sample times (t = sample_dt, 2 sample_dt, ...)
  Pose GuideB(double t) const;
};

CantileverScene MakeCantilever();
// Solves the start state with cablepath's static equilibrium (engine/equilibrium.h).
HangingScene MakeHanging();

// One setting of an engine's step; `label` describes it for the table.
struct Setting {
  double dt = 1e-3;
  int iterations = 1;
  int variant = 0;  // engine-specific (MuJoCo: integrator)
  std::string label;
};

// What a run of a scene returns.
struct Outcome {
  bool ok = false;  // finished without a non-finite or diverged state
  std::string failure;
  double wall_s = 0.0;                     // wall time of the stepping loop only
  double sim_s = 0.0;                      // simulated time covered
  Vec3 tip = Vec3::Zero();                 // cantilever: tip position at the end
  std::vector<std::vector<Vec3>> samples;  // hanging: sub-segment centres per sample time
};

// The wall clock of an engine's stepping loop, shared by the engines: elapsed seconds, and whether
// a run of `steps` steps, at the pace of its first i + 1, would take longer than `cap_s` in all.
class LoopTimer {
 public:
  double Elapsed() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count(); }
  bool TooSlow(long long i, long long steps, double cap_s) const {
    return Elapsed() * static_cast<double>(steps) / static_cast<double>(i + 1) > cap_s;
  }

 private:
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

// An engine: runs a scene for a setting. `wall_cap_s` bounds the wall time: a run that would
// take longer stops early with ok = false and failure = "too slow".
struct Engine {
  std::string name;
  std::vector<Setting> settings;  // search order: cheapest (coarsest) first
  std::function<Outcome(const CantileverScene&, const Setting&, double wall_cap_s)> cantilever;
  std::function<Outcome(const HangingScene&, const Setting&, double wall_cap_s)> hanging;
};

Engine CablepathEngine();
#ifdef CABLEPATH_PEERS_MUJOCO
Engine MujocoEngine();
#endif
#ifdef CABLEPATH_PEERS_BULLET
Engine BulletEngine();
#endif

// Intrinsic x-y-z Euler angles (a, b, c) of R = Rx(a) Ry(b) Rz(c).
Vec3 EulerXYZ(const Mat3& r);

}  // namespace cablepath::peers
