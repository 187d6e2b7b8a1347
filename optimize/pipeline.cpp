#include "optimize/pipeline.h"

#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>

#include "optimize/checkpoint.h"
#include "optimize/files.h"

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

std::vector<bool> RobustFilter(const std::vector<bool>& d1, int num_s, int num_a, int num_b, int r) {
  std::vector<bool> d2(d1.size(), false);
  for (int i = 0; i < num_s; ++i) {
    // Eq. 5's border condition (1-based): 1 <= i - R and i + R <= I.
    if (i - r < 0 || i + r > num_s - 1) continue;
    for (int j = 0; j < num_a; ++j)
      for (int k = 0; k < num_b; ++k) {
        bool all = true;
        // Eq. 4: every R-neighbour along S, same guide configurations, must be in D1.
        for (int di = -r; di <= r && all; ++di) all = d1[((i + di) * num_a + j) * num_b + k];
        d2[(i * num_a + j) * num_b + k] = all;
      }
  }
  return d2;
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

std::string FileSafe(const std::string& s) {
  std::string out;
  for (char c : s) out += (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_') ? c : '_';
  return out;
}

// A checkpoint's file name: the names made safe for a file name, with a digest of the raw names
// where that changed them, so that two names never share one file.
std::string CheckpointName(const std::string& motion, const std::string& part) {
  std::string name = FileSafe(motion) + "." + FileSafe(part);
  if (FileSafe(motion) != motion || FileSafe(part) != part) {
    char b[20];
    std::snprintf(b, sizeof b, "~%08llx",
                  static_cast<unsigned long long>(TextDigest(motion + '\n' + part) & 0xffffffffull));
    name += b;
  }
  return name;
}

// Fault injection for the reliability tests (docs/RELIABILITY.md): the environment variable
// `var` set to MOTION:PART:INDEX names one PV (PART a segment's name, or "whole").
bool InjectedFault(const char* var, const std::string& motion, const std::string& part, long long index) {
  const char* v = std::getenv(var);
  return v != nullptr && std::string(v) == motion + ":" + part + ":" + std::to_string(index);
}

// The checkpoints of one motion's PVs: Begin before a PV is simulated, Finish after. The first
// write that fails stops the study (no PV is started after it) and is thrown by Rethrow, naming
// the file and errno. Calls are serialised by the caller.
class PvJournal {
 public:
  PvJournal(const Scenario& sc, const std::string& motion, bool whole_cable, const std::string& dir) {
    if (dir.empty()) return;
    for (const CheckpointId& id : StudyCheckpoints(sc, motion, whole_cable)) {
      files_.push_back(std::make_unique<Checkpoint>(dir, id.name, id.fingerprint, id.num_pvs));
      for (const std::string& w : files_.back()->warnings())
        std::fprintf(stderr, "cablepath: warning: %s\n", w.c_str());
      names_.push_back(id.name);
    }
  }
  bool on() const { return !files_.empty(); }
  const std::map<int64_t, RunRecord>& Finished(int part) const { return files_[part]->finished(); }
  const std::string& Name(int part) const { return names_[part]; }
  bool failed() const { return !error_.empty(); }
  void Begin(int part, int64_t index) {
    Guard([&] { files_[part]->Begin(index); });
  }
  void Finish(int part, int64_t index, const RunRecord& r) {
    Guard([&] { files_[part]->Append(index, r); });
  }
  void Rethrow() const {
    if (failed()) throw std::runtime_error(error_ + " (the study stopped; the PVs written so far are kept)");
  }

 private:
  template <typename F>
  void Guard(F&& f) {
    if (!on() || failed()) return;
    try {
      f();
    } catch (const std::exception& e) {
      error_ = e.what();
    }
  }
  std::vector<std::unique_ptr<Checkpoint>> files_;
  std::vector<std::string> names_;
  std::string error_;
};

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
    last_ = now;
    const double el = std::chrono::duration<double>(now - start_).count();
    const double rate = (n_done - first_) / std::max(el, 1e-9);
    const double eta = rate > 0 ? (total_ - n_done) / rate : 0;
    std::fprintf(stderr, "%s[%s] %lld/%lld PVs  %.1f PV/s  ETA %dm%02ds%s", tty_ ? "\r" : "", label_.c_str(), n_done,
                 total_, rate, static_cast<int>(eta) / 60, static_cast<int>(eta) % 60, tty_ ? "   " : "\n");
    if (tty_ && n_done >= total_) std::fprintf(stderr, "\n");
  }
  void SetFirst(long long n) { first_ = n; }

 private:
  std::string label_;
  long long total_, first_ = 0;
  bool on_, tty_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now(), last_ = start_;
};

// Exact pruning of Eqs. 4-5. A PV (i, j, k) enters D2 only if all 2R+1 lengths of its window
// i-R..i+R (same j, k) are in D1, so a length needs simulating only while some window holding it
// has no known failure. Every window holds exactly one length of each residue i mod (2R+1), so
// round r simulates, for every (j, k), the lengths of the r-th residue (fewest first) that lie in
// a still-open window. After 2R+1 rounds every open window is fully known: D2, D3 and d* equal the
// exhaustive run's. Returns the PV indices of the round, in index order.
std::vector<int> PrunedRound(const SegmentResult& seg, const Thresholds& th, int r, int round) {
  const int w = 2 * r + 1, ns = seg.num_s;
  std::vector<int> out;
  if (ns < w) return out;  // no window fits: D2 is empty whatever is simulated
  // Residues ordered by how many lengths they hold (fewest first), then by value.
  std::vector<std::pair<int, int>> order;
  for (int a = 0; a < w; ++a) order.emplace_back((ns - 1 - a) / w + 1, a);
  std::sort(order.begin(), order.end());
  const int residue = order[round].second;
  std::vector<char> failed(ns);
  for (int j = 0; j < seg.num_a; ++j)
    for (int k = 0; k < seg.num_b; ++k) {
      for (int i = 0; i < ns; ++i) {
        const PvRecord& pv = seg.pvs[seg.Index(i, j, k)];
        failed[i] = pv.done && !MeetsConditions(pv.run, th, nullptr);
      }
      for (int i = residue; i < ns; i += w) {
        if (seg.pvs[seg.Index(i, j, k)].done) continue;
        // Windows holding i: centres c with max(R, i-R) <= c <= min(ns-1-R, i+R) (Eq. 5's border).
        bool open = false;
        for (int c = std::max(r, i - r); c <= std::min(ns - 1 - r, i + r) && !open; ++c) {
          open = true;
          for (int m = c - r; m <= c + r && open; ++m) open = !failed[m];
        }
        if (open) out.push_back(seg.Index(i, j, k));
      }
    }
  std::sort(out.begin(), out.end());
  return out;
}

int Threads(const OptimizeOptions& opt) { return opt.threads > 0 ? opt.threads : omp_get_max_threads(); }

// RunPv with the injected faults of docs/RELIABILITY.md: a crash (abort) inside the named PV, or
// every contact query of the named PV failing.
RunRecord RunPvWithFaults(const std::string& motion, const std::string& part, long long index, const Scenario& sc,
                          const std::shared_ptr<const CollisionWorld>& world, const Motion& m,
                          const std::vector<std::vector<Pose>>& link_poses, const std::vector<GuideFrame>& guides,
                          const std::vector<int>& subs, RunOptions opt, StartState* start) {
  if (InjectedFault("CABLEPATH_INJECT_CRASH", motion, part, index)) std::abort();
  if (InjectedFault("CABLEPATH_INJECT_CONTACT_FAILURE", motion, part, index)) {
    opt.contact.inject_query_failures = true;
    start = nullptr;  // a shared start state would hide the failing queries of settling
  }
  return RunPv(sc, world, m, link_poses, guides, subs, opt, start);
}

// Splits `todo` into the PVs to simulate first, one at a time (`isolate`: suspects of a crashed
// worker, by checkpoint name and index), and the rest, each in their original order.
template <typename Task, typename Key>
void IsolateFirst(std::vector<Task>& todo, const OptimizeOptions& opt, Key key, size_t* num_isolated) {
  std::vector<Task> first, rest;
  for (const Task& t : todo) (opt.isolate.count(key(t)) ? first : rest).push_back(t);
  *num_isolated = first.size();
  first.insert(first.end(), rest.begin(), rest.end());
  todo = std::move(first);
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
  if (whole_cable) {
    int64_t total = 1;  // saturates past the limit (OptimizeWholeCable refuses such a study)
    for (const auto& s : sc.segments)
      total = std::min<int64_t>(total * static_cast<int64_t>(s.sub_segments.size()), ScenarioLimits::kMaxPvs + 1);
    for (const auto& g : sc.guides)
      total = std::min<int64_t>(total * static_cast<int64_t>(g.candidates.size()), ScenarioLimits::kMaxPvs + 1);
    add("whole", total);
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

MotionResult OptimizeMotion(const Scenario& sc, const Motion& motion, const OptimizeOptions& opt) {
  MotionResult res;
  res.name = motion.name;
  const auto world = std::make_shared<const CollisionWorld>(sc.robot.get(), sc.fixtures);
  const auto link_poses = LinkPosesOverMotion(*sc.robot, motion);
  const RunOptions run_opt = PvRunOptions(sc);
  const int nseg = static_cast<int>(sc.segments.size());
  PvJournal journal(sc, motion.name, false, opt.checkpoint_dir);
  // Flat task list over all segments: (segment, PV index) of every PV not yet finished.
  std::vector<std::pair<int, int>> todo;
  std::vector<int> subs_flat;
  for (int n = 0; n < nseg; ++n) {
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
    subs_flat.insert(subs_flat.end(), spec.sub_segments.begin(), spec.sub_segments.end());
    if (journal.on())
      for (const auto& [idx, rec] : journal.Finished(n)) {
        seg.pvs[idx].run = rec;
        seg.pvs[idx].done = true;
        ++seg.restored;
      }
    for (int idx = 0; idx < seg.d0; ++idx)
      if (!seg.pvs[idx].done) todo.emplace_back(n, idx);
    res.segments.push_back(std::move(seg));
  }
  long long total = 0;
  for (const auto& s : res.segments) total += s.d0;
  if (opt.start_cache != nullptr && opt.start_cache->segments.empty()) {
    opt.start_cache->segments.resize(nseg);
    for (int n = 0; n < nseg; ++n) opt.start_cache->segments[n].resize(res.segments[n].pvs.size());
  }
  Progress progress(motion.name, total, opt.progress);
  long long finished = total - static_cast<long long>(todo.size());
  progress.SetFirst(finished);
  // Rounds of PVs, each run in parallel; each PV writes only its own slot. Checkpoint appends and
  // progress are serialised; neither affects any result. Exhaustive: one round of every PV.
  // Pruned: the rounds of PrunedRound, each chosen from the records of the rounds before it only,
  // so that the set simulated does not depend on the thread count. Within a round the suspects of
  // a crashed worker run first, alone.
  auto run_one = [&](int t) {
    const auto [n, idx] = todo[t];
    const SegmentSpec& spec = sc.segments[n];
    PvRecord& pv = res.segments[n].pvs[idx];
    const GuideSpec& ga = sc.guides[spec.from];
    const GuideSpec& gb = sc.guides[spec.to];
    const std::vector<GuideFrame> guides{{ga.name, ga.link_index, ga.candidates[pv.config_a].ToPose()},
                                         {gb.name, gb.link_index, gb.candidates[pv.config_b].ToPose()}};
    StartState* start = opt.start_cache ? &opt.start_cache->segments[n][idx] : nullptr;
    bool stopped = false;
#pragma omp critical(cablepath_checkpoint)
    {
      journal.Begin(n, idx);
      stopped = journal.failed();
    }
    if (stopped) return;
    pv.run = RunPvWithFaults(motion.name, spec.name, idx, sc, world, motion, link_poses, guides,
                             {spec.sub_segments[pv.s_index]}, run_opt, start);
    pv.done = true;
#pragma omp critical(cablepath_checkpoint)
    {
      journal.Finish(n, idx, pv.run);
      progress.Done(++finished);
    }
  };
  const int rounds = opt.exhaustive ? 1 : 2 * sc.robustness + 1;
  for (int round = 0; round < rounds; ++round) {
    if (!opt.exhaustive) {
      todo.clear();
      for (int n = 0; n < nseg; ++n)
        for (int idx : PrunedRound(res.segments[n], sc.thresholds, sc.robustness, round)) todo.emplace_back(n, idx);
    }
    size_t isolated = 0;
    if (journal.on())
      IsolateFirst(
          todo, opt,
          [&](const std::pair<int, int>& t) { return std::make_pair(journal.Name(t.first), int64_t{t.second}); },
          &isolated);
    const int count = static_cast<int>(todo.size());
    for (int t = 0; t < static_cast<int>(isolated); ++t) run_one(t);
#pragma omp parallel for schedule(dynamic, 1) num_threads(Threads(opt))
    for (int t = static_cast<int>(isolated); t < count; ++t) run_one(t);
    journal.Rethrow();
    for (const auto& [n, idx] : todo)
      if (res.segments[n].pvs[idx].done) ++res.segments[n].simulated;
  }
  // What pruning left out is decided without it: count it as finished.
  progress.Done(total);
  // D1, D2 per segment (serial, in index order).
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
  JoinSegments(res.segments, subs_flat, sc, &res.d3, &res.best);
  return res;
}

MotionResult OptimizeWholeCable(const Scenario& sc, const Motion& motion, const OptimizeOptions& opt) {
  MotionResult res;
  res.name = motion.name;
  res.whole_cable = true;
  const auto world = std::make_shared<const CollisionWorld>(sc.robot.get(), sc.fixtures);
  const auto link_poses = LinkPosesOverMotion(*sc.robot, motion);
  const RunOptions run_opt = PvRunOptions(sc);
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
  auto encode = [&](const std::vector<int>& digits) {
    long long idx = 0;
    for (size_t d = 0; d < radix.size(); ++d) idx = idx * radix[d] + digits[d];
    return idx;
  };
  std::vector<RunRecord> records(static_cast<size_t>(total));
  std::vector<char> done(static_cast<size_t>(total), 0);
  PvJournal journal(sc, motion.name, true, opt.checkpoint_dir);
  if (journal.on())
    for (const auto& [idx, rec] : journal.Finished(0)) {
      records[idx] = rec;
      done[idx] = 1;
    }
  std::vector<long long> todo;
  for (long long i = 0; i < total; ++i)
    if (!done[i]) todo.push_back(i);
  size_t isolated = 0;
  if (journal.on())
    IsolateFirst(
        todo, opt, [&](long long i) { return std::make_pair(journal.Name(0), int64_t{i}); }, &isolated);
  Progress progress(motion.name + " whole cable", total, opt.progress);
  long long finished = total - static_cast<long long>(todo.size());
  progress.SetFirst(finished);
  const long long count = static_cast<long long>(todo.size());
  auto run_one = [&](long long t) {
    const long long idx = todo[t];
    const std::vector<int> dg = decode(idx);
    std::vector<GuideFrame> guides;
    for (int g = 0; g < ng; ++g)
      guides.push_back({sc.guides[g].name, sc.guides[g].link_index, sc.guides[g].candidates[dg[nseg + g]].ToPose()});
    std::vector<int> subs;
    for (int n = 0; n < nseg; ++n) subs.push_back(sc.segments[n].sub_segments[dg[n]]);
    bool stopped = false;
#pragma omp critical(cablepath_checkpoint)
    {
      journal.Begin(0, idx);
      stopped = journal.failed();
    }
    if (stopped) return;
    records[idx] = RunPvWithFaults(motion.name, "whole", idx, sc, world, motion, link_poses, guides, subs, run_opt,
                                   nullptr);
#pragma omp critical(cablepath_checkpoint)
    {
      journal.Finish(0, idx, records[idx]);
      progress.Done(++finished);
    }
  };
  for (long long t = 0; t < static_cast<long long>(isolated); ++t) run_one(t);
#pragma omp parallel for schedule(dynamic, 1) num_threads(Threads(opt))
  for (long long t = static_cast<long long>(isolated); t < count; ++t) run_one(t);
  journal.Rethrow();
  std::vector<char> d1(static_cast<size_t>(total));
  res.whole_pvs.resize(static_cast<size_t>(total));
  for (long long i = 0; i < total; ++i) {
    MotionResult::WholePv& pv = res.whole_pvs[i];
    pv.digits = decode(i);
    pv.run = records[i];
    d1[i] = pv.in_d1 = MeetsConditions(records[i], sc.thresholds, &pv.violated);
    res.whole_d1 += d1[i];
  }
  for (long long i = 0; i < total; ++i) {
    if (!d1[i]) continue;
    std::vector<int> dg = decode(i);
    bool robust = true;
    for (int n = 0; n < nseg && robust; ++n) {
      const int r = sc.robustness, in = dg[n];
      if (in - r < 0 || in + r > radix[n] - 1) robust = false;
      for (int di = -r; di <= r && robust; ++di) {
        std::vector<int> nb = dg;
        nb[n] = in + di;
        robust = d1[encode(nb)];
      }
    }
    if (!robust) continue;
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
