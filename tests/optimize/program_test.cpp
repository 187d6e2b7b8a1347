// Programs (OptimizeProgram) against an independent reference: the intersection of the motions'
// own exhaustive D1 sets, with D2, D3 and d* computed from it by the per-motion functions (Eqs.
// 4-7) and the margins the worst over the motions, computed here. On the cut-down scenario (its
// program `both`) and on the KR5 cell with a second motion added.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "optimize/pipeline.h"
#include "optimize/report.h"
#include "optimize/study.h"
#include "tests/optimize/same_choice.h"

namespace cablepath {
namespace {

namespace fs = std::filesystem;

OptimizeOptions Options(bool exhaustive, int threads = 2, const std::string& checkpoint = "") {
  OptimizeOptions opt;
  opt.threads = threads;
  opt.progress = false;
  opt.exhaustive = exhaustive;
  opt.checkpoint_dir = checkpoint;
  return opt;
}

// The reference: per PV in D1 of every motion (exhaustive runs), its record the worst extreme of
// each; D2 by RobustFilter, D3 and d* by JoinSegments.
MotionResult Intersection(const Scenario& sc, const std::vector<MotionResult>& per_motion) {
  MotionResult x;
  x.segments = per_motion.front().segments;
  for (size_t n = 0; n < x.segments.size(); ++n) {
    SegmentResult& s = x.segments[n];
    std::vector<bool> d1(s.pvs.size());
    s.d1 = s.d2 = 0;
    for (size_t i = 0; i < s.pvs.size(); ++i) {
      PvRecord& pv = s.pvs[i];
      bool all = true;
      for (const MotionResult& r : per_motion) {
        const PvRecord& o = r.segments[n].pvs[i];
        EXPECT_TRUE(o.done);  // exhaustive
        all = all && o.in_d1;
        pv.run.max_impulse.value = std::max(pv.run.max_impulse.value, o.run.max_impulse.value);
        pv.run.max_stretch.value = std::max(pv.run.max_stretch.value, o.run.max_stretch.value);
        pv.run.min_curvature.value = std::min(pv.run.min_curvature.value, o.run.min_curvature.value);
      }
      pv.in_d1 = d1[i] = all;
      s.d1 += all;
    }
    const std::vector<bool> d2 = RobustFilter(d1, s.num_s, s.num_a, s.num_b, sc.robustness);
    for (size_t i = 0; i < s.pvs.size(); ++i) {
      s.pvs[i].in_d2 = d2[i];
      s.d2 += d2[i];
    }
  }
  std::vector<int> subs;
  for (const SegmentSpec& spec : sc.segments)
    subs.insert(subs.end(), spec.sub_segments.begin(), spec.sub_segments.end());
  JoinSegments(x.segments, subs, sc, &x.d3, &x.best);
  return x;
}

void ExpectSameDecisions(const ProgramResult& p, const MotionResult& ref, const std::vector<MotionResult>& per_motion,
                         const Thresholds& th, bool exact_d1) {
  const MotionResult& c = p.combined;
  ASSERT_EQ(c.segments.size(), ref.segments.size());
  ExpectSameChoice(c, ref);
  for (size_t n = 0; n < ref.segments.size(); ++n) {
    const SegmentResult& a = c.segments[n];
    const SegmentResult& b = ref.segments[n];
    EXPECT_EQ(a.d0, b.d0);
    EXPECT_EQ(a.d2, b.d2) << b.name;
    if (exact_d1) {
      EXPECT_EQ(a.d1, b.d1) << b.name;
    }
    for (size_t i = 0; i < b.pvs.size(); ++i) {
      EXPECT_EQ(a.pvs[i].in_d2, b.pvs[i].in_d2) << b.name << " PV " << i;
      if (exact_d1) {
        EXPECT_EQ(a.pvs[i].in_d1, b.pvs[i].in_d1) << b.name << " PV " << i;
      }
      if (a.pvs[i].in_d1) {  // the worst over the motions
        EXPECT_TRUE(b.pvs[i].in_d1);
        EXPECT_EQ(a.pvs[i].run.max_impulse.value, b.pvs[i].run.max_impulse.value);
        EXPECT_EQ(a.pvs[i].run.max_stretch.value, b.pvs[i].run.max_stretch.value);
        EXPECT_EQ(a.pvs[i].run.min_curvature.value, b.pvs[i].run.min_curvature.value);
      }
      // The rejecting motion is named, and its own record rejects the PV; with every record known
      // it is the first motion, as listed, that does.
      const int rej = p.pvs[n][i].rejected_in;
      if (rej >= 0) {
        EXPECT_FALSE(MeetsConditions(per_motion[rej].segments[n].pvs[i].run, th, nullptr)) << b.name << " PV " << i;
        for (int m = 0; m < rej && exact_d1; ++m) EXPECT_TRUE(per_motion[m].segments[n].pvs[i].in_d1);
      } else if (exact_d1) {
        EXPECT_TRUE(b.pvs[i].in_d1) << b.name << " PV " << i;
      }
    }
  }
}

struct Case {
  Scenario sc;
  std::vector<Motion> motions;  // the program's, as listed
  std::vector<MotionResult> per_motion;
  MotionResult ref;
};

Case Make(Scenario sc, const std::string& checkpoint = "") {
  Case k{std::move(sc), {}, {}, {}};
  for (int m : k.sc.programs.front().motions) {
    k.motions.push_back(k.sc.BuildMotion(k.sc.motions[m]));
    k.per_motion.push_back(OptimizeMotion(k.sc, k.motions.back(), Options(true, 2, checkpoint)));
  }
  k.ref = Intersection(k.sc, k.per_motion);
  return k;
}

Case& Mini() {
  static Case k = Make(LoadScenario(std::string(CABLEPATH_SOURCE_DIR) + "/tests/data/mini-scenario.yaml"));
  return k;
}

TEST(Program, CutDownScenarioIsTheIntersectionOfItsMotions) {
  Case& k = Mini();
  ASSERT_EQ(k.sc.programs.size(), 1u);
  // The reference is not trivial: one motion rejects what the other accepts, and a d* exists.
  ASSERT_TRUE(k.ref.best.has_value());
  ASSERT_LT(k.ref.d3, k.per_motion[0].d3);
  const ProgramSpec& prog = k.sc.programs.front();
  const ProgramResult full = OptimizeProgram(k.sc, prog, k.motions, Options(true));
  ExpectSameDecisions(full, k.ref, k.per_motion, k.sc.thresholds, true);
  const ProgramResult pruned = OptimizeProgram(k.sc, prog, k.motions, Options(false));
  ExpectSameDecisions(pruned, k.ref, k.per_motion, k.sc.thresholds, false);
  // A PV that failed in one motion is simulated in no other. Listed the other way round (turn-j4
  // first, which rejects what nod accepts), the same decisions with fewer runs than D0 x motions.
  ProgramSpec reversed = prog;
  std::reverse(reversed.motions.begin(), reversed.motions.end());
  const std::vector<Motion> reversed_motions(k.motions.rbegin(), k.motions.rend());
  const std::vector<MotionResult> reversed_per_motion(k.per_motion.rbegin(), k.per_motion.rend());
  const ProgramResult turned = OptimizeProgram(k.sc, reversed, reversed_motions, Options(true));
  ExpectSameDecisions(turned, k.ref, reversed_per_motion, k.sc.thresholds, true);
  long long runs = 0, all = 0, turned_runs = 0;
  for (size_t n = 0; n < full.pvs.size(); ++n) {
    for (const ProgramPv& pp : full.pvs[n]) {
      runs += pp.runs;
      if (pp.rejected_in >= 0) {
        EXPECT_EQ(pp.runs, pp.rejected_in + 1);
      }
    }
    for (const ProgramPv& pp : turned.pvs[n]) {
      turned_runs += pp.runs;
      if (pp.rejected_in >= 0) {
        EXPECT_EQ(pp.runs, pp.rejected_in + 1);
      }
    }
    all += static_cast<long long>(full.pvs[n].size()) * 2;
  }
  EXPECT_LE(runs, all);
  EXPECT_LT(turned_runs, all);
  long long pruned_runs = 0;
  for (long long r : pruned.runs) pruned_runs += r;
  EXPECT_LE(pruned_runs, runs);
}

// Each own d* against the reference: it holds in another motion iff its D2 windows are in that
// motion's exhaustive D1; and the first failing segment and length are the ones named.
void ExpectOptimaChecked(const Case& k, const ProgramResult& p, int* failures) {
  int expected = 0;
  for (size_t m = 0; m < k.per_motion.size(); ++m) expected += k.per_motion[m].best.has_value();
  ASSERT_EQ(static_cast<int>(p.optima.size()), expected);
  for (const OptimumCheck& oc : p.optima) {
    const Combination& b = *k.per_motion[oc.motion].best;
    size_t f = 0;
    for (int other = 0; other < static_cast<int>(k.per_motion.size()); ++other) {
      if (other == oc.motion) continue;
      bool holds = true;
      int seg = -1, offset = 0;
      for (size_t n = 0; n < k.sc.segments.size() && holds; ++n) {
        const SegmentResult& s = k.per_motion[other].segments[n];
        std::vector<int> order{0};
        for (int d = -k.sc.robustness; d <= k.sc.robustness; ++d)
          if (d != 0) order.push_back(d);
        for (int d : order)
          if (!s.pvs[s.Index(b.s_index[n] + d, b.config[n], b.config[n + 1])].in_d1) {
            holds = false;
            seg = static_cast<int>(n);
            offset = d;
            break;
          }
      }
      if (holds) continue;
      ASSERT_LT(f, oc.fails.size());
      EXPECT_EQ(oc.fails[f].motion, other);
      EXPECT_EQ(oc.fails[f].segment, seg);
      EXPECT_EQ(oc.fails[f].s_offset, offset);
      ++f;
      ++*failures;
    }
    EXPECT_EQ(f, oc.fails.size());
  }
}

TEST(Program, OwnOptimaAreCheckedOverTheOtherMotions) {
  Case& k = Mini();
  std::vector<const MotionResult*> own;
  for (const MotionResult& r : k.per_motion) own.push_back(&r);
  const ProgramResult p = OptimizeProgram(k.sc, k.sc.programs.front(), k.motions, Options(false), own);
  ExpectSameDecisions(p, k.ref, k.per_motion, k.sc.thresholds, false);
  int failures = 0;
  ExpectOptimaChecked(k, p, &failures);
  // Both motions' d* hold in the other here; so that a failing one is checked too, nod's d* is
  // moved onto the C3 window of the PV that turn-j4 rejects (any combination will do: the check
  // reads the combination and the records only).
  int rejected = -1;
  const SegmentResult& c3 = k.per_motion[1].segments[0];
  for (int idx = 0; idx < c3.d0 && rejected < 0; ++idx)
    if (!c3.pvs[idx].in_d1) rejected = idx;
  ASSERT_GE(rejected, 0);
  MotionResult moved = k.per_motion[0];
  const PvRecord& r = c3.pvs[rejected];
  moved.best->s_index[0] = std::min(std::max(r.s_index, k.sc.robustness), c3.num_s - 1 - k.sc.robustness);
  moved.best->config[0] = r.config_a;
  moved.best->config[1] = r.config_b;
  Case with_moved = k;
  with_moved.per_motion[0] = moved;
  const ProgramResult p2 = OptimizeProgram(k.sc, k.sc.programs.front(), k.motions, Options(false),
                                           {&with_moved.per_motion[0], &with_moved.per_motion[1]});
  failures = 0;
  ExpectOptimaChecked(with_moved, p2, &failures);
  EXPECT_EQ(failures, 1);
  ASSERT_EQ(p2.optima.front().fails.size(), 1u);
  EXPECT_EQ(p2.optima.front().fails.front().violated, c3.pvs[rejected].violated);
}

TEST(Program, ReportedInResultJsonProgramsCsvAndTheSummary) {
  Case& k = Mini();
  std::vector<const MotionResult*> own;
  for (const MotionResult& r : k.per_motion) own.push_back(&r);
  const ProgramResult p = OptimizeProgram(k.sc, k.sc.programs.front(), k.motions, Options(false), own);
  const nlohmann::json j = nlohmann::json::parse(ResultJson(k.sc, k.per_motion, {p}));
  const nlohmann::json& jp = j["programs"][0];
  EXPECT_EQ(jp["name"], "both");
  EXPECT_EQ(jp["motions"][1], "turn-j4");
  EXPECT_EQ(jp["D3"], k.ref.d3);
  EXPECT_EQ(jp["segments"][0]["D2"], k.ref.segments[0].d2);
  EXPECT_EQ(jp["best"]["total_sub_segments"], k.ref.best->total_sub_segments);
  long long rejected = 0, rows_rejected = 0;
  for (const auto& m : jp["per_motion"]) rejected += m["rejected"].get<long long>();
  // programs.csv: one row per PV of every segment; a rejecting motion on each rejected row.
  std::stringstream csv(ProgramsCsv(k.sc, {p}));
  std::string line;
  int rows = -1;
  while (std::getline(csv, line)) {
    if (++rows == 0) {
      EXPECT_EQ(line.rfind("program,segment,index,", 0), 0u);
      continue;
    }
    std::vector<std::string> cols;
    std::stringstream row(line);
    for (std::string c; std::getline(row, c, ',');) cols.push_back(c);
    ASSERT_GT(cols.size(), 11u) << line;
    EXPECT_EQ(cols[0], "both");
    if (!cols[11].empty()) {  // rejected_in
      ++rows_rejected;
      EXPECT_NE(cols[10], "none") << line;
    }
  }
  EXPECT_EQ(rows, k.ref.segments[0].d0 + k.ref.segments[1].d0);
  EXPECT_EQ(rows_rejected, rejected);
  EXPECT_GT(rejected, 0);
  // The summary names, per own d*, where it fails or that it holds.
  std::ostringstream summary;
  PrintSummary(summary, k.sc, {}, {p});
  for (const OptimumCheck& oc : p.optima) {
    const std::string name = p.motions[oc.motion];
    EXPECT_NE(summary.str().find(name + "'s d* " + (oc.fails.empty() ? "holds" : "fails in")), std::string::npos)
        << summary.str();
  }
  EXPECT_NE(summary.str().find("rejected first by:"), std::string::npos);
}

TEST(Program, OneMotionProgramIsThatMotion) {
  Case& k = Mini();
  ProgramSpec one{"nod-only", {k.sc.programs.front().motions.front()}};
  const ProgramResult p = OptimizeProgram(k.sc, one, {k.motions.front()}, Options(false));
  const MotionResult own = OptimizeMotion(k.sc, k.motions.front(), Options(false));
  ASSERT_TRUE(own.best.has_value());
  ExpectSameChoice(p.combined, own);
  for (size_t n = 0; n < own.segments.size(); ++n) {
    EXPECT_EQ(p.combined.segments[n].d1, own.segments[n].d1);
    EXPECT_EQ(p.combined.segments[n].d2, own.segments[n].d2);
    EXPECT_EQ(p.combined.segments[n].simulated, own.segments[n].simulated);
  }
}

TEST(Program, BitIdenticalAcrossThreadsAndResumes) {
  Case& k = Mini();
  const ProgramSpec& prog = k.sc.programs.front();
  const std::string one = ProgramsCsv(k.sc, {OptimizeProgram(k.sc, prog, k.motions, Options(false, 1))});
  EXPECT_EQ(ProgramsCsv(k.sc, {OptimizeProgram(k.sc, prog, k.motions, Options(false, 2))}), one);
  // Resumed from a checkpoint holding part of the run: the first motion's records only.
  const fs::path dir = fs::temp_directory_path() / ("cablepath_program_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  OptimizeMotion(k.sc, k.motions.front(), Options(false, 2, dir.string()));
  const ProgramResult resumed = OptimizeProgram(k.sc, prog, k.motions, Options(false, 2, dir.string()));
  ExpectSameDecisions(resumed, k.ref, k.per_motion, k.sc.thresholds, false);
  long long restored = 0;
  for (const SegmentResult& s : resumed.combined.segments) restored += s.restored;
  EXPECT_GT(restored, 0);
  // And once more from the complete checkpoint: nothing simulated, the same file.
  const ProgramResult again = OptimizeProgram(k.sc, prog, k.motions, Options(false, 2, dir.string()));
  for (const SegmentResult& s : again.combined.segments) EXPECT_EQ(s.simulated, 0);
  EXPECT_EQ(ProgramsCsv(k.sc, {again}), ProgramsCsv(k.sc, {resumed}));
  fs::remove_all(dir);
}

TEST(Program, StudyReusesItsMotionsRunnersAsReopenedCheckpointsWouldGiveThem) {
  // RunStudy hands each motion's runner (its open checkpoints) on to the program (MotionSetups);
  // the reference reopens them, as every program did before: motion by motion, then the program
  // from the same checkpoint folder. The same records and counts (restored: what the motions
  // journaled) and the same summary; and a rerun from the complete checkpoint gives the first
  // run's programs.csv (the own optima's runs were left out of the first run's records).
  Case& k = Mini();
  const fs::path base = fs::temp_directory_path() / ("cablepath_program_setups_" + std::to_string(::getpid()));
  fs::remove_all(base);
  auto folder = [&](const std::string& name) { return (base / name).string(); };
  const StudyPlan plan = PlanStudy(k.sc, "", "", false);
  ASSERT_EQ(plan.programs.size(), 1u);
  const ProgramSpec& prog = *plan.programs.front();
  const StudyResult study = RunStudy(k.sc, plan, Options(false, 2, folder("study")));
  // Each motion alone, then the program with `own` (its motions' results, the first one's d*
  // optionally `moved`), with or without the motions' runners handed on.
  auto run = [&](const std::string& dir, bool handed_on, const std::optional<Combination>& moved,
                 std::vector<MotionResult>* motions) {
    MotionSetups setups;
    OptimizeOptions opt = Options(false, 2, dir);
    if (handed_on) opt.setups = &setups;
    motions->clear();
    for (size_t m = 0; m < k.motions.size(); ++m) motions->push_back(OptimizeMotion(k.sc, k.motions[m], opt));
    if (moved) motions->front().best = moved;
    std::vector<const MotionResult*> own;
    for (const MotionResult& r : *motions) own.push_back(&r);
    return OptimizeProgram(k.sc, prog, k.motions, opt, own);
  };
  auto expect_same = [&](const ProgramResult& a, const ProgramResult& b, const std::string& what) {
    for (size_t n = 0; n < b.combined.segments.size(); ++n) {
      EXPECT_EQ(a.combined.segments[n].restored, b.combined.segments[n].restored) << what << n;
      EXPECT_EQ(a.combined.segments[n].simulated, b.combined.segments[n].simulated) << what << n;
    }
    EXPECT_EQ(ProgramsCsv(k.sc, {a}), ProgramsCsv(k.sc, {b})) << what;
  };
  std::vector<MotionResult> motions, motions2;
  const ProgramResult ref = run(folder("reopened"), false, std::nullopt, &motions);
  for (const SegmentResult& s : ref.combined.segments) EXPECT_GT(s.restored, 0) << s.name;
  expect_same(study.programs.front(), ref, "study ");
  std::ostringstream a, b;
  PrintSummary(a, k.sc, study.motions, study.programs);
  PrintSummary(b, k.sc, motions, {ref});
  EXPECT_EQ(a.str(), b.str());
  // So that the program simulates PVs of its own (appended to a handed-on runner's checkpoints),
  // the first motion's d* is moved onto the C3 window of a PV the second motion rejects (the
  // check reads the combination and the records only; Program.OwnOptimaAreChecked...).
  const SegmentResult& c3 = motions[1].segments[0];
  int rejected = -1;
  for (int idx = 0; idx < c3.d0 && rejected < 0; ++idx)
    if (c3.pvs[idx].done && !c3.pvs[idx].in_d1) rejected = idx;
  ASSERT_GE(rejected, 0);
  ASSERT_TRUE(motions.front().best.has_value());
  Combination moved = *motions.front().best;
  moved.s_index[0] = std::min(std::max(c3.pvs[rejected].s_index, k.sc.robustness), c3.num_s - 1 - k.sc.robustness);
  moved.config[0] = c3.pvs[rejected].config_a;
  moved.config[1] = c3.pvs[rejected].config_b;
  const ProgramResult ref_moved = run(folder("reopened-moved"), false, moved, &motions2);
  const ProgramResult ref_again = run(folder("reopened-moved"), false, moved, &motions2);
  EXPECT_EQ(ProgramsCsv(k.sc, {ref_again}), ProgramsCsv(k.sc, {ref_moved})) << "rerun from the complete checkpoint";
  long long simulated = 0;
  for (const SegmentResult& s : ref_moved.combined.segments) simulated += s.simulated;
  EXPECT_GT(simulated, 0);
  expect_same(run(folder("handed-on-moved"), true, moved, &motions2), ref_moved, "handed on ");
  // Rerun on the handed-on runners' folder: every record restored, none simulated, the same file.
  const ProgramResult again = run(folder("handed-on-moved"), true, moved, &motions2);
  for (const SegmentResult& s : again.combined.segments) EXPECT_EQ(s.simulated, 0) << s.name;
  EXPECT_EQ(ProgramsCsv(k.sc, {again}), ProgramsCsv(k.sc, {ref_moved}));
  fs::remove_all(base);
}

TEST(Program, StudyWritesItsFilesAsOneSetAtAnyThreadCount) {
  // RunStudyAndWrite forms pvs.csv beside the programs (two threads) or after them (one): the
  // same texts as RunStudy's results give, written as they are; where pvs.csv, or after it
  // result.json, cannot be written (a folder in its place), the study throws after its programs and
  // leaves none of the three files nor a temporary.
  Case& k = Mini();
  const fs::path base = fs::temp_directory_path() / ("cablepath_study_write_" + std::to_string(::getpid()));
  fs::remove_all(base);
  const StudyPlan plan = PlanStudy(k.sc, "", "", false);
  ASSERT_FALSE(plan.programs.empty());
  const StudyResult ref = RunStudy(k.sc, plan, Options(false, 2));
  const ResultTexts texts = ResultFiles(k.sc, ref.motions, ref.programs);
  auto read = [](const fs::path& p) {
    std::ifstream in(p);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  };
  for (int threads : {1, 2}) {
    const fs::path dir = base / std::to_string(threads);
    fs::create_directories(dir);
    const StudyOutput out = RunStudyAndWrite(k.sc, plan, Options(false, threads), dir.string());
    EXPECT_EQ(out.texts.pvs_csv, texts.pvs_csv) << threads;
    EXPECT_EQ(out.texts.programs_csv, texts.programs_csv) << threads;
    EXPECT_EQ(out.texts.result_json, texts.result_json) << threads;
    EXPECT_EQ(read(dir / "pvs.csv"), texts.pvs_csv) << threads;
    EXPECT_EQ(read(dir / "programs.csv"), texts.programs_csv) << threads;
    EXPECT_EQ(read(dir / "result.json"), texts.result_json) << threads;
    EXPECT_EQ(RunStudyAndWrite(k.sc, plan, Options(false, threads), "").texts.pvs_csv, texts.pvs_csv);
    for (const char* in_the_way : {"pvs.csv", "result.json"}) {
      const fs::path blocked = base / (std::string("blocked-") + in_the_way + std::to_string(threads));
      fs::create_directories(blocked / in_the_way);
      EXPECT_THROW(RunStudyAndWrite(k.sc, plan, Options(false, threads), blocked.string()), std::runtime_error);
      int files = 0;
      for (const auto& e : fs::directory_iterator(blocked)) files += e.is_regular_file();
      EXPECT_EQ(files, 0) << threads << " threads, " << in_the_way << " in the way: a file or temporary left";
    }
  }
  fs::remove_all(base);
}

TEST(Program, Kr5CellIsTheIntersectionOfItsMotions) {
  // The KR5 cell with a second motion, the mirror of its transit (axis 1 the other way, the
  // reach deeper), and a program of both.
  Scenario sc = LoadScenario(std::string(CABLEPATH_SOURCE_DIR) + "/data/scenarios/kr5-transit.yaml");
  MotionSpec mirror = sc.motions.front();
  mirror.name = "wave-back";
  mirror.poses[1].joints_deg << -30, -30, 45, 0, -15, 0;
  sc.motions.push_back(mirror);
  sc.programs.push_back({"both", {0, 1}});
  sc.segments[0].sub_segments.resize(5);  // 62..66 sub-segments, to keep the test short
  const fs::path dir = fs::temp_directory_path() / ("cablepath_program_kr5_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  Case k = Make(std::move(sc), dir.string());
  const ProgramResult pruned = OptimizeProgram(k.sc, k.sc.programs.front(), k.motions, Options(false));
  ExpectSameDecisions(pruned, k.ref, k.per_motion, k.sc.thresholds, false);
  // Exhaustive, on the records of the motions' own runs (restored from their checkpoints).
  const ProgramResult full = OptimizeProgram(k.sc, k.sc.programs.front(), k.motions, Options(true, 2, dir.string()));
  ExpectSameDecisions(full, k.ref, k.per_motion, k.sc.thresholds, true);
  fs::remove_all(dir);
  // The motions' own optima over each other: here wave's d* fails in wave-back.
  std::vector<const MotionResult*> own;
  for (const MotionResult& r : k.per_motion) own.push_back(&r);
  const ProgramResult checked = OptimizeProgram(k.sc, k.sc.programs.front(), k.motions, Options(false), own);
  int failures = 0;
  ExpectOptimaChecked(k, checked, &failures);
}

}  // namespace
}  // namespace cablepath

namespace cablepath {
namespace {

TEST(StudyViewFile, NamesNeverLeaveTheViewFolder) {
  EXPECT_EQ(StudyViewFile("out", "yaw-90"), "out/view/yaw-90.glb");
  EXPECT_EQ(StudyViewFile("out", "yaw0", "all-yaws"), "out/view/all-yaws@yaw0.glb");
  const std::string escaped = StudyViewFile("out", "../../etc/x");
  EXPECT_EQ(escaped.rfind("out/view/______etc_x~", 0), 0u) << escaped;
  EXPECT_EQ(escaped.find('/', 9), std::string::npos) << escaped;
  // Two names that map to the same safe name get different files.
  EXPECT_NE(StudyViewFile("out", "a/b"), StudyViewFile("out", "a.b"));
  EXPECT_NE(StudyViewFile("out", "m", "p/q"), StudyViewFile("out", "m", "p_q"));
}

}  // namespace
}  // namespace cablepath
