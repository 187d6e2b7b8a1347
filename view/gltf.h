// cablepath view: a recorded cable, the robot's link geometry and the fixtures as one glTF 2.0
// binary (.glb; docs/VIEW.md). Metres, the robot's world frame turned by the root node "cell" so
// that the scenario's up (against its gravity) is glTF's +Y. The links, the cable's sub-segments and the extreme markers are animated over the
// motion; the scene's extras ("cablepath") carry what a viewer needs besides the geometry: the
// choice, the thresholds, per-sample curvature, stretch and contact impulse of each sub-segment,
// the conditions' trace over time and the motion's poses.
#pragma once

#include <exception>
#include <string>
#include <vector>

#include "view/recording.h"

namespace cablepath {

// A named instant of the motion (a transit pose reached: start, pick, place, ...).
struct MotionPose {
  std::string name;
  double time = 0.0;  // s
};

// The instants at which the arm arrives at a pose and dwells (no joint moves between two samples),
// named after the motion's transit poses when their count matches ("pose 1", ... otherwise).
std::vector<MotionPose> MotionPoses(const MotionSpec& spec, const Motion& motion);

// The scene's up in the robot's world frame: against gravity (RunOptions::gravity), +z when
// gravity is zero or not finite.
Vec3 SceneUp(const Vec3& gravity);
// The root node's rotation: `up` (a unit vector in the robot's world frame) to glTF's +Y.
Quat RootRotation(const Vec3& up);

struct GlbOptions {
  int cylinder_sides = 12;  // facets of the cable's sub-segment cylinders
  int link_cylinder_sides = 32;
  void Validate() const;  // throws std::invalid_argument naming the field and value
};

// The .glb bytes. Deterministic: the same inputs give the same bytes. Throws std::runtime_error
// if the glTF writer fails.
std::vector<unsigned char> BuildGlb(const Scenario& sc, const MotionSpec& spec, const Motion& motion,
                                    const Recording& rec, const GlbOptions& options = {});

// One view of a study: `choice` recorded over `motion` (RecordCable, default options) and made a
// .glb (BuildGlb, default options).
struct ViewJob {
  const MotionSpec* spec = nullptr;
  const Motion* motion = nullptr;
  CableChoice choice;
};
struct ViewGlb {
  std::vector<unsigned char> bytes;
  std::exception_ptr error;  // what the job threw (then no bytes)
};
// Each job's .glb, in order, the jobs run on `threads` threads (0: OpenMP's default), one job per
// thread at a time: each job's bytes are the ones it gives alone, at any thread count. Every job
// runs; one that throws fails alone.
std::vector<ViewGlb> BuildViewGlbs(const Scenario& sc, const std::vector<ViewJob>& jobs, int threads);

// Writes bytes to `path` atomically. Throws std::runtime_error naming the file.
void WriteBinaryFile(const std::string& path, const std::vector<unsigned char>& bytes);

}  // namespace cablepath
