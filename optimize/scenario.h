// cablepath optimize: the scenario file (YAML; docs/SCENARIO.md): robot, fixtures, motions, cable,
// guides with their candidate configurations, segments with their S candidates, thresholds,
// robustness and the simulation settings. Loaded and validated as a whole before anything runs.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "cable/properties.h"
#include "calibrate/markers.h"
#include "collision/world.h"
#include "robot/motion.h"
#include "robot/robot_model.h"
#include "sim/cable_run.h"

namespace cablepath {

// One guide configuration P (paper, Sec. 3.3): position (m) and roll/pitch/yaw (rad) in the
// guide's attachment frame on its link.
struct GuideConfig {
  Vec3 xyz = Vec3::Zero();  // m
  Vec3 rpy = Vec3::Zero();  // rad
  Pose ToPose() const;
};

struct GuideSpec {
  std::string name;
  std::string link;
  int link_index = -1;
  std::vector<GuideConfig> candidates;  // P_{n,1..J_n}
};

struct SegmentSpec {
  std::string name;
  int from = -1, to = -1;         // guide indices
  std::vector<int> sub_segments;  // S_{n,1..I_n}, an arithmetic progression
};

struct MotionSpec {
  std::string name;
  enum class Kind { kCsv, kTransit, kPickAndPlace } kind = Kind::kPickAndPlace;
  std::string csv;                 // kCsv
  std::vector<TransitPose> poses;  // kTransit, kPickAndPlace (generated)
  Eigen::VectorXd seed_deg;        // IK seed of the first Cartesian pose
};

// A robot program: motions the robot runs one after another with one dress pack, optimised as one
// (a PV belongs to the program's D1 only if it meets Conditions 1-3 in each of them).
struct ProgramSpec {
  std::string name;
  std::vector<int> motions;  // indices into Scenario::motions, as listed
};

enum class Margin { kImpulse, kStretch, kCurvature };

struct Thresholds {
  double impulse = 0.0;      // N s, Impulse_th (Condition 1: max impulse <= this)
  double stretch = 1.02;     // ratio, Stretch_th (Condition 2: max stretch < this)
  double curvature = 0.048;  // m, Curvature_th (Condition 3: min radius >= this)
};

// A time at which `simulate` writes the markers (docs/SCENARIO.md, `marker_times`): given in
// seconds, or as a transit pose of the motion (the end of its dwell), or halfway between leaving
// a pose and arriving at the next.
struct MarkerTime {
  std::string label;   // markers.csv's pose column: "<t>s", the pose's name, or "A..B"
  std::string key;     // its scenario key, for errors (e.g. simulate.marker_times[1])
  double time = -1.0;  // s, when given in seconds
  int pose = -1;       // index of the transit pose (MotionSpec::poses)
  int pose_to = -1;    // with `pose`: halfway from `pose` to this one (the next)
};

// Optional fixed cable for `cablepath simulate`.
struct SimulateSpec {
  bool present = false;
  std::string motion;
  std::vector<int> sub_segments;         // one per segment
  std::vector<GuideConfig> guides;       // one per guide
  std::vector<double> snapshot_times;    // s
  std::vector<MarkerSpec> markers;       // default: one at the middle of each segment
  std::vector<MarkerTime> marker_times;  // default: pick, pick..place, place, or the snapshot times
};

// Limits on every count derived from a scenario, checked at load before anything is allocated
// or run (docs/RELIABILITY.md, "Limits"); an input beyond one is refused naming its key.
struct ScenarioLimits {
  static constexpr int kMaxSubSegments = kMaxSubSegmentsPerSegment;  // cable/properties.h
  static constexpr int kMaxSubSegmentCandidates = 1000;              // S candidates per segment
  static constexpr long long kMaxGuideCandidates = 100000;           // configurations per guide
  static constexpr long long kMaxPvs = 10000000;                     // PVs per segment, and whole cables per motion
  static constexpr int kMaxSubsteps = 1000;
  static constexpr int kMaxThreads = 256;                                       // --threads (docs/RELIABILITY.md)
  static constexpr int kMaxIterations = 1000;                                   // iterations per substep
  static constexpr int kMaxSettleIterations = 100000;                           // settle_max_iterations
  static constexpr long long kMaxSettleSteps = 1000000;                         // settle_s / settle_dt_s
  static constexpr long long kMaxMotionSamples = kMaxMotionSamplesOfAnyMotion;  // robot/motion.h
  // Largest stiffness-to-inertia ratio k h^2 / m of a joint spring at the longest step h of the
  // solvers (the equilibrium solve's max_step): beyond it the step's mass term falls below the
  // rounding of k h^2 (1e16 relative) and the linear solves lose every digit.
  static constexpr double kMaxStiffnessRatio = 1e14;
};

struct Scenario {
  std::string file;  // the scenario's path
  // Every file the scenario reads (itself, the URDF, its collision meshes, fixture meshes, motion
  // CSVs) and the folders meshes are looked up in: the inputs that outputs may never overwrite,
  // and the files whose digests the checkpoints' fingerprint covers.
  std::vector<std::string> input_files;
  std::vector<std::string> input_folders;
  std::shared_ptr<const RobotModel> robot;
  std::string tool_link;
  MotionLimits limits;
  std::vector<Fixture> fixtures;
  std::vector<MotionSpec> motions;
  std::vector<ProgramSpec> programs;
  CableProperties cable;
  std::vector<GuideSpec> guides;      // in cable order G_1 .. G_N
  std::vector<SegmentSpec> segments;  // C_n between guides n and n+1
  Thresholds thresholds;
  int robustness = 2;  // R
  std::vector<Margin> tie_break = {Margin::kImpulse, Margin::kStretch, Margin::kCurvature};
  RunOptions run;  // simulation settings
  bool stop_at_first_violation = true;
  SimulateSpec simulate;

  // The motion's joint-angle time series at the simulation step. Throws std::runtime_error naming
  // the motion and what failed (unreachable pose, CSV error).
  Motion BuildMotion(const MotionSpec& spec) const;
  int MotionIndex(const std::string& name) const;
  int ProgramIndex(const std::string& name) const;
  // input_files then input_folders: what an output may never be or lie inside (CheckOutputPath).
  std::vector<std::string> Inputs() const;  // throws std::runtime_error naming the programs
  // The simulate section's marker times in seconds on `motion` (built from simulate.motion).
  // Throws std::runtime_error naming the file, the key and the value for a time after the end.
  std::vector<double> MarkerTimes(const Motion& motion) const;
  // Throws std::runtime_error naming the key for a simulate.snapshot_times_s entry that no step
  // of `motion` is nearest to (after its end).
  void CheckSnapshotTimes(const Motion& motion) const;
};

// Loads and validates. Throws std::runtime_error naming the file, the key path and the value.
Scenario LoadScenario(const std::string& path);

}  // namespace cablepath
