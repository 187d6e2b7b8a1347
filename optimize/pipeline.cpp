#include "optimize/pipeline.h"

#include <omp.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>
#include <thread>

#include "optimize/checkpoint.h"
#include "optimize/files.h"
#include "optimize/journal.h"
#include "optimize/supervisor.h"

namespace cablepath {

bool MeetsConditions(const RunRecord& r, const Thresholds& t, std::string* violated) {
  std::string v;
  auto add = [&](const char* what) { v += (v.empty() ? "" : "+") + std::string(what); };
  if (r.status == RunStatus::kDiverged) add("diverged");
  if (r.status == RunStatus::kFailed) add("failed");
  if (r.status == RunStatus::kTooShort) add("too_short");
  if (r.status == RunStatus::kNotSettled) add("not_settled");
  if (r.status == RunStatus::kContactQueryFailed) add("contact_query_failed");
  if (r.status == RunStatus::kCrashed) add("crashed");
  if (r.max_impulse.value > t.impulse) add("impulse");            // Condition 1
  if (!(r.max_stretch.value < t.stretch)) add("stretch");         // Condition 2
  if (!(r.min_curvature.value >= t.curvature)) add("curvature");  // Condition 3
  if (violated) *violated = v;
  return v.empty();
}

Margins MarginsOf(const RunRecord& r, const Thresholds& t) {
  return Margins{t.impulse - r.max_impulse.value, t.stretch - r.max_stretch.value, r.min_curvature.value - t.curvature};
}

std::vector<bool> RobustFilterAlong(const std::vector<bool>& d1, const std::vector<int>& radix,
                                    const std::vector<int>& axes, int r) {
  std::vector<long long> stride(radix.size());
  long long size = 1;
  for (int d = static_cast<int>(radix.size()) - 1; d >= 0; --d) {
    stride[d] = size;
    size *= radix[d];
  }
  if (static_cast<long long>(d1.size()) != size)
    throw std::invalid_argument("RobustFilterAlong: " + std::to_string(d1.size()) + " flags for an index of size " +
                                std::to_string(size));
  std::vector<bool> d2(d1.size(), false);
  for (long long idx = 0; idx < size; ++idx) {
    bool robust = d1[idx];
    for (size_t a = 0; a < axes.size() && robust; ++a) {
      const int axis = axes[a];
      const int digit = static_cast<int>((idx / stride[axis]) % radix[axis]);
      // Eq. 5's border condition (1-based): 1 <= i - R and i + R <= I.
      if (digit - r < 0 || digit + r > radix[axis] - 1) robust = false;
      // Eq. 4: every R-neighbour along the axis, the other digits the same, must be in D1.
      for (int di = -r; di <= r && robust; ++di) robust = d1[idx + di * stride[axis]];
    }
    d2[idx] = robust;
  }
  return d2;
}

std::vector<bool> RobustFilter(const std::vector<bool>& d1, int num_s, int num_a, int num_b, int r) {
  return RobustFilterAlong(d1, {num_s, num_a, num_b}, {0}, r);
}

double ViolationTime(const RunRecord& r, const std::string& violated) {
  std::stringstream in(violated);
  std::string what;
  while (std::getline(in, what, '+')) {
    if (what == "impulse") return r.max_impulse.time;
    if (what == "stretch") return r.max_stretch.time;
    if (what == "curvature") return r.min_curvature.time;
  }
  return -1.0;
}

namespace {

Margins Worst(const Margins& a, const Margins& b) {
  return Margins{std::min(a.impulse, b.impulse), std::min(a.stretch, b.stretch), std::min(a.curvature, b.curvature)};
}

double MarginValue(const Margins& m, Margin which) {
  switch (which) {
    case Margin::kImpulse:
      return m.impulse;
    case Margin::kStretch:
      return m.stretch;
    case Margin::kCurvature:
      return m.curvature;
  }
  return 0;
}

// d* order: fewer sub-segments; then larger margins in priority order; then smaller indices.
bool Better(const Combination& a, const Combination& b, const std::vector<Margin>& priority) {
  if (a.total_sub_segments != b.total_sub_segments) return a.total_sub_segments < b.total_sub_segments;
  for (Margin m : priority) {
    const double x = MarginValue(a.margins, m), y = MarginValue(b.margins, m);
    if (x != y) return x > y;
  }
  if (a.s_index != b.s_index) return a.s_index < b.s_index;
  return a.config < b.config;
}

struct JoinSearch {
  const std::vector<SegmentResult>& segs;
  const std::vector<int>& subs_of;  // flattened: S value of (segment, i) via offsets
  const std::vector<int>& offset;
  const Scenario& sc;
  std::vector<std::vector<int>> d2_list;  // per segment: D2 PV indices
  std::vector<int> min_s_after;           // lower bound of the remaining segments' S
  Combination current;
  std::optional<Combination> best;

  int SValue(int seg, int i) const { return subs_of[offset[seg] + i]; }

  void Search(int n, int sum, const Margins& worst) {
    if (n == static_cast<int>(segs.size())) {
      Combination c = current;
      c.total_sub_segments = sum;
      c.margins = worst;
      if (!best || Better(c, *best, sc.tie_break)) best = c;
      return;
    }
    for (int idx : d2_list[n]) {
      const PvRecord& pv = segs[n].pvs[idx];
      if (n > 0 && pv.config_a != current.config[n]) continue;  // Eq. 6: shared guide config
      const int s = SValue(n, pv.s_index);
      if (best && sum + s + min_s_after[n + 1] > best->total_sub_segments) continue;
      current.s_index[n] = pv.s_index;
      current.config[n] = pv.config_a;
      current.config[n + 1] = pv.config_b;
      Search(n + 1, sum + s, Worst(worst, MarginsOf(pv.run, sc.thresholds)));
    }
  }
};

}  // namespace

void JoinSegments(const std::vector<SegmentResult>& segs, const std::vector<int>& sub_segments_of, const Scenario& sc,
                  long long* d3, std::optional<Combination>* best) {
  const int n = static_cast<int>(segs.size());
  std::vector<int> offset(n, 0);
  for (int m = 1; m < n; ++m) offset[m] = offset[m - 1] + segs[m - 1].num_s;
  // |D3| by dynamic programming over the joining guides' configurations (Eq. 6).
  std::vector<long double> count(segs[0].num_a, 1.0L);
  for (int m = 0; m < n; ++m) {
    std::vector<long double> next(segs[m].num_b, 0.0L);
    for (const PvRecord& pv : segs[m].pvs)
      if (pv.in_d2) next[pv.config_b] += count[pv.config_a];
    count = next;
  }
  long double total = 0;
  for (long double c : count) total += c;
  *d3 = static_cast<long long>(total);
  JoinSearch js{segs, sub_segments_of, offset, sc, {}, {}, {}, {}};
  js.d2_list.resize(n);
  js.min_s_after.assign(n + 1, 0);
  for (int m = 0; m < n; ++m) {
    int mn = std::numeric_limits<int>::max();
    for (size_t i = 0; i < segs[m].pvs.size(); ++i)
      if (segs[m].pvs[i].in_d2) {
        js.d2_list[m].push_back(static_cast<int>(i));
        mn = std::min(mn, js.SValue(m, segs[m].pvs[i].s_index));
      }
    if (js.d2_list[m].empty()) {
      best->reset();
      return;
    }
    js.min_s_after[m] = mn;
  }
  for (int m = n - 1; m >= 0; --m) js.min_s_after[m] += js.min_s_after[m + 1];
  js.current.s_index.assign(n, 0);
  js.current.config.assign(n + 1, 0);
  js.Search(0, 0, Margins{INFINITY, INFINITY, INFINITY});
  *best = js.best;
}

namespace {

// A checkpoint's file name: the names made safe for a file name, with a digest of the raw names
// where that changed them, so that two names never share one file.
std::string CheckpointName(const std::string& motion, const std::string& part) {
  return FileSafePair(motion, ".", part);
}

// Fault injection for the reliability tests (docs/RELIABILITY.md): the environment variable
// `var` set to MOTION:PART:INDEX names one PV (PART a segment's name, or "whole").
bool InjectedFault(const char* var, const std::string& motion, const std::string& part, long long index) {
  const char* v = std::getenv(var);
  return v != nullptr && std::string(v) == motion + ":" + part + ":" + std::to_string(index);
}

// The injected faults that end or stop the process in the named PV: a crash (abort), SIGKILL, a
// hang (until a signal ends the process).
void InjectedProcessFaults(const std::string& motion, const std::string& part, long long index) {
  if (InjectedFault("CABLEPATH_INJECT_CRASH", motion, part, index)) std::abort();
  if (InjectedFault("CABLEPATH_INJECT_KILL", motion, part, index)) ::raise(SIGKILL);
  if (InjectedFault("CABLEPATH_INJECT_HANG", motion, part, index))
    for (;;) ::pause();
}

RunOptions PvRunOptions(const Scenario& sc) {
  RunOptions o = sc.run;
  if (sc.stop_at_first_violation) {
    o.stop_impulse = sc.thresholds.impulse;
    o.stop_stretch = sc.thresholds.stretch;
    o.stop_curvature = sc.thresholds.curvature;
  }
  return o;
}

// Runs one PV; never throws (No exception crosses the OpenMP region).
RunRecord RunPv(const Scenario& sc, const std::shared_ptr<const CollisionWorld>& world, const Motion& motion,
                const std::vector<std::vector<Pose>>& link_poses, const std::vector<GuideFrame>& guides,
                const std::vector<int>& subs, const RunOptions& opt, StartState* start = nullptr) {
  try {
    return RunCable(*sc.robot, world, sc.cable, guides, subs, motion, opt, nullptr, &link_poses, start);
  } catch (const std::exception& e) {
    RunRecord r;
    r.status = RunStatus::kFailed;
    r.message = e.what();
    return r;
  }
}

// Progress with ETA on stderr: on a terminal one line rewritten every 2 s; elsewhere (CI logs,
// files) a new line every 10 s, so that logs hold no carriage returns.
class Progress {
 public:
  Progress(std::string label, long long total, bool on)
      : label_(std::move(label)), total_(total), on_(on), tty_(isatty(fileno(stderr)) != 0) {}
  void Done(long long n_done) {
    if (!on_) return;
    const auto now = std::chrono::steady_clock::now();
    const double since = std::chrono::duration<double>(now - last_).count();
    if (since < (tty_ ? 2.0 : 10.0) && n_done < total_) return;
    if (n_done >= total_) {  // the last line, once
      if (ended_) return;
      ended_ = true;
    }
    last_ = now;
    const double el = std::chrono::duration<double>(now - start_).count();
    const double rate = (n_done - first_) / std::max(el, 1e-9);
    const double eta = rate > 0 ? (total_ - n_done) / rate : 0;
    std::fprintf(stderr, "%s[%s] %lld/%lld PVs  %.1f PV/s  ETA %dm%02ds%s", tty_ ? "\r" : "", label_.c_str(), n_done,
                 total_, rate, static_cast<int>(eta) / 60, static_cast<int>(eta) % 60, tty_ ? "   " : "\n");
    if (tty_ && n_done >= total_) std::fprintf(stderr, "\n");
  }
  void SetFirst(long long n) { first_ = n; }
  // Its clock started again, where its work begins (in a pool of several motions, after others):
  // the first call only.
  void Begin() {
    if (begun_) return;
    begun_ = true;
    start_ = last_ = std::chrono::steady_clock::now();
  }

 private:
  std::string label_;
  long long total_, first_ = 0;
  bool on_, tty_, begun_ = false, ended_ = false;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now(), last_ = start_;
};

// Exact pruning of Eqs. 4-5. A PV (i, j, k) enters D2 only if all 2R+1 lengths of its window
// i-R..i+R (same j, k) are in D1, so a length needs simulating only while some window holding it
// has no known failure. Every window holds exactly one length of each residue i mod (2R+1), so
// round r simulates, for every (j, k), the lengths of the r-th residue (fewest first) that lie in
// a still-open window. After 2R+1 rounds every open window is fully known: D2, D3 and d* equal the
// exhaustive run's.

// The residues i mod (2R+1) of a segment's lengths in round order: fewest lengths first, then by
// value.
std::vector<int> ResidueOrder(int num_s, int r) {
  const int w = 2 * r + 1;
  std::vector<std::pair<int, int>> order;
  for (int a = 0; a < w; ++a) order.emplace_back((num_s - 1 - a) / w + 1, a);
  std::sort(order.begin(), order.end());
  std::vector<int> out;
  for (const auto& o : order) out.push_back(o.second);
  return out;
}

// The PV indices (in index order) of one segment to simulate in round `round`: those `wanted`
// whose length has the round's residue and lies in a window (Eq. 5's border) without a `failed`
// member. round -1: every wanted PV, unpruned (--exhaustive).
std::vector<int> RoundCandidates(const SegmentResult& seg, const std::vector<char>& failed,
                                 const std::vector<char>& wanted, int r, int round) {
  std::vector<int> out;
  if (round < 0) {
    for (int idx = 0; idx < seg.d0; ++idx)
      if (wanted[idx]) out.push_back(idx);
    return out;
  }
  const int w = 2 * r + 1, ns = seg.num_s;
  if (ns < w) return out;  // no window fits: D2 is empty whatever is simulated
  const int residue = ResidueOrder(ns, r)[round];
  for (int j = 0; j < seg.num_a; ++j)
    for (int k = 0; k < seg.num_b; ++k)
      for (int i = residue; i < ns; i += w) {
        if (!wanted[seg.Index(i, j, k)]) continue;
        // Windows holding i: centres c with max(R, i-R) <= c <= min(ns-1-R, i+R) (Eq. 5's border).
        bool open = false;
        for (int c = std::max(r, i - r); c <= std::min(ns - 1 - r, i + r) && !open; ++c) {
          open = true;
          for (int m = c - r; m <= c + r && open; ++m) open = !failed[seg.Index(m, j, k)];
        }
        if (open) out.push_back(seg.Index(i, j, k));
      }
  std::sort(out.begin(), out.end());
  return out;
}

// One candidate to simulate: its checkpoint part (a segment's index, or 0 for the whole cable)
// and its PV index there.
using Task = std::pair<int, int64_t>;

// CandidateRunner::RunPool's `next` for a batch whose tasks make no other ready.
const auto kNoSuccessors = [](const Task&) { return std::vector<Task>{}; };

// What a run of CandidateRunner::RunPool works through after its first task: next(task) takes the
// next queued task of the first's key (false: none for now), and done(task, record) is told of
// each task's record (stored by the run) as soon as it is made.
struct TaskFeed {
  std::function<bool(Task&)> next;
  std::function<void(const Task&, const RunRecord&)> done;
};

// What every candidate over one motion shares (the collision world, the links' poses over the
// motion, the run options, the checkpoint journal) and the loop that runs a batch of them in
// parallel. Used by the segment, program and whole-cable pipelines alike.
class CandidateRunner {
 public:
  CandidateRunner(const Scenario& sc, const Motion& motion, bool whole_cable, const OptimizeOptions& opt,
                  std::shared_ptr<const CollisionWorld> world)
      : sc_(sc),
        motion_(motion),
        opt_(opt),
        world_(std::move(world)),
        link_poses_(LinkPosesOverMotion(*sc.robot, motion)),
        run_opt_(PvRunOptions(sc)),
        journal_(opt.checkpoint_dir.empty() ? std::vector<CheckpointId>{}
                                            : StudyCheckpoints(sc, motion.name, whole_cable),
                 opt.checkpoint_dir) {
    if (opt.lanes != 1 && opt.lanes != kBatchLanes)
      throw std::invalid_argument("optimize: lanes = " + std::to_string(opt.lanes) + ", expected 1 or " +
                                  std::to_string(kBatchLanes));
  }

  const PvJournal& journal() const { return journal_; }
  const Motion& motion() const { return motion_; }
  // Whether `m` is the motion it runs over (its name, step and samples).
  bool SameMotion(const Motion& m) const {
    if (&m == &motion_) return true;
    if (m.name != motion_.name || m.dt != motion_.dt || m.q.size() != motion_.q.size()) return false;
    for (size_t k = 0; k < m.q.size(); ++k)
      if (m.q[k].size() != motion_.q[k].size() || m.q[k] != motion_.q[k]) return false;
    return true;
  }

  // One cable through `guides` over the motion, with the injected faults of docs/RELIABILITY.md:
  // a crash (abort) inside the named PV, a hang, or every contact query of the named PV failing.
  // Never throws.
  RunRecord Simulate(const std::string& part, int64_t index, const std::vector<GuideFrame>& guides,
                     const std::vector<int>& subs, StartState* start) const {
    RunOptions o = run_opt_;
    InjectedProcessFaults(motion_.name, part, index);
    if (InjectedFault("CABLEPATH_INJECT_HANG_MOTION", motion_.name, part, index))
      for (;;) ::pause();  // alone: before its start state
    if (InjectedFault("CABLEPATH_INJECT_CONTACT_FAILURE", motion_.name, part, index)) {
      o.contact.inject_query_failures = true;
      start = nullptr;  // a shared start state would hide the failing queries of settling
    }
    return RunPv(sc_, world_, motion_, link_poses_, guides, subs, o, start);
  }

  // Candidates of one cable build (`subs`, the same sub-segments per segment), as Simulate runs
  // each: `first`, then (with `together`) those `feed` gives while lanes free up, their motions
  // stepped together (RunCableFeed): each record is the one Simulate gives. job_of(task) is a
  // task's cable job; store(task, record) keeps its record and returns it, and feed.done is told
  // of it at once. A candidate named by an injected contact failure runs alone; one named by an
  // injected motion hang hangs once its motion is stepped (with the others). Never throws.
  // `watch` is told which tasks are worked on (RunWatch, by their order as given: `first` 0).
  template <class JobOf, class Store>
  void SimulateStream(const std::string& part, const std::vector<int>& subs, const Task& first, bool together,
                      const TaskFeed& feed, JobOf&& job_of, Store&& store, const RunWatch& watch) const {
    if (!together) {
      const CableJob job = job_of(first);
      feed.done(first, store(first, Simulate(part, first.second, job.guides, subs, job.start)));
      return;
    }
    std::vector<Task> tasks;   // as given (the watch's positions)
    std::vector<size_t> slot;  // RunCableFeed's job -> position
    std::vector<char> stored;  // by position
    auto give = [&](size_t p, RunRecord r) {
      stored[p] = 1;
      feed.done(tasks[p], store(tasks[p], std::move(r)));
    };
    CableJobFeed jobs;
    jobs.next = [&](CableJob& job) {
      for (;;) {
        Task t = first;
        if (!tasks.empty() && !feed.next(t)) return false;
        tasks.push_back(t);
        stored.push_back(0);
        const size_t p = tasks.size() - 1;
        watch(RunPhase::kStartState, std::span<const size_t>(&p, 1));
        job = job_of(t);
        if (InjectedFault("CABLEPATH_INJECT_CONTACT_FAILURE", motion_.name, part, t.second)) {
          give(p, Simulate(part, t.second, job.guides, subs, job.start));
          continue;
        }
        InjectedProcessFaults(motion_.name, part, t.second);
        slot.push_back(p);
        return true;
      }
    };
    jobs.done = [&](size_t j, RunRecord r) { give(slot[j], std::move(r)); };
    const RunWatch to_tasks = [&](RunPhase phase, std::span<const size_t> which) {
      std::vector<size_t> at;
      for (size_t w : which) at.push_back(slot[w]);
      watch(phase, at);
      if (phase == RunPhase::kMotion)
        for (size_t p : at)
          if (InjectedFault("CABLEPATH_INJECT_HANG_MOTION", motion_.name, part, tasks[p].second))
            for (;;) ::pause();
    };
    try {
      RunCableFeed(*sc_.robot, world_, sc_.cable, jobs, subs, motion_, run_opt_, &link_poses_, to_tasks);
    } catch (const std::exception& e) {  // RunCableFeed does not throw; an allocation might
      for (size_t p = 0; p < tasks.size(); ++p) {
        if (stored[p]) continue;
        RunRecord r;
        r.status = RunStatus::kFailed;
        r.message = e.what();
        give(p, std::move(r));
      }
    }
  }

  // One runner's tasks in a pool of several (RunPool): its first tasks, and what Pool's
  // arguments of the same names do for it; `progress` and `finished` count its records.
  struct PoolPart {
    CandidateRunner* runner = nullptr;
    std::vector<Task> initial;
    std::function<void(const Task&, bool, const TaskFeed&, const RunWatch&)> run;
    std::function<int64_t(const Task&)> key;
    std::function<std::vector<Task>(const Task&)> next;
    Progress* progress = nullptr;
    long long* finished = nullptr;
    // Called (serialised) when its last task's record is in and no task of it is queued; never if
    // it had no task.
    std::function<void()> ended;
  };

  // Runs `initial` and whatever `next` adds, in parallel, without barriers: RunPool with this
  // runner's part alone.
  template <typename Run, typename Key, typename Next>
  void Pool(const std::vector<Task>& initial, Run&& run, Key&& key, Next&& next, Progress& progress,
            long long& finished) {
    std::vector<PoolPart> parts(1);
    parts[0] = PoolPart{this, initial, run, key, next, &progress, &finished, nullptr};
    RunPool(parts);
  }

  // Runs the parts' tasks on opt.threads threads (the options of the first part's runner, which
  // the others share), without barriers. A thread takes a task of the first part with one queued
  // and runs it, with opt.lanes > 1 and key(task) >= 0 together with more of the same part and key
  // (candidates of one cable build, their motions stepped opt.lanes at a time): run(task,
  // together, feed, watch) takes them from the part's next kLookAhead queued (feed.next) while it
  // has lanes free, simulates them, stores each record and tells feed.done of it at once; watch
  // (a RunWatch, by the order the run's tasks were given) is told what it works on; on two
  // threads or more, with its lanes full, a run takes no more while fewer tasks are queued, in all
  // parts, than the threads' runs could hold (threads x kCablesAtOnce), so that a study's last
  // rounds are shared by the threads as they come free instead of stepped in a second batch on
  // one. A run starts
  // on the first of the next kLookAhead queued tasks of the first part that has one whose key no
  // other run works through (two runs of one key would share its tasks and step with fewer lanes
  // each); so a part's last tasks run beside the next part's first. After each task, its part's
  // next(task) (called serialised, so it may read every finished record) returns the tasks that its
  // completion makes ready. Each task writes only its own slot; which tasks run depends only on the
  // records `next` reads, never on the order they finish in nor on which were run together or
  // beside which part. `begin` is journaled before a task and its record after it, in its part's
  // runner's journal; journal appends and progress are serialised, and neither affects any result.
  // The suspects of a crashed worker (opt.isolate) go ahead of their part's queue and each runs
  // alone (after the running tasks end, before any other starts: a run takes no more tasks while a
  // suspect is at the head of the first part with tasks queued). After the last task, throws the
  // failed checkpoint write of the first part (in their order) that had one (no task starts after a
  // failed write, in any part: those have no record).
  static void RunPool(std::vector<PoolPart>& parts) {
    constexpr size_t kLookAhead = 512;
    if (parts.empty()) return;
    const OptimizeOptions& opt = parts.front().runner->opt_;
    struct Queue {
      std::deque<Task> tasks;
      uint64_t changes = 0;   // pushes of tasks: a run that found nothing to take looks again after one
      long long pending = 0;  // tasks pushed whose records are not in yet
      bool begun = false;     // a task of it was taken
    };
    const size_t np = parts.size();
    std::vector<Queue> queues(np);
    std::mutex mu;
    std::condition_variable cv;
    std::vector<std::pair<size_t, int64_t>> running;  // the (part, key)s the runs work through
    int active = 0;
    bool exclusive = false;
    auto suspect = [&](size_t p, const Task& t) {
      const PvJournal& j = parts[p].runner->journal_;
      return j.on() && opt.isolate.count(std::make_pair(j.Name(t.first), t.second)) > 0;
    };
    auto stopped = [&] {  // a checkpoint write failed
      for (const PoolPart& part : parts)
        if (part.runner->journal_.failed()) return true;
      return false;
    };
    // The first of part p's next kLookAhead queued tasks for which `take` holds, or its queue's end.
    auto find_queued = [&](size_t p, auto&& take) {
      std::deque<Task>& q = queues[p].tasks;
      auto it = q.begin();
      for (size_t scanned = 0; it != q.end() && scanned < kLookAhead; ++it, ++scanned)
        if (take(*it)) return it;
      return q.end();
    };
    auto push = [&](size_t p, const std::vector<Task>& tasks) {
      Queue& q = queues[p];
      std::vector<Task> first;
      for (const Task& t : tasks) suspect(p, t) ? first.push_back(t) : q.tasks.push_back(t);
      q.tasks.insert(q.tasks.begin(), first.begin(), first.end());
      if (!tasks.empty()) ++q.changes;
      q.pending += static_cast<long long>(tasks.size());
    };
    for (size_t p = 0; p < np; ++p) push(p, parts[p].initial);
    // Under mu: whether the first part with tasks queued has a suspect at its head (it waits for
    // the running tasks to end, and no run takes more meanwhile).
    auto suspect_waits = [&] {
      for (size_t p = 0; p < np; ++p)
        if (!queues[p].tasks.empty()) return suspect(p, queues[p].tasks.front());
      return false;
    };
    // Under mu: the task to take (its part and place; `alone`: a suspect), or 0 to wait, -1 to end.
    auto choose = [&](size_t* part, std::deque<Task>::iterator* it, bool* alone) {
      size_t first = 0;
      while (first < np && queues[first].tasks.empty()) ++first;
      if (first == np || stopped()) return active == 0 ? -1 : 0;
      if (exclusive) return 0;
      *alone = false;
      if (suspect(first, queues[first].tasks.front())) {
        if (active > 0) return 0;
        *part = first;
        *it = queues[first].tasks.begin();
        *alone = true;
        return 1;
      }
      if (opt.lanes > 1)
        for (size_t p = first; p < np; ++p) {
          if (queues[p].tasks.empty()) continue;
          if (suspect(p, queues[p].tasks.front())) break;  // it waits for the running tasks to end
          const auto free = find_queued(p, [&](const Task& t) {
            return !suspect(p, t) &&
                   std::find(running.begin(), running.end(), std::make_pair(p, parts[p].key(t))) == running.end();
          });
          if (free != queues[p].tasks.end()) {
            *part = p;
            *it = free;
            return 1;
          }
        }
      *part = first;
      *it = queues[first].tasks.begin();
      return 1;
    };
#pragma omp parallel num_threads(ThreadsOf(opt))
    {
      const int team = omp_get_num_threads();  // the threads OpenMP gave
      std::vector<Task> given;                 // the run's tasks, in order (the watch's positions)
      for (;;) {
        Task first;
        size_t p = 0;
        bool alone = false;
        int64_t k = -1;
        {
          std::unique_lock<std::mutex> lock(mu);
          std::deque<Task>::iterator it;
          int chosen = 0;
          cv.wait(lock, [&] { return (chosen = choose(&p, &it, &alone)) != 0; });
          if (chosen < 0) break;
          exclusive = alone;
          if (!alone && opt.lanes > 1) {
            k = parts[p].key(*it);
            running.emplace_back(p, k);
          }
          first = *it;
          queues[p].tasks.erase(it);
          if (!queues[p].begun && parts[p].progress != nullptr) parts[p].progress->Begin();
          queues[p].begun = true;
          ++active;
        }
        PoolPart& part = parts[p];
        PvJournal& journal = part.runner->journal_;
        bool failed = false;
#pragma omp critical(cablepath_checkpoint)
        {
          if (!stopped()) journal.Begin(first.first, first.second);
          failed = stopped();  // any part's: a failed write stops every part
        }
        if (!failed) {
          given.assign(1, first);
          const std::string watched = journal.on() ? journal.Name(first.first) : std::string();
          const RunWatch watch = [&](RunPhase, std::span<const size_t> which) {
            WatchPvBegin(watched, given[which.front()].second, static_cast<int>(which.size()));
          };
          uint64_t looked = ~uint64_t{0};  // the part's queue's changes when the run last found nothing
          TaskFeed feed;
          bool ended = false;
          size_t in_flight = 1;  // the run's tasks without a record yet
          feed.next = [&](Task& t) {
            if (k < 0 || ended) return false;
            {
              std::lock_guard<std::mutex> lock(mu);
              Queue& q = queues[p];
              // Its lanes full while fewer tasks are queued than the threads' runs could hold (a
              // study's last rounds): the rest wait for a thread to come free, rather than for this
              // run's later batches.
              if (in_flight >= static_cast<size_t>(kBatchLanes) && team > 1) {
                size_t queued = 0;
                for (const Queue& other : queues) queued += other.tasks.size();
                if (queued < static_cast<size_t>(team) * kCablesAtOnce) return false;
              }
              if (exclusive || q.changes == looked || suspect_waits() || stopped()) return false;
              const auto it = find_queued(p, [&](const Task& c) { return part.key(c) == k && !suspect(p, c); });
              if (it == q.tasks.end()) {
                looked = q.changes;
                return false;
              }
              t = *it;
              q.tasks.erase(it);
            }
            bool begin_failed = false;
#pragma omp critical(cablepath_checkpoint)
            {
              if (!stopped()) journal.Begin(t.first, t.second);
              begin_failed = stopped();
            }
            if (begin_failed) {
              ended = true;  // the study stops: no task is started after it
              return false;
            }
            given.push_back(t);
            ++in_flight;
            return true;
          };
          feed.done = [&](const Task& t, const RunRecord& rec) {
            --in_flight;
#pragma omp critical(cablepath_checkpoint)
            {
              journal.Finish(t.first, t.second, rec);
              if (part.progress != nullptr) part.progress->Done(++*part.finished);
            }
            bool part_ended = false;
            {
              std::lock_guard<std::mutex> lock(mu);
              if (!stopped()) push(p, part.next(t));
              part_ended = --queues[p].pending == 0 && queues[p].tasks.empty() && part.ended;
            }
            cv.notify_all();
            if (part_ended) {
#pragma omp critical(cablepath_checkpoint)
              part.ended();  // with the progress lines
            }
          };
          WatchPvBegin(watched, first.second, 1);
          part.run(first, k >= 0, feed, watch);
          WatchPvEnd();
        }
        {
          std::lock_guard<std::mutex> lock(mu);
          if (alone) exclusive = false;
          if (k >= 0) running.erase(std::find(running.begin(), running.end(), std::make_pair(p, k)));
          --active;
        }
        cv.notify_all();
      }
    }
    for (PoolPart& part : parts) part.runner->journal_.Flush();
    for (PoolPart& part : parts) part.runner->journal_.Rethrow();
  }

 private:
  const Scenario& sc_;
  const Motion& motion_;
  const OptimizeOptions opt_;  // a copy: a runner may outlive the call that made it (MotionSetups)
  std::shared_ptr<const CollisionWorld> world_;
  std::vector<std::vector<Pose>> link_poses_;
  RunOptions run_opt_;
  PvJournal journal_;
};

}  // namespace

StartState* StartStateCache::Claim(int segment, int64_t index, const Eigen::VectorXd& q0) {
  std::lock_guard<std::mutex> lock(mu_);
  int& h = held[segment][index];
  StartState& slot = segments[segment][index];
  // Computed at q0: Run::StartBegin reuses it and never writes it (a slot is one PV's, so its
  // cable's body count is the slot's own).
  if (h >= 0 && slot.valid && slot.q0.size() == q0.size() && slot.q0 == q0) {
    ++h;
    return &slot;
  }
  if (h != 0) return nullptr;
  h = -1;
  return &slot;
}

void StartStateCache::Release(int segment, int64_t index) {
  std::lock_guard<std::mutex> lock(mu_);
  int& h = held[segment][index];
  if (h < 0)
    h = 0;  // the writer
  else if (h > 0)
    --h;  // a reader
}

// Motions' segment runners by motion name.
struct MotionSetups::Impl {
  std::mutex mu;
  std::map<std::string, std::unique_ptr<CandidateRunner>> runners;
};
MotionSetups::MotionSetups() : impl_(std::make_unique<Impl>()) {}
MotionSetups::~MotionSetups() = default;

namespace {

// The segment runner of `motion`: the one opt.setups holds for a motion of its name and samples
// (made by an earlier call of the study), else a new one, kept in opt.setups with `keep` (the
// motion then outlives the cache: OptimizeMotions') and in `owned` otherwise (OptimizeProgram's,
// over copies of the motions). A runner's checkpoint journal holds every record it was given
// (Checkpoint::finished), so a reused one restores them as a reopened file would. May run on
// several threads at once for different motions.
CandidateRunner& SegmentRunner(const Scenario& sc, const Motion& motion, const OptimizeOptions& opt,
                               const std::shared_ptr<const CollisionWorld>& world,
                               std::unique_ptr<CandidateRunner>& owned, bool keep) {
  if (opt.setups != nullptr) {
    MotionSetups::Impl& setups = opt.setups->impl();
    std::lock_guard<std::mutex> lock(setups.mu);
    const auto it = setups.runners.find(motion.name);
    if (it != setups.runners.end() && it->second->SameMotion(motion)) return *it->second;
  }
  owned = std::make_unique<CandidateRunner>(sc, motion, false, opt, world);  // outside the lock
  if (!keep || opt.setups == nullptr) return *owned;
  MotionSetups::Impl& setups = opt.setups->impl();
  std::lock_guard<std::mutex> lock(setups.mu);
  CandidateRunner& made = *owned;
  // Kept only where none of its name is (another motion of that name keeps the one made first,
  // which another call may still run: this one stays the caller's).
  if (const auto [it, added] = setups.runners.try_emplace(motion.name); added) it->second = std::move(owned);
  return made;
}

// Every segment's D0 (Eq. 2), no PV simulated yet, then the records its checkpoint holds.
std::vector<SegmentResult> NewSegments(const Scenario& sc, const PvJournal& journal) {
  std::vector<SegmentResult> segs;
  for (size_t n = 0; n < sc.segments.size(); ++n) {
    const SegmentSpec& spec = sc.segments[n];
    SegmentResult seg;
    seg.name = spec.name;
    seg.num_s = static_cast<int>(spec.sub_segments.size());
    seg.num_a = static_cast<int>(sc.guides[spec.from].candidates.size());
    seg.num_b = static_cast<int>(sc.guides[spec.to].candidates.size());
    seg.pvs.resize(static_cast<size_t>(seg.num_s) * seg.num_a * seg.num_b);
    for (int i = 0; i < seg.num_s; ++i)
      for (int j = 0; j < seg.num_a; ++j)
        for (int k = 0; k < seg.num_b; ++k) {
          PvRecord& pv = seg.pvs[seg.Index(i, j, k)];
          pv.s_index = i;
          pv.config_a = j;
          pv.config_b = k;
        }
    seg.d0 = static_cast<int>(seg.pvs.size());
    if (journal.on())
      for (const auto& [idx, rec] : journal.Finished(static_cast<int>(n))) {
        seg.pvs[idx].run = rec;
        seg.pvs[idx].done = true;
        ++seg.restored;
      }
    segs.push_back(std::move(seg));
  }
  return segs;
}

void PrepareStartCache(const OptimizeOptions& opt, const std::vector<SegmentResult>& segs) {
  if (opt.start_cache == nullptr) return;
  StartStateCache& c = *opt.start_cache;
  if (c.segments.empty()) {
    c.segments.resize(segs.size());
    for (size_t n = 0; n < segs.size(); ++n) c.segments[n].resize(segs[n].pvs.size());
  }
  // A slot's claim, one per slot, however the slots were made (claims already made are kept).
  c.held.resize(c.segments.size());
  for (size_t n = 0; n < c.segments.size(); ++n) c.held[n].resize(c.segments[n].size(), 0);
}

// Which segment PVs are of one cable build (CandidateRunner::RunPool's key): those of one segment
// with the same number of sub-segments.
int64_t SegmentBuild(const Scenario& sc, const std::vector<SegmentResult>& segs, const Task& t) {
  const PvRecord& pv = segs[t.first].pvs[t.second];
  return static_cast<int64_t>(t.first) * (ScenarioLimits::kMaxSubSegments + 1) +
         sc.segments[t.first].sub_segments[pv.s_index];
}

// Simulates the PV `first` of a segment build (SegmentBuild; each segment alone between its two
// guides) into its record in `segs`, with `together` stepped with more of that build from
// `feed` (CandidateRunner::RunPool's run).
void RunSegmentPvs(const Scenario& sc, const CandidateRunner& runner, const OptimizeOptions& opt, const Task& first,
                   bool together, const TaskFeed& feed, std::vector<SegmentResult>& segs, const RunWatch& watch) {
  const int n = first.first;
  const SegmentSpec& spec = sc.segments[n];
  const GuideSpec& ga = sc.guides[spec.from];
  const GuideSpec& gb = sc.guides[spec.to];
  // The start states this run holds in the shared cache (to read, or to write), each until its
  // PV's record is in (a PV whose slot another run writes, or reads while this one would write it,
  // goes without: its record is the same).
  std::vector<int64_t> held;
  const Eigen::VectorXd q0 = runner.motion().q.empty() ? Eigen::VectorXd() : runner.motion().q.front();
  auto job_of = [&](const Task& t) {
    const PvRecord& pv = segs[n].pvs[t.second];
    StartState* start = nullptr;
    if (opt.start_cache != nullptr) {
      held.push_back(t.second);  // before the claim: nothing is held that the list does not name
      start = opt.start_cache->Claim(n, t.second, q0);
      if (start == nullptr) held.pop_back();
    }
    return CableJob{{{ga.name, ga.link_index, ga.candidates[pv.config_a].ToPose()},
                     {gb.name, gb.link_index, gb.candidates[pv.config_b].ToPose()}},
                    start};
  };
  auto release = [&](int64_t idx) {
    const auto it = std::find(held.begin(), held.end(), idx);
    if (it == held.end()) return;
    held.erase(it);
    opt.start_cache->Release(n, idx);
  };
  int count = 0;
  auto store = [&](const Task& t, RunRecord r) -> const RunRecord& {
    release(t.second);
    PvRecord& pv = segs[n].pvs[t.second];
    pv.run = std::move(r);
    pv.done = true;
    ++count;
    return pv.run;
  };
  const int subs = spec.sub_segments[segs[n].pvs[first.second].s_index];
  runner.SimulateStream(spec.name, {subs}, first, together, feed, job_of, store, watch);
  while (!held.empty()) release(held.back());  // none left: every task's record is stored
  if (count > 1) {
#pragma omp atomic
    segs[n].grouped += count;
  }
}

// D1 (Eq. 3) and D2 (Eqs. 4-5) of every segment from its records (serial, in index order), then
// D3 and d* (Eqs. 6-7). A PV without a record is `not_simulated`, in neither set.
void Decide(const Scenario& sc, MotionResult& res) {
  std::vector<int> subs_flat;
  for (SegmentResult& seg : res.segments) {
    std::vector<bool> d1(seg.pvs.size());
    for (size_t i = 0; i < seg.pvs.size(); ++i) {
      PvRecord& pv = seg.pvs[i];
      if (!pv.done) {
        pv.violated = "not_simulated";
        continue;
      }
      pv.in_d1 = MeetsConditions(pv.run, sc.thresholds, &pv.violated);
      d1[i] = pv.in_d1;
    }
    const std::vector<bool> d2 = RobustFilter(d1, seg.num_s, seg.num_a, seg.num_b, sc.robustness);
    seg.d1 = seg.d2 = 0;
    for (size_t i = 0; i < seg.pvs.size(); ++i) {
      seg.pvs[i].in_d2 = d2[i];
      seg.d1 += d1[i];
      seg.d2 += d2[i];
    }
  }
  for (const SegmentSpec& spec : sc.segments)
    subs_flat.insert(subs_flat.end(), spec.sub_segments.begin(), spec.sub_segments.end());
  JoinSegments(res.segments, subs_flat, sc, &res.d3, &res.best);
}

bool Fails(const PvRecord& pv, const Thresholds& th) { return pv.done && !MeetsConditions(pv.run, th, nullptr); }

// The worst of two records of one PV that both meet the conditions, extreme by extreme; `which`
// per extreme says which record gave it (0: a, 1: b).
RunRecord WorstOf(const RunRecord& a, const RunRecord& b, int which[3]) {
  RunRecord w = a;
  which[0] = which[1] = which[2] = 0;
  if (b.max_impulse.value > a.max_impulse.value) w.max_impulse = b.max_impulse, which[0] = 1;
  if (b.max_stretch.value > a.max_stretch.value) w.max_stretch = b.max_stretch, which[1] = 1;
  if (b.min_curvature.value < a.min_curvature.value) w.min_curvature = b.min_curvature, which[2] = 1;
  w.steps += b.steps;
  w.stopped_early = a.stopped_early || b.stopped_early;
  w.settle_iterations = std::max(a.settle_iterations, b.settle_iterations);
  w.settle_residual = std::max(a.settle_residual, b.settle_residual);
  w.failed_contact_queries += b.failed_contact_queries;
  return w;
}

}  // namespace

std::vector<CheckpointId> StudyCheckpoints(const Scenario& sc, const std::string& motion, bool whole_cable) {
  // The fingerprint: the build, then every input file's digest in the scenario's order (the
  // scenario, its URDF, meshes and motion CSVs: their contents, not their paths, so that the same
  // study named by another path resumes), then the motion and the segment.
  std::string inputs = BuildId() + "\n";
  for (const std::string& f : sc.input_files) {
    char b[24];
    std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(FileDigest(f)));
    inputs += std::string(b) + "\n";
  }
  std::vector<CheckpointId> ids;
  auto add = [&](const std::string& part, int64_t num_pvs) {
    ids.push_back({CheckpointName(motion, part), TextDigest(inputs + motion + "\n" + part), num_pvs});
  };
  // The whole cable's file, `<motion>+whole.ckpt`, and its fingerprint are the mode's own: a '+'
  // is in no segment's file name (FileSafe makes it '_'), so a segment named "whole" keeps its
  // records apart from the whole-cable mode's in one folder.
  auto add_whole = [&](int64_t num_pvs) {
    ids.push_back({FileSafePair(motion, "+", "whole"), TextDigest(inputs + motion + "\n+whole cable"), num_pvs});
  };
  if (whole_cable) {
    int64_t total = 1;  // saturates past the limit (OptimizeWholeCable refuses such a study)
    for (const auto& s : sc.segments)
      total = std::min<int64_t>(total * static_cast<int64_t>(s.sub_segments.size()), ScenarioLimits::kMaxPvs + 1);
    for (const auto& g : sc.guides)
      total = std::min<int64_t>(total * static_cast<int64_t>(g.candidates.size()), ScenarioLimits::kMaxPvs + 1);
    add_whole(total);
  } else {
    for (size_t n = 0; n < sc.segments.size(); ++n) {
      const SegmentSpec& spec = sc.segments[n];
      add(spec.name, static_cast<int64_t>(spec.sub_segments.size()) *
                         static_cast<int64_t>(sc.guides[spec.from].candidates.size()) *
                         static_cast<int64_t>(sc.guides[spec.to].candidates.size()));
    }
  }
  return ids;
}

namespace {

// One motion's segment pipeline around the pool (OptimizeMotions): its runner, its records and
// its rounds by column. Exhaustive: every PV at once. Pruned: the 2R+1 rounds of RoundCandidates,
// run by column (segment, j, k) without barriers: a column's windows hold only its own lengths, so
// its next round is chosen from its own earlier rounds' records once they are all in. The set
// simulated is that of round-by-round pruning, at any thread count (and a resumed run restores
// records into the same rounds), beside other motions or alone.
class MotionRounds {
 public:
  // The runner (opt.setups' where it holds one), the records the checkpoint holds, the columns.
  MotionRounds(const Scenario& sc, const Motion& motion, const OptimizeOptions& opt)
      : sc_(sc), opt_(opt), rounds_(opt.exhaustive ? 1 : 2 * sc.robustness + 1) {
    res_.name = motion.name;
    runner_ = &SegmentRunner(sc, motion, opt, std::make_shared<const CollisionWorld>(sc.robot.get(), sc.fixtures),
                             owned_, true);
    res_.segments = NewSegments(sc, runner_->journal());
    for (const SegmentResult& seg : res_.segments) {
      total_ += seg.d0;
      finished_ += seg.restored;
    }
    progress_ = std::make_unique<Progress>(motion.name, total_, opt.progress);
    progress_->SetFirst(finished_);
    first_column_.assign(res_.segments.size() + 1, 0);
    for (size_t n = 0; n < res_.segments.size(); ++n) {
      first_column_[n] = static_cast<int>(columns_.size());
      for (int j = 0; j < res_.segments[n].num_a; ++j)
        for (int k = 0; k < res_.segments[n].num_b; ++k) columns_.push_back({static_cast<int>(n), j, k});
    }
    first_column_.back() = static_cast<int>(columns_.size());
  }

  const std::vector<SegmentResult>& segments() const { return res_.segments; }

  // Its part of the pool: the first round of every column, the segments of the longest cables
  // first (the costliest PVs, whose start states may take the damped dynamics against the arm),
  // so that the threads end on the short ones together: in the default study C4 before C3 took
  // 4.13-4.14 s instead of 4.33-4.53 on two threads. Only the order of the work changes, never a
  // record.
  CandidateRunner::PoolPart Part() {
    std::vector<size_t> by_length(res_.segments.size());
    for (size_t n = 0; n < by_length.size(); ++n) by_length[n] = n;
    auto longest = [&](size_t n) {
      const std::vector<int>& s = sc_.segments[n].sub_segments;
      return s.empty() ? 0 : *std::max_element(s.begin(), s.end());
    };
    std::stable_sort(by_length.begin(), by_length.end(), [&](size_t a, size_t b) { return longest(a) > longest(b); });
    CandidateRunner::PoolPart part;
    part.runner = runner_;
    for (size_t n : by_length)
      for (int c = first_column_[n]; c < first_column_[n + 1]; ++c) {
        const std::vector<Task> t = Advance(columns_[c]);
        part.initial.insert(part.initial.end(), t.begin(), t.end());
      }
    part.run = [this](const Task& first, bool together, const TaskFeed& feed, const RunWatch& watch) {
      RunSegmentPvs(sc_, *runner_, opt_, first, together, feed, res_.segments, watch);
    };
    part.key = [this](const Task& t) { return SegmentBuild(sc_, res_.segments, t); };
    part.next = [this](const Task& t) {
      Column& c = ColumnOf(t);
      return --c.pending == 0 ? Advance(c) : std::vector<Task>{};
    };
    part.progress = progress_.get();
    part.finished = &finished_;
    part.ended = [this] { progress_->Done(total_); };  // what pruning left out is decided without it
    return part;
  }

  // D1 .. d* from the records (after the pool).
  MotionResult Finish() {
    for (SegmentResult& seg : res_.segments) {
      int done = 0;
      for (const PvRecord& pv : seg.pvs) done += pv.done;
      seg.simulated = done - seg.restored;
    }
    progress_->Done(total_);  // printed again only where its part had no task or did not end
    Decide(sc_, res_);
    return std::move(res_);
  }

 private:
  struct Column {
    int n = 0, j = 0, k = 0;
    int round = -1;   // the round being run
    int pending = 0;  // its tasks not finished yet
  };
  Column& ColumnOf(const Task& t) {
    const SegmentResult& seg = res_.segments[t.first];
    const int jk = static_cast<int>(t.second % (seg.num_a * seg.num_b));
    return columns_[first_column_[t.first] + jk];
  }
  // The column's next round with candidates (none: the column is decided).
  std::vector<Task> Advance(Column& c) {
    std::vector<Task> tasks;
    const SegmentResult& seg = res_.segments[c.n];
    while (tasks.empty() && ++c.round < rounds_) {
      std::vector<char> failed(seg.pvs.size(), 0), wanted(seg.pvs.size(), 0);
      for (int i = 0; i < seg.num_s; ++i) {
        const int idx = seg.Index(i, c.j, c.k);
        failed[idx] = Fails(seg.pvs[idx], sc_.thresholds);
        wanted[idx] = !seg.pvs[idx].done;
      }
      for (int idx : RoundCandidates(seg, failed, wanted, sc_.robustness, opt_.exhaustive ? -1 : c.round))
        tasks.emplace_back(c.n, idx);
    }
    c.pending = static_cast<int>(tasks.size());
    return tasks;
  }

  const Scenario& sc_;
  const OptimizeOptions& opt_;
  const int rounds_;
  MotionResult res_;
  std::unique_ptr<CandidateRunner> owned_;
  CandidateRunner* runner_ = nullptr;
  long long total_ = 0, finished_ = 0;
  std::unique_ptr<Progress> progress_;
  std::vector<Column> columns_;
  std::vector<int> first_column_;
};

}  // namespace

std::vector<MotionResult> OptimizeMotions(const Scenario& sc, const std::vector<const Motion*>& motions,
                                          const OptimizeOptions& opt) {
  const int nm = static_cast<int>(motions.size());
  for (int m = 0; m < nm; ++m)
    for (int o = 0; o < m; ++o)
      if (motions[o]->name == motions[m]->name)
        throw std::invalid_argument("OptimizeMotions: motions " + std::to_string(o) + " and " + std::to_string(m) +
                                    " are both named '" + motions[m]->name + "' (a name is a motion's checkpoints)");
  std::vector<std::unique_ptr<MotionRounds>> work(nm);
  // Made on the study's threads (each reads and rewrites its motion's checkpoints and forms the
  // links' poses over its motion).
  std::vector<std::exception_ptr> setup_error(nm);
#pragma omp parallel for num_threads(ThreadsOf(opt)) schedule(dynamic)
  for (int m = 0; m < nm; ++m) try {
      work[m] = std::make_unique<MotionRounds>(sc, *motions[m], opt);
    } catch (...) {
      setup_error[m] = std::current_exception();
    }
  for (const std::exception_ptr& e : setup_error)
    if (e) std::rethrow_exception(e);
  if (nm > 0) PrepareStartCache(opt, work.front()->segments());
  std::vector<CandidateRunner::PoolPart> parts;
  for (const auto& w : work) parts.push_back(w->Part());
  CandidateRunner::RunPool(parts);
  std::vector<MotionResult> out;
  for (const auto& w : work) out.push_back(w->Finish());
  return out;
}

namespace {
// Threads asked for (0: OpenMP's default).
int ThreadCount(int asked) { return asked > 0 ? asked : omp_get_max_threads(); }
}  // namespace

int ThreadsOf(const OptimizeOptions& opt) { return ThreadCount(opt.threads); }

void ForEachParallel(int n, int threads, const std::function<void(int)>& job) {
  std::vector<std::exception_ptr> error(static_cast<size_t>(std::max(n, 0)));
#pragma omp parallel for num_threads(ThreadCount(threads)) schedule(dynamic)
  for (int i = 0; i < n; ++i) try {
      job(i);
    } catch (...) {  // no exception crosses the OpenMP region
      error[i] = std::current_exception();
    }
  for (const std::exception_ptr& e : error)
    if (e) std::rethrow_exception(e);
}

MotionResult OptimizeMotion(const Scenario& sc, const Motion& motion, const OptimizeOptions& opt) {
  return std::move(OptimizeMotions(sc, {&motion}, opt).front());
}

ProgramResult OptimizeProgram(const Scenario& sc, const ProgramSpec& program, const std::vector<Motion>& motions,
                              const OptimizeOptions& opt, const std::vector<const MotionResult*>& own) {
  const int nm = static_cast<int>(program.motions.size());
  const int nseg = static_cast<int>(sc.segments.size());
  if (static_cast<int>(motions.size()) != nm || (!own.empty() && static_cast<int>(own.size()) != nm))
    throw std::invalid_argument("OptimizeProgram: program '" + program.name + "' has " + std::to_string(nm) +
                                " motions, given " + std::to_string(motions.size()) + " motions and " +
                                std::to_string(own.size()) + " results");
  ProgramResult res;
  res.name = program.name;
  for (int m : program.motions) res.motions.push_back(sc.motions[m].name);
  const auto world = std::make_shared<const CollisionWorld>(sc.robot.get(), sc.fixtures);
  // Per motion: its runner (and checkpoints, the same files as OptimizeMotion's: its runner
  // where opt.setups holds it) and its records.
  std::vector<CandidateRunner*> runners(nm);
  std::vector<std::unique_ptr<CandidateRunner>> owned(nm);
  std::vector<std::vector<SegmentResult>> segs(nm);
  long long total = 0, finished = 0;
  // The runners are made on the study's threads (each reads and rewrites its motion's
  // checkpoints and forms the links' poses over its motion: 0.3 s of a 4.8 s default study, serial),
  // and the motions' own records merged there.
  std::vector<std::exception_ptr> setup_error(nm);
#pragma omp parallel for num_threads(ThreadsOf(opt)) schedule(dynamic)
  for (int m = 0; m < nm; ++m) try {
      runners[m] = &SegmentRunner(sc, motions[m], opt, world, owned[m], false);
      segs[m] = NewSegments(sc, runners[m]->journal());
      if (own.empty() || own[m] == nullptr) continue;
      for (int n = 0; n < nseg; ++n) {
        SegmentResult& s = segs[m][n];
        for (int idx = 0; idx < s.d0; ++idx) {
          const PvRecord& o = own[m]->segments[n].pvs[idx];
          if (!o.done || s.pvs[idx].done) continue;
          s.pvs[idx].run = o.run;
          s.pvs[idx].done = true;
        }
      }
    } catch (...) {
      setup_error[m] = std::current_exception();
    }
  for (const std::exception_ptr& e : setup_error)
    if (e) std::rethrow_exception(e);
  for (int m = 0; m < nm; ++m)
    for (int n = 0; n < nseg; ++n) {
      const SegmentResult& s = segs[m][n];
      total += s.d0;
      for (const PvRecord& pv : s.pvs) finished += pv.done;
    }
  PrepareStartCache(opt, segs[0]);
  Progress progress("program " + program.name, total, opt.progress);
  progress.SetFirst(finished);
  // failed[n][idx]: some motion's record fails the PV (it is then simulated in no other motion).
  // Kept up to date by run_batch.
  std::vector<std::vector<char>> failed(nseg);
  for (int n = 0; n < nseg; ++n) {
    failed[n].assign(segs[0][n].pvs.size(), 0);
    for (int m = 0; m < nm; ++m)
      for (size_t i = 0; i < failed[n].size(); ++i) failed[n][i] |= Fails(segs[m][n].pvs[i], sc.thresholds);
  }
  auto run_batch = [&](int m, const std::vector<Task>& todo) {
    runners[m]->Pool(
        todo,
        [&](const Task& first, bool together, const TaskFeed& feed, const RunWatch& watch) {
          RunSegmentPvs(sc, *runners[m], opt, first, together, feed, segs[m], watch);
        },
        [&](const Task& t) { return SegmentBuild(sc, segs[m], t); }, kNoSuccessors, progress, finished);
    for (const auto& [n, idx] : todo) {
      const PvRecord& pv = segs[m][n].pvs[idx];
      segs[m][n].simulated += pv.done;
      failed[n][idx] |= Fails(pv, sc.thresholds);
    }
  };
  const int rounds = opt.exhaustive ? 1 : 2 * sc.robustness + 1;
  for (int round = 0; round < rounds; ++round) {
    // The motions that rejected the most PVs among the lengths of the earlier rounds go first
    // (ties: as listed); only those rounds' records count, so that the order is the same at any
    // thread count and after a resume.
    std::vector<std::pair<long long, int>> order;
    for (int m = 0; m < nm; ++m) {
      long long rejected = 0;
      for (int n = 0; n < nseg && round > 0; ++n) {
        const SegmentResult& s = segs[m][n];
        const std::vector<int> residues = ResidueOrder(s.num_s, sc.robustness);
        std::vector<char> earlier(2 * sc.robustness + 1, 0);
        for (int q = 0; q < round && q < static_cast<int>(residues.size()); ++q) earlier[residues[q]] = 1;
        for (const PvRecord& pv : s.pvs)
          rejected += earlier[pv.s_index % (2 * sc.robustness + 1)] && Fails(pv, sc.thresholds);
      }
      order.emplace_back(-rejected, m);
    }
    std::sort(order.begin(), order.end());
    for (const auto& [neg_rejected, m] : order) {
      std::vector<Task> todo;
      for (int n = 0; n < nseg; ++n) {
        const SegmentResult& s = segs[m][n];
        std::vector<char> wanted(s.pvs.size());
        for (size_t i = 0; i < s.pvs.size(); ++i) wanted[i] = !s.pvs[i].done && !failed[n][i];
        for (int idx : RoundCandidates(s, failed[n], wanted, sc.robustness, opt.exhaustive ? -1 : round))
          todo.emplace_back(n, idx);
      }
      run_batch(m, todo);
    }
  }
  // Each motion's own d* over the other motions: its D2 windows (the planned lengths first),
  // simulated where no record exists. Before the program's records are formed, so that they and
  // the counts hold these runs too: a rerun restores them, and gave another programs.csv than the
  // first run when they came after.
  auto window = [&](int m, int n, std::vector<std::pair<int, int>>* out) {  // (PV index, S offset)
    const Combination& b = *own[m]->best;
    const SegmentResult& s = segs[0][n];
    out->clear();
    out->emplace_back(s.Index(b.s_index[n], b.config[n], b.config[n + 1]), 0);
    for (int d = -sc.robustness; d <= sc.robustness; ++d)
      if (d != 0) out->emplace_back(s.Index(b.s_index[n] + d, b.config[n], b.config[n + 1]), d);
  };
  std::vector<std::pair<int, int>> w;
  for (int m2 = 0; m2 < nm && !own.empty(); ++m2) {
    std::set<Task> need;
    for (int m = 0; m < nm; ++m) {
      if (m == m2 || own[m] == nullptr || !own[m]->best) continue;
      for (int n = 0; n < nseg; ++n) {
        window(m, n, &w);
        for (const auto& [idx, d] : w)
          if (!segs[m2][n].pvs[idx].done) need.emplace(n, idx);
      }
    }
    run_batch(m2, std::vector<Task>(need.begin(), need.end()));
  }
  progress.Done(total);

  // The program's records: the first (as listed) failing motion's, else the worst over all.
  MotionResult& c = res.combined;
  c.name = program.name;
  c.segments = NewSegments(sc, PvJournal({}, ""));
  res.pvs.resize(nseg);
  res.runs.assign(nm, 0);
  res.rejected.assign(nm, 0);
  for (int n = 0; n < nseg; ++n) {
    SegmentResult& out = c.segments[n];
    res.pvs[n].resize(out.pvs.size());
    for (int m = 0; m < nm; ++m) {
      out.simulated += segs[m][n].simulated;
      out.restored += segs[m][n].restored;
    }
    for (size_t i = 0; i < out.pvs.size(); ++i) {
      ProgramPv& pp = res.pvs[n][i];
      PvRecord& pv = out.pvs[i];
      bool all = true;
      for (int m = 0; m < nm; ++m) {
        const PvRecord& r = segs[m][n].pvs[i];
        if (!r.done) {
          all = false;
          continue;
        }
        ++pp.runs;
        ++res.runs[m];
        if (pp.rejected_in < 0 && Fails(r, sc.thresholds)) pp.rejected_in = m;
      }
      if (pp.rejected_in >= 0) {
        pv.run = segs[pp.rejected_in][n].pvs[i].run;
        pv.done = true;
        ++res.rejected[pp.rejected_in];
      } else if (all) {
        pv.run = segs[0][n].pvs[i].run;
        pp.impulse_in = pp.stretch_in = pp.curvature_in = 0;
        for (int m = 1; m < nm; ++m) {
          int which[3];
          pv.run = WorstOf(pv.run, segs[m][n].pvs[i].run, which);
          if (which[0]) pp.impulse_in = m;
          if (which[1]) pp.stretch_in = m;
          if (which[2]) pp.curvature_in = m;
        }
        pv.done = true;
      }  // else: decided without a record in every motion (not_simulated)
    }
  }
  Decide(sc, c);

  if (own.empty()) return res;
  for (int m = 0; m < nm; ++m) {
    if (own[m] == nullptr || !own[m]->best) continue;
    OptimumCheck check;
    check.motion = m;
    for (int m2 = 0; m2 < nm; ++m2) {
      if (m2 == m) continue;
      bool found = false;
      for (int n = 0; n < nseg && !found; ++n) {
        window(m, n, &w);
        for (const auto& [idx, d] : w) {
          const PvRecord& r = segs[m2][n].pvs[idx];
          std::string violated;
          if (r.done && MeetsConditions(r.run, sc.thresholds, &violated)) continue;
          OptimumCheck::Failure f{m2, n, d, r.done ? violated : "not_simulated",
                                  r.done ? ViolationTime(r.run, violated) : -1.0};
          check.fails.push_back(f);
          found = true;
          break;
        }
      }
    }
    res.optima.push_back(check);
  }
  return res;
}

MotionResult OptimizeWholeCable(const Scenario& sc, const Motion& motion, const OptimizeOptions& opt) {
  MotionResult res;
  res.name = motion.name;
  res.whole_cable = true;
  const int nseg = static_cast<int>(sc.segments.size());
  const int ng = static_cast<int>(sc.guides.size());
  // Mixed radix: S index of every segment, then the configuration of every guide.
  std::vector<int> radix;
  for (const auto& s : sc.segments) radix.push_back(static_cast<int>(s.sub_segments.size()));
  for (const auto& g : sc.guides) radix.push_back(static_cast<int>(g.candidates.size()));
  long long total = 1;
  for (int r : radix) total = total > ScenarioLimits::kMaxPvs ? total : total * r;  // saturates past the limit
  if (total > ScenarioLimits::kMaxPvs)
    throw std::runtime_error("scenario '" + sc.file + "': whole-cable mode: more than " +
                             std::to_string(ScenarioLimits::kMaxPvs) +
                             " combinations of the segments' sub_segments and the guides' candidates (the limit)");
  res.whole_d0 = total;
  auto decode = [&](long long idx) {
    std::vector<int> digits(radix.size());
    for (int d = static_cast<int>(radix.size()) - 1; d >= 0; --d) {
      digits[d] = static_cast<int>(idx % radix[d]);
      idx /= radix[d];
    }
    return digits;
  };
  CandidateRunner runner(sc, motion, true, opt, std::make_shared<const CollisionWorld>(sc.robot.get(), sc.fixtures));
  std::vector<RunRecord> records(static_cast<size_t>(total));
  std::vector<char> done(static_cast<size_t>(total), 0);
  if (runner.journal().on())
    for (const auto& [idx, rec] : runner.journal().Finished(0)) {
      records[idx] = rec;
      done[idx] = 1;
    }
  std::vector<Task> todo;
  for (long long i = 0; i < total; ++i)
    if (!done[i]) todo.emplace_back(0, i);
  Progress progress(motion.name + " whole cable", total, opt.progress);
  long long finished = total - static_cast<long long>(todo.size());
  progress.SetFirst(finished);
  // The guides' digits vary fastest: whole cables of one build (the same S digits) share the
  // index divided by the number of guide configurations.
  long long configs = 1;
  for (int g = 0; g < ng; ++g) configs *= radix[nseg + g];
  runner.Pool(
      todo,
      [&](const Task& first, bool together, const TaskFeed& feed, const RunWatch& watch) {
        auto job_of = [&](const Task& t) {
          const std::vector<int> dg = decode(t.second);
          CableJob job;
          for (int g = 0; g < ng; ++g)
            job.guides.push_back(
                {sc.guides[g].name, sc.guides[g].link_index, sc.guides[g].candidates[dg[nseg + g]].ToPose()});
          return job;
        };
        long long count = 0;
        auto store = [&](const Task& t, RunRecord r) -> const RunRecord& {
          records[t.second] = std::move(r);
          ++count;
          return records[t.second];
        };
        std::vector<int> subs;
        const std::vector<int> dg = decode(first.second);
        for (int n = 0; n < nseg; ++n) subs.push_back(sc.segments[n].sub_segments[dg[n]]);
        runner.SimulateStream("whole", subs, first, together, feed, job_of, store, watch);
        if (count > 1) {
#pragma omp atomic
          res.whole_grouped += count;
        }
      },
      [&](const Task& t) { return static_cast<int64_t>(t.second / configs); }, kNoSuccessors, progress, finished);
  // D1 (Eq. 3); D2 (Eqs. 4-5) with R-neighbours along every segment's S; d* among D2 (Eq. 7).
  std::vector<bool> d1(static_cast<size_t>(total));
  res.whole_pvs.resize(static_cast<size_t>(total));
  for (long long i = 0; i < total; ++i) {
    MotionResult::WholePv& pv = res.whole_pvs[i];
    pv.digits = decode(i);
    pv.run = records[i];
    d1[i] = pv.in_d1 = MeetsConditions(records[i], sc.thresholds, &pv.violated);
    res.whole_d1 += pv.in_d1;
  }
  std::vector<int> s_axes(nseg);
  for (int n = 0; n < nseg; ++n) s_axes[n] = n;
  const std::vector<bool> d2 = RobustFilterAlong(d1, radix, s_axes, sc.robustness);
  for (long long i = 0; i < total; ++i) {
    if (!d2[i]) continue;
    const std::vector<int>& dg = res.whole_pvs[i].digits;
    res.whole_pvs[i].in_d2 = true;
    ++res.whole_d2;
    Combination c;
    c.s_index.assign(dg.begin(), dg.begin() + nseg);
    c.config.assign(dg.begin() + nseg, dg.end());
    for (int n = 0; n < nseg; ++n) c.total_sub_segments += sc.segments[n].sub_segments[dg[n]];
    c.margins = MarginsOf(records[i], sc.thresholds);
    if (!res.best || Better(c, *res.best, sc.tie_break)) res.best = c;
  }
  res.d3 = res.whole_d2;
  return res;
}

}  // namespace cablepath
