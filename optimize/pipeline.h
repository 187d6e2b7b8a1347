// cablepath optimize: the paper's pipeline (Sec. 2.2-2.3) for one motion.
//   D0,n (Eq. 2): every (S_{n,i}, P_{n,j}, P_{n+1,k}) of segment n, each simulated over Theta(t);
//   D1,n (Eq. 3): those meeting Conditions 1-3;
//   D2,n (Eqs. 4-5): those whose R-neighbours along S are all in D1,n, with i - R >= 1, i + R <= I;
//   D3   (Eq. 6): combinations of D2,n that share the configuration of every joining guide;
//   d*   (Eq. 7): the combination with the fewest sub-segments, ties broken by the margins.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "optimize/scenario.h"

namespace cablepath {

// One parameter vector of a segment and what its simulation gave.
struct PvRecord {
  int s_index = 0;                 // i (0-based) into the segment's S candidates
  int config_a = 0, config_b = 0;  // j, k (0-based) into the two guides' candidates
  RunRecord run;
  bool done = false;  // simulated (or read back from a checkpoint); false: pruned
                      // (not_simulated), its window decided without it
  bool in_d1 = false, in_d2 = false;
  std::string violated;  // "" or the failed conditions: impulse, stretch, curvature, diverged, ...
};

struct SegmentResult {
  std::string name;
  int num_s = 0, num_a = 0, num_b = 0;  // I_n, J_n, J_{n+1}
  std::vector<PvRecord> pvs;            // index (i * J_n + j) * J_{n+1} + k
  int d0 = 0, d1 = 0, d2 = 0;           // d1: of the PVs simulated (pruning skips the rest)
  // How this invocation came by the records: read back from the checkpoint, or simulated here;
  // d0 - restored - simulated were decided without simulating (pruning, OptimizeMotion).
  int restored = 0, simulated = 0;
  // Of `simulated`, the PVs run in a group of two or more of one build (OptimizeOptions::lanes).
  // It depends on the threads' timing, never any record.
  int grouped = 0;
  int Index(int i, int j, int k) const { return (i * num_a + j) * num_b + k; }
};

// Margins of a PV or combination (larger is better): Impulse_th - impulse (N s),
// Stretch_th - stretch, curvature - Curvature_th (m).
struct Margins {
  double impulse = 0, stretch = 0, curvature = 0;
};

struct Combination {
  std::vector<int> s_index;  // per segment
  std::vector<int> config;   // per guide
  int total_sub_segments = 0;
  Margins margins;  // the worst over the segments
};

struct MotionResult {
  std::string name;
  std::vector<SegmentResult> segments;
  long long d3 = 0;
  std::optional<Combination> best;
  // Whole-cable mode (Sec. 5.2) only: every combination, its S index per segment then its
  // configuration per guide, and its record.
  bool whole_cable = false;
  long long whole_d0 = 0, whole_d1 = 0, whole_d2 = 0;
  // Of the whole cables simulated, those run in a group of two or more of one build
  // (OptimizeOptions::lanes; as SegmentResult::grouped, never a record).
  long long whole_grouped = 0;
  struct WholePv {
    std::vector<int> digits;
    RunRecord run;
    bool in_d1 = false, in_d2 = false;
    std::string violated;
  };
  std::vector<WholePv> whole_pvs;
};

// Start states by segment and PV index, shared by the motions of one run: motions that start at
// the same Theta(0) settle each PV once (sim/cable_run.h, StartState). Motions run side by side
// (OptimizeMotions) may run one PV at once: a run that finds its PV's start state computed at its
// Theta(0) reads it beside any other such run; a run that would compute (and write) it claims the
// slot alone; a run that finds the slot written, or read while it would write, runs that PV
// without it (the same record either way).
struct StartStateCache {
  std::vector<std::vector<StartState>> segments;
  // By segment and PV index: 0 free, -1 a run writes the slot, n > 0 that many runs read it.
  std::vector<std::vector<int>> held;
  // The slot for a run of its PV at Theta(0) = q0, now the caller's to read (it holds a start
  // state computed at q0: a run of the PV then only reads it) or to write (alone), or null.
  // Thread-safe.
  StartState* Claim(int segment, int64_t index, const Eigen::VectorXd& q0);
  void Release(int segment, int64_t index);

 private:
  std::mutex mu_;
};

// The segment pipeline's per-motion set-up, made once in a study by OptimizeMotion(s) and used by
// the programs (OptimizeProgram) that follow: each motion's links' poses over the motion and its
// open checkpoints (reopening them read, checked and rewrote every record a second time: 0.18 s
// of a 4.2 s default study on two threads). Opaque; not copyable. A motion's set-up keeps the
// options of the call that made it, and the motion it was made for (by reference): the motions
// given to OptimizeMotion(s) must outlive the cache (RunStudy's do); a program reuses a set-up only
// for a motion of the same name and samples, and never adds one.
class MotionSetups {
 public:
  MotionSetups();
  ~MotionSetups();
  MotionSetups(const MotionSetups&) = delete;
  MotionSetups& operator=(const MotionSetups&) = delete;
  struct Impl;
  Impl& impl() { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

struct OptimizeOptions {
  int threads = 0;                         // 0: OpenMP's default
  std::string checkpoint_dir;              // "" = no checkpoint
  bool progress = true;                    // progress with ETA on stderr
  StartStateCache* start_cache = nullptr;  // optional, reused across motions (segment pipeline)
  MotionSetups* setups = nullptr;          // optional, reused by the programs after the motions
  // Simulate every PV of D0. By default (false) the segment pipeline simulates only the PVs that
  // can still change D2 (exact pruning, OptimizeMotion): D2, D3 and d* are identical either way.
  bool exhaustive = false;
  // PVs (checkpoint name, PV index) to simulate first, one at a time: the suspects of a crashed
  // worker (docs/RELIABILITY.md), so that a second crash names one PV. No effect on any result.
  std::set<std::pair<std::string, int64_t>> isolate;
  // Candidates of one cable build (a segment's PVs with the same sub-segments) a thread steps
  // together (RunCables, one per SIMD lane): 1 (each alone) or kBatchLanes. With kBatchLanes a
  // thread takes up to 4 x kBatchLanes queued PVs of one build at a time, settles them one after
  // another and steps those that get past t = 0 kBatchLanes at a time. No effect on any result.
  int lanes = kBatchLanes;
};

// The threads a study runs on: opt.threads, or OpenMP's default where it is 0.
int ThreadsOf(const OptimizeOptions& opt);

// Runs job(0) .. job(n - 1) on `threads` threads (0: OpenMP's default), each once, handed out in
// index order as threads free up: work across candidates outside the pipeline (the study's views).
// Each job must write only its own results, so that they are the same at any thread count. Every
// job runs; then the exception of the first job (by index) that threw, if any, is rethrown.
void ForEachParallel(int n, int threads, const std::function<void(int)>& job);

// A program (ProgramSpec): its motions optimised as one. A PV is in the program's D1 of a segment
// only if it meets Conditions 1-3 in every motion; D2 (Eqs. 4-5), D3 (Eq. 6) and d* (Eq. 7)
// follow unchanged, with each PV's margins the worst over the motions.
struct ProgramPv {
  int rejected_in = -1;  // the first motion (index into ProgramResult::motions) whose record fails it; -1 none
  int runs = 0;          // motions with a record of it (simulated or restored)
  // In the program's D1: the motion that gave each worst extreme of the combined record.
  int impulse_in = -1, stretch_in = -1, curvature_in = -1;
};

// A member motion's own d* (from its per-motion optimisation) over the program's other motions:
// where one of its segments' D2 windows fails (the planned length checked first).
struct OptimumCheck {
  int motion = -1;  // whose d* (index into ProgramResult::motions)
  struct Failure {
    int motion = -1;       // where it fails (index into ProgramResult::motions)
    int segment = -1;      // the first segment (in cable order) that fails there
    int s_offset = 0;      // 0: the planned length; +-1..R: a length of its D2 window
    std::string violated;  // the failed conditions
    double time = -1.0;    // s: when the first of them reached its extreme (-1: not a condition)
  };
  std::vector<Failure> fails;  // one per other motion in which it fails, as listed; empty: it holds in all
};

struct ProgramResult {
  std::string name;
  std::vector<std::string> motions;  // as listed in the program
  // The program's segments, D1, D2, D3 and d*: per PV the worst record over the motions where it
  // meets the conditions in all of them, else the rejecting motion's record; `simulated` and
  // `restored` count PV runs over all the motions.
  MotionResult combined;
  std::vector<std::vector<ProgramPv>> pvs;  // per segment, as SegmentResult::pvs
  std::vector<long long> runs;              // per motion: PVs with a record in it
  std::vector<long long> rejected;          // per motion: PVs it is the first (as listed) to reject
  std::vector<OptimumCheck> optima;         // only where the per-motion results were given
};

// One checkpoint file of a study: its name in the checkpoint folder, its fingerprint (the build,
// every input file's digest, the motion and the segment) and the number of PVs it covers.
struct CheckpointId {
  std::string name;
  uint64_t fingerprint = 0;
  int64_t num_pvs = 0;
};
// The checkpoints OptimizeMotion (or, with `whole_cable`, OptimizeWholeCable) writes for a motion.
// Throws std::runtime_error if an input file cannot be read.
std::vector<CheckpointId> StudyCheckpoints(const Scenario& sc, const std::string& motion, bool whole_cable);

// Condition check of Eq. 3. Condition 1 is read as impulse <= Impulse_th (with the paper's
// Impulse_th = 0 the strict form would reject every PV, contact-free ones included).
bool MeetsConditions(const RunRecord& r, const Thresholds& t, std::string* violated);
Margins MarginsOf(const RunRecord& r, const Thresholds& t);

// Eqs. 4-5 over one segment's D1 flags (indexed as SegmentResult::Index).
std::vector<bool> RobustFilter(const std::vector<bool>& d1, int num_s, int num_a, int num_b, int r);
// Eqs. 4-5 over a mixed-radix index (the first digit varying slowest): a PV is robust if it is in
// D1 with all its R-neighbours along every axis in `axes`, inside the border on each of them.
// RobustFilter is the segment's case (radix I_n, J_n, J_{n+1}; axis 0); the whole cable's
// (Sec. 5.2) has one S axis per segment.
std::vector<bool> RobustFilterAlong(const std::vector<bool>& d1, const std::vector<int>& radix,
                                    const std::vector<int>& axes, int r);

// The failed conditions' first extreme: when the record reached the extreme of the first
// condition named in `violated` (impulse, stretch or curvature); -1 if it names none of them.
double ViolationTime(const RunRecord& r, const std::string& violated);

// Eqs. 6-7: counts D3 and finds d* among the segments' D2 sets. `num_configs` per guide.
void JoinSegments(const std::vector<SegmentResult>& segs, const std::vector<int>& sub_segments_of, const Scenario& sc,
                  long long* d3, std::optional<Combination>* best);

// Runs D0..d* for one motion, in parallel over PVs. Each PV is independent: a PV whose simulation
// throws or diverges is recorded as failed with its reason. Unless opt.exhaustive, the PVs run in
// 2R+1 rounds and a PV is skipped once every D2 window (Eq. 4) holding it has a failure. With a checkpoint folder, finished
// PVs are appended there as they finish and read back on the next run with the same scenario.
MotionResult OptimizeMotion(const Scenario& sc, const Motion& motion, const OptimizeOptions& opt);
// OptimizeMotion for several motions at once, their PVs in one pool: a motion's last rounds (few
// PVs, each round of a column waiting on the one before) run beside the next motion's first, so
// that no thread idles between motions. The results, in the motions' order, are OptimizeMotion's
// for each (the same records, bit for bit). Motions of one name (one motion's checkpoints) are
// refused (std::invalid_argument).
std::vector<MotionResult> OptimizeMotions(const Scenario& sc, const std::vector<const Motion*>& motions,
                                          const OptimizeOptions& opt);

// Runs D0..d* for a program over its motions (`motions`: built from the program's motions, in its
// order), sharing the per-motion checkpoints of OptimizeMotion. A PV that failed in one motion is
// simulated in no other; unless opt.exhaustive, the PVs run in OptimizeMotion's 2R+1 rounds with
// a PV skipped once every D2 window holding it has a failure in any motion, and in each round the
// motions that rejected the most PVs in the earlier rounds go first. D1, D2, D3 and d* equal the
// intersection of the per-motion D1 sets. `own`, if given (one per motion, or null), are the
// motions' own results of this run: their records are reused, and each own d* is checked over the
// program's other motions (simulating its PVs where no record exists).
ProgramResult OptimizeProgram(const Scenario& sc, const ProgramSpec& program, const std::vector<Motion>& motions,
                              const OptimizeOptions& opt, const std::vector<const MotionResult*>& own = {});

// Sec. 5.2: every combination of all segments' S and all guides' configurations, the whole cable
// simulated at once; D1/D2 as above with R-neighbours along each segment's S.
MotionResult OptimizeWholeCable(const Scenario& sc, const Motion& motion, const OptimizeOptions& opt);

}  // namespace cablepath
