// cablepath sim: one cable (its segments, lengths and guide configurations fixed) on a robot over
// one motion, recording the extremes of the paper's three conditions (Sec. 2.2, Eq. 3).
//
// Sequence: the guides are posed at Theta(0); the cable is laid between them (Cable::InitialPoses)
// and solved for its static equilibrium there, with contacts (Equilibrate); that state is t = 0.
// Then each step k moves the guides and the arm to Theta(t_k) and steps the solver. Conditions
// are recorded at t = 0 and at every step of the motion.
#pragma once

#include <cmath>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "cable/cable.h"
#include "engine/equilibrium.h"
#include "engine/solver.h"
#include "collision/cable_contacts.h"
#include "collision/world.h"
#include "robot/motion.h"
#include "robot/robot_model.h"

namespace cablepath {

// A guide on the robot: a frame fixed to a link (X_LG: the guide in the link's frame).
struct GuideFrame {
  std::string name;
  int link = -1;
  Pose X_LG;
};

struct RunOptions {
  StepOptions step;                 // step.dt must equal the motion's dt
  Vec3 gravity = Vec3(0, 0, -9.8);  // m/s^2, in the robot's world (root link) frame
  // The start state: the static equilibrium at Theta(0) (engine/equilibrium.h), with contacts.
  EquilibriumOptions equilibrium;
  // s, where the static solve does not converge: the longest the damped dynamics may then
  // settle the cable (in steps of equilibrium.first_step) before the PV fails as not settled.
  double settle_time = 10.0;
  ContactOptions contact;
  int guide_exclusion = 1;  // sub-segments next to a guide that never touch the guide's link
  // Links and fixtures (by name) the cable never touches: which pairs may touch is configurable.
  std::vector<std::string> ignored_obstacles;
  // Stop at the first step that violates a limit below (the record then holds the extremes up
  // to that step): a candidate that fails once fails (paper, Eq. 3). Infinity / -1 = no limit.
  double stop_impulse = INFINITY;  // N s: stop when an impulse exceeds this
  double stop_stretch = INFINITY;  // ratio: stop when a stretch rate reaches this
  double stop_curvature = -1.0;    // m: stop when a curvature radius falls below this
  void Validate() const;
};

// Where and when an extreme occurred.
struct Extreme {
  double value = 0.0;
  double time = -1.0;  // s from the start of the motion
  int index = -1;      // sub-segment (impulse) or joint (stretch, curvature)
};

// kTooShort: a segment is shorter than the distance between its guides at Theta(0), so the cable
// cannot be installed (not simulated). kNotSettled: the start state did not converge to a static
// equilibrium within the settling bounds (the motion is not run). kContactQueryFailed: FCL could
// not answer a contact query (an exception or a non-finite distance); a query that failed gives no
// impulse, so the record cannot be trusted for Condition 1. kCrashed: the process simulating the
// candidate died (an FCL assertion, a signal); written by the optimize supervisor
// (docs/RELIABILITY.md). Values are never stored as numbers (checkpoints and files use the names).
enum class RunStatus { kOk = 0, kDiverged, kFailed, kTooShort, kNotSettled, kContactQueryFailed = 16, kCrashed = 17 };

// The status's name in files (pvs.csv, checkpoints): ok, diverged, failed, too_short,
// not_settled, contact_query_failed, crashed.
const char* RunStatusName(RunStatus s);
// The status named `name`; false if no status has that name.
bool ParseRunStatus(const std::string& name, RunStatus* s);

struct RunRecord {
  RunStatus status = RunStatus::kOk;
  std::string message;    // why it diverged or failed
  Extreme max_impulse;    // N s per step, over sub-segments
  Extreme max_stretch;    // ratio
  Extreme min_curvature;  // m
  int64_t steps = 0;
  bool stopped_early = false;  // a stop_* limit was crossed (RunOptions)
  // The start state's equilibrium solve: implicit steps taken and the largest residual force on
  // a sub-segment at its end (N).
  int settle_iterations = 0;
  double settle_residual = 0.0;
  // Contact queries FCL could not answer (CableContacts::failed_queries), over the whole run.
  int64_t failed_contact_queries = 0;
};

// The outcome of settling a cable at Theta(0), reusable by every motion that starts from the same
// Theta(0) (the start state does not depend on what follows): RunCable fills an empty one, and
// with a filled one computed at the same Theta(0) skips settling and starts from it. Bit for bit
// the same run either way.
struct StartState {
  bool valid = false;
  Eigen::VectorXd q0;  // Theta(0) it was computed at (rad)
  bool settled = false;
  bool diverged = false;
  std::string message;  // why it did not settle
  int settle_iterations = 0;
  double settle_residual = 0.0;  // N
  // Contact queries FCL could not answer while settling: a run that reuses this state counts
  // them as its own (RunRecord::failed_contact_queries), as the run that computed it did.
  int64_t failed_contact_queries = 0;
  std::vector<Pose> poses;  // every body of the cable, where settling ended
};

// Called after every motion step (for the simulate command's CSV and snapshots), with that step's
// outputs (joint forces, contact planes and impulses; at t = 0, none), sized for the cable.
using StepObserver = std::function<void(double time, const Cable& cable, const ChainState& state,
                                        const StepResult& step, const CableMetrics& metrics)>;

// World poses of every link at every sample of a motion (ForwardKinematics), computed once per
// motion and shared read-only by all the candidates run over it.
std::vector<std::vector<Pose>> LinkPosesOverMotion(const RobotModel& robot, const Motion& motion);

// Runs the cable over the motion. Bad configuration (mismatched sizes, dt) throws
// std::invalid_argument; a simulation that diverges is a record with status kDiverged. A segment
// whose guides are farther apart at Theta(0) than its length cannot be installed: it is not
// simulated; its record has status kTooShort and holds that stretch (chord / length) at t = 0.
// `link_poses` (from LinkPosesOverMotion) saves the forward kinematics at every step.
RunRecord RunCable(const RobotModel& robot, const std::shared_ptr<const CollisionWorld>& world,
                   const CableProperties& props, const std::vector<GuideFrame>& guides,
                   const std::vector<int>& sub_segments, const Motion& motion, const RunOptions& options,
                   const StepObserver& observer = nullptr, const std::vector<std::vector<Pose>>* link_poses = nullptr,
                   StartState* start = nullptr);

// One of several cables RunCables runs together: its guides and, optionally, its start state (as
// RunCable's `start`).
struct CableJob {
  std::vector<GuideFrame> guides;
  StartState* start = nullptr;
};

// What RunCables works on from now on, by job index: one job's start state (its static solve),
// or every job stepped together from here, those whose start states' damped dynamics are stepped
// first and then those whose motions are stepped with them (kStartState); the jobs whose motions
// are stepped together from here (kMotion, told before a kStartState call that names them too).
// The last call names every job the run works on until the next.
enum class RunPhase { kStartState, kMotion };
using RunWatch = std::function<void(RunPhase phase, std::span<const size_t> jobs)>;

// Runs one cable build (the same properties and sub-segments per segment) through each job's
// guides over the motion, as RunCable runs each: the start states' static solves one job after
// another, their damped dynamics (where a static solve does not converge) stepped together (a
// cable of several segments settles its segments alone, each with its own model), then the
// motions of the jobs that get past t = 0 stepped together (StepBatch, kBatchLanes at a time; a
// job leaves when its start state or its record is decided, and the next one still stepping
// takes its lane). At most kCablesAtOnce jobs are settling or stepping at once; the next job
// starts as one of them ends, whatever motion step the others are at. Each record is bit for bit
// the one RunCable gives for that job, whatever the other jobs are. Never throws: a job whose
// inputs RunCable would refuse, or whose run throws, gets a kFailed record with the reason, and
// the other jobs run on. `watch` (may be empty) is told as each job's start state begins, and,
// before a step, whenever the jobs that step works on changed.
std::vector<RunRecord> RunCables(const RobotModel& robot, const std::shared_ptr<const CollisionWorld>& world,
                                 const CableProperties& props, std::span<const CableJob> jobs,
                                 const std::vector<int>& sub_segments, const Motion& motion, const RunOptions& options,
                                 const std::vector<std::vector<Pose>>* link_poses = nullptr,
                                 const RunWatch& watch = nullptr);

// Jobs settling or stepping at once in RunCables: two batches' worth, the next job starting as
// one ends, so that the lanes stay full while jobs end at different steps (most of the
// optimizer's end at t = 0), and a thread holds few of the jobs that outlast the rest (sixteen
// took the default study 0.2 s longer on two threads).
inline constexpr size_t kCablesAtOnce = 2 * static_cast<size_t>(kBatchLanes);

// RunCables' jobs as a stream: `next` gives the next job (false: none for now; it is asked again
// while fewer than kCablesAtOnce jobs are running, and the run ends when it gives none and none
// is running), and `done` takes job j's record (j counts the jobs `next` gave, from 0) as soon
// as it is decided, in no set order.
struct CableJobFeed {
  std::function<bool(CableJob& job)> next;
  std::function<void(size_t job, RunRecord record)> done;
};

// RunCables over a feed: the same records, each handed to feed.done as it is decided (within
// the step that decides it). Throws only what `feed` throws, and then leaves at once: the jobs
// given and not done are lost.
void RunCableFeed(const RobotModel& robot, const std::shared_ptr<const CollisionWorld>& world,
                  const CableProperties& props, const CableJobFeed& feed, const std::vector<int>& sub_segments,
                  const Motion& motion, const RunOptions& options,
                  const std::vector<std::vector<Pose>>* link_poses = nullptr, const RunWatch& watch = nullptr);

}  // namespace cablepath
