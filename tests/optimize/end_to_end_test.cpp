// The pipeline end to end on the cut-down scenario: counts, determinism across thread counts,
// and resuming from a checkpoint.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>

#include "optimize/pipeline.h"
#include "optimize/report.h"
#include "tests/sim/same_record.h"

namespace cablepath {
namespace {

namespace fs = std::filesystem;
const std::string kMini = std::string(CABLEPATH_SOURCE_DIR) + "/tests/data/mini-scenario.yaml";

struct Mini {
  Scenario sc = LoadScenario(kMini);
  Motion motion = sc.BuildMotion(sc.motions.front());
};

Mini& Shared() {
  static Mini m;
  return m;
}

OptimizeOptions Quiet(int threads, const std::string& checkpoint = "") {
  OptimizeOptions opt;
  opt.threads = threads;
  opt.progress = false;
  opt.checkpoint_dir = checkpoint;
  return opt;
}

// pvs.csv as WritePvsCsv writes it.
std::string PvsCsv(const Scenario& sc, const MotionResult& r) {
  const fs::path path = fs::temp_directory_path() / ("cablepath_pvs_" + std::to_string(::getpid()) + ".csv");
  WritePvsCsv(path.string(), sc, {r});
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  fs::remove(path);
  return text.str();
}

TEST(EndToEnd, CountsFollowTheCandidateSets) {
  Mini& m = Shared();
  OptimizeOptions opt = Quiet(2);
  opt.exhaustive = true;
  const MotionResult r = OptimizeMotion(m.sc, m.motion, opt);
  ASSERT_EQ(r.segments.size(), 2u);
  EXPECT_EQ(r.segments[0].d0, 3 * 2 * 2);  // Eq. 2: I x J3 x J4
  EXPECT_EQ(r.segments[1].d0, 3 * 2 * 1);
  for (const SegmentResult& s : r.segments) {
    EXPECT_LE(s.d2, s.d1);
    EXPECT_LE(s.d1, s.d0);
    for (const PvRecord& pv : s.pvs) {
      EXPECT_TRUE(pv.done);
      EXPECT_EQ(pv.in_d1, pv.violated.empty());
      if (pv.in_d2) {
        EXPECT_TRUE(pv.in_d1);
        EXPECT_EQ(pv.s_index, 1);  // with R = 1 and three lengths only the middle one can be robust
      }
    }
  }
  // The cut-down thresholds leave applicable PVs; d* is one of them: robust on both segments,
  // sharing G4's configuration, its length the sum of its segments'.
  ASSERT_GT(r.d3, 0);
  ASSERT_TRUE(r.best.has_value());
  EXPECT_EQ(r.best->s_index, (std::vector<int>{1, 1}));
  const PvRecord& c3 = r.segments[0].pvs[r.segments[0].Index(1, r.best->config[0], r.best->config[1])];
  const PvRecord& c4 = r.segments[1].pvs[r.segments[1].Index(1, r.best->config[1], r.best->config[2])];
  EXPECT_TRUE(c3.in_d2);
  EXPECT_TRUE(c4.in_d2);
  EXPECT_EQ(r.best->total_sub_segments, m.sc.segments[0].sub_segments[1] + m.sc.segments[1].sub_segments[1]);
}

TEST(EndToEnd, WholeCableModeFindsTheSameOptimum) {
  // Sec. 5.2's whole-cable simulation of every combination. The guides are kinematic, so the
  // segments are mechanically independent: the optimum must be the segment pipeline's.
  Mini& m = Shared();
  const MotionResult seg = OptimizeMotion(m.sc, m.motion, Quiet(2));
  const MotionResult whole = OptimizeWholeCable(m.sc, m.motion, Quiet(2));
  EXPECT_EQ(whole.whole_d0, 3 * 3 * 2 * 2 * 1);
  ASSERT_TRUE(seg.best.has_value());
  ASSERT_TRUE(whole.best.has_value());
  EXPECT_EQ(whole.best->total_sub_segments, seg.best->total_sub_segments);
  EXPECT_EQ(whole.best->s_index, seg.best->s_index);
  EXPECT_EQ(whole.best->config, seg.best->config);
  EXPECT_EQ(whole.d3, seg.d3);
}

// Every record of two runs of the same motion, field by field and bit for bit.
void ExpectSameRecords(const MotionResult& a, const MotionResult& b, const std::string& what) {
  ASSERT_EQ(a.segments.size(), b.segments.size());
  for (size_t n = 0; n < a.segments.size(); ++n) {
    ASSERT_EQ(a.segments[n].pvs.size(), b.segments[n].pvs.size());
    for (size_t i = 0; i < a.segments[n].pvs.size(); ++i)
      ExpectSameRecord(a.segments[n].pvs[i].run, b.segments[n].pvs[i].run,
                       what + " " + a.segments[n].name + " PV " + std::to_string(i));
  }
}

TEST(EndToEnd, EveryRecordIdenticalForOneAndEightThreads) {
  Mini& m = Shared();
  const MotionResult one = OptimizeMotion(m.sc, m.motion, Quiet(1));
  const MotionResult eight = OptimizeMotion(m.sc, m.motion, Quiet(8));
  ExpectSameRecords(one, eight, "8 threads");
  EXPECT_EQ(PvsCsv(m.sc, one), PvsCsv(m.sc, eight));
  EXPECT_EQ(ResultJson(m.sc, {one}), ResultJson(m.sc, {eight}));
}

// The PVs of one length a thread steps together (OptimizeOptions::lanes, RunCables): every record
// is the one of PVs run one at a time, for segments and for whole cables, at one and two threads.
TEST(EndToEnd, EveryRecordIdenticalWhicheverPvsAreSteppedTogether) {
  Mini& m = Shared();
  auto lanes = [](int n, int threads) {
    OptimizeOptions o = Quiet(threads);
    o.exhaustive = true;
    o.lanes = n;
    return o;
  };
  const MotionResult alone = OptimizeMotion(m.sc, m.motion, lanes(1, 1));
  const MotionResult four = OptimizeMotion(m.sc, m.motion, lanes(kBatchLanes, 1));
  const MotionResult four2 = OptimizeMotion(m.sc, m.motion, lanes(kBatchLanes, 2));
  ExpectSameRecords(alone, four, "4 lanes");
  ExpectSameRecords(alone, four2, "4 lanes, 2 threads");
  EXPECT_EQ(PvsCsv(m.sc, alone), PvsCsv(m.sc, four));
  EXPECT_EQ(ResultJson(m.sc, {alone}), ResultJson(m.sc, {four2}));
  // Groups were formed (one thread: every length's PVs of a segment are queued together), and
  // PVs of one length ran their motion side by side.
  int grouped = 0, stepping_lengths = 0;
  for (size_t n = 0; n < four.segments.size(); ++n) {
    EXPECT_EQ(alone.segments[n].grouped, 0);
    grouped += four.segments[n].grouped;
    const SegmentResult& s = four.segments[n];
    for (int i = 0; i < s.num_s; ++i) {
      int stepped = 0;
      for (int j = 0; j < s.num_a; ++j)
        for (int k = 0; k < s.num_b; ++k) stepped += s.pvs[s.Index(i, j, k)].run.steps > 0;
      stepping_lengths += stepped >= 2;
    }
  }
  EXPECT_GT(grouped, 0);
  EXPECT_GT(stepping_lengths, 0);
  const MotionResult whole_alone = OptimizeWholeCable(m.sc, m.motion, lanes(1, 2));
  const MotionResult whole_four = OptimizeWholeCable(m.sc, m.motion, lanes(kBatchLanes, 2));
  EXPECT_EQ(whole_alone.whole_grouped, 0);
  EXPECT_GT(whole_four.whole_grouped, 0);
  ASSERT_EQ(whole_alone.whole_pvs.size(), whole_four.whole_pvs.size());
  for (size_t i = 0; i < whole_alone.whole_pvs.size(); ++i)
    ExpectSameRecord(whole_alone.whole_pvs[i].run, whole_four.whole_pvs[i].run, "whole cable " + std::to_string(i));
  // Other lane counts are refused, naming the option and the value.
  for (const int bad : {0, 2, kBatchLanes + 1}) {
    try {
      OptimizeMotion(m.sc, m.motion, lanes(bad, 1));
      ADD_FAILURE() << "lanes = " << bad << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("lanes = " + std::to_string(bad)), std::string::npos) << e.what();
    }
  }
}

std::vector<std::string> Lines(const fs::path& file) {
  std::ifstream in(file);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

TEST(EndToEnd, ResumingFromACheckpointSimulatesOnlyWhatIsMissing) {
  Mini& m = Shared();
  const fs::path dir = fs::temp_directory_path() / ("cablepath_ckpt_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  // The uninterrupted run (writing its checkpoint as it goes).
  // Exhaustive: every PV has a record, so that the counts below are the checkpoint's alone (the
  // pruned run's resume is the same code path).
  OptimizeOptions all = Quiet(2, dir.string());
  all.exhaustive = true;
  const MotionResult full = OptimizeMotion(m.sc, m.motion, all);
  ASSERT_EQ(full.segments.size(), 2u);
  for (const SegmentResult& s : full.segments) {
    EXPECT_EQ(s.restored, 0);
    EXPECT_EQ(s.simulated, s.d0);
  }
  const std::string csv = PvsCsv(m.sc, full), json = ResultJson(m.sc, {full});
  // An interruption: each segment's file cut to its header and first K records (in the order they
  // were appended), then a record cut short. K differs per segment.
  const std::map<std::string, size_t> keep{{"nod.C3.ckpt", 5}, {"nod.C4.ckpt", 2}};
  std::map<std::string, std::set<int>> kept;
  for (const auto& f : fs::directory_iterator(dir)) {
    const std::string name = f.path().filename().string();
    ASSERT_EQ(keep.count(name), 1u) << name;
    const std::vector<std::string> lines = Lines(f.path());
    std::ofstream out(f.path(), std::ios::trunc);
    out << lines.at(0) << "\n";  // the header
    for (size_t i = 1; i < lines.size() && kept[name].size() < keep.at(name); ++i) {
      const nlohmann::json j = nlohmann::json::parse(lines[i]);
      if (!j.contains("index")) continue;  // a journal line ("begin"), not a record
      out << lines[i] << "\n";
      kept[name].insert(j["index"].get<int>());
    }
    out << "{\"crc\":\"5c54241c\",\"failed_contact_queries\":0,\"index\":7,\"max_imp";  // half-written
  }
  const MotionResult resumed = OptimizeMotion(m.sc, m.motion, all);
  const int kept_c3 = static_cast<int>(kept["nod.C3.ckpt"].size()),
            kept_c4 = static_cast<int>(kept["nod.C4.ckpt"].size());
  ASSERT_EQ(kept_c3, 5);
  ASSERT_EQ(kept_c4, 2);
  EXPECT_EQ(resumed.segments[0].restored, kept_c3);
  EXPECT_EQ(resumed.segments[0].simulated, resumed.segments[0].d0 - kept_c3);
  EXPECT_EQ(resumed.segments[1].restored, kept_c4);
  EXPECT_EQ(resumed.segments[1].simulated, resumed.segments[1].d0 - kept_c4);
  // result.json holds results only: a resumed run's is the uninterrupted run's, byte for byte.
  EXPECT_EQ(PvsCsv(m.sc, resumed), csv);
  EXPECT_EQ(ResultJson(m.sc, {resumed}), json);
  // The checkpoint is now complete: nothing is simulated, at one thread as at two.
  OptimizeOptions one = all;
  one.threads = 1;
  const MotionResult again = OptimizeMotion(m.sc, m.motion, one);
  for (const SegmentResult& s : again.segments) {
    EXPECT_EQ(s.restored, s.d0);
    EXPECT_EQ(s.simulated, 0);
  }
  EXPECT_EQ(PvsCsv(m.sc, again), csv);
  // Restored records are the checkpoint's: PV 0's record with its settle iterations changed to
  // 987654 fails its checksum, so it is not restored but simulated again (docs/RELIABILITY.md).
  {
    const fs::path c4 = dir / "nod.C4.ckpt";
    std::vector<std::string> lines = Lines(c4);
    bool changed = false;
    for (std::string& l : lines) {
      if (l.empty()) continue;
      nlohmann::json j = nlohmann::json::parse(l);
      if (j.contains("index") && j["index"] == 0) {
        j["settle_iterations"] = 987654;
        l = j.dump();
        changed = true;
      }
    }
    ASSERT_TRUE(changed);
    std::ofstream out(c4, std::ios::trunc);
    for (const std::string& l : lines) out << l << "\n";
  }
  const MotionResult tampered = OptimizeMotion(m.sc, m.motion, one);
  EXPECT_EQ(tampered.segments[1].restored, tampered.segments[1].d0 - 1);
  EXPECT_EQ(tampered.segments[1].simulated, 1);
  EXPECT_NE(tampered.segments[1].pvs[0].run.settle_iterations, 987654);
  EXPECT_EQ(PvsCsv(m.sc, tampered), csv);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace cablepath

namespace cablepath {
namespace {

// Motions that start at the same Theta(0) share each PV's start state (StartStateCache): a motion
// run with the states another motion left must give exactly what it gives on its own.
TEST(EndToEnd, SharedStartStatesChangeNoResult) {
  const Scenario sc = LoadScenario(std::string(CABLEPATH_SOURCE_DIR) + "/tests/data/mini-scenario.yaml");
  const Motion motion = sc.BuildMotion(sc.motions.front());
  // Every record, as pvs.csv writes it.
  auto records = [&](const MotionResult& r) {
    const std::string path =
        (fs::temp_directory_path() / ("cablepath-shared-" + std::to_string(::getpid()) + ".csv")).string();
    WritePvsCsv(path, sc, {r});
    std::ifstream in(path);
    std::stringstream text;
    text << in.rdbuf();
    fs::remove(path);
    return text.str();
  };
  OptimizeOptions alone;
  alone.threads = 2;
  alone.progress = false;
  alone.exhaustive = true;  // every PV settles, so that every cache entry is filled
  const std::string expected = records(OptimizeMotion(sc, motion, alone));
  StartStateCache cache;
  OptimizeOptions shared = alone;
  shared.start_cache = &cache;
  const std::string first = records(OptimizeMotion(sc, motion, shared));
  ASSERT_FALSE(cache.segments.empty());
  for (const auto& seg : cache.segments)
    for (const StartState& s : seg) EXPECT_TRUE(s.valid);
  const std::string second = records(OptimizeMotion(sc, motion, shared));
  EXPECT_EQ(first, expected);
  EXPECT_EQ(second, expected);
  // A motion from another Theta(0) does not take them: its first sample differs.
  Motion moved = motion;
  for (auto& q : moved.q) q[0] += 0.01;
  EXPECT_EQ(records(OptimizeMotion(sc, moved, shared)), records(OptimizeMotion(sc, moved, alone)));
}

TEST(EndToEnd, MotionsInOnePoolGiveTheRecordsOfEachMotionAlone) {
  // The cut-down scenario's two motions and the first from another Theta(0), in one pool
  // (OptimizeMotions, sharing start states: the moved motion's claims overwrite the slots the first
  // filled, and the motions' PVs run side by side on two threads), pruned and exhaustive, lanes 4
  // and 1: each motion's records and counts as OptimizeMotion gives them alone, without a cache.
  const Scenario sc = LoadScenario(kMini);
  std::vector<Motion> motions;
  for (const MotionSpec& m : sc.motions) motions.push_back(sc.BuildMotion(m));
  ASSERT_GE(motions.size(), 2u);
  Motion moved = motions.front();
  moved.name = "moved";
  for (auto& q : moved.q) q[0] += 0.01;
  motions.push_back(moved);
  std::vector<const Motion*> all;
  for (const Motion& m : motions) all.push_back(&m);
  for (const bool exhaustive : {false, true})
    for (const int lanes : {kBatchLanes, 1}) {
      const std::string what = std::string(exhaustive ? "exhaustive" : "pruned") + ", lanes " + std::to_string(lanes);
      OptimizeOptions alone = Quiet(2);
      alone.exhaustive = exhaustive;
      alone.lanes = lanes;
      StartStateCache cache;
      OptimizeOptions pooled = alone;
      pooled.start_cache = &cache;
      // Every third PV's slot held from outside, as by another run: those PVs run without it,
      // their records unchanged, and the slots are never touched.
      std::vector<std::pair<int, int64_t>> outside;
      {
        std::vector<SegmentResult> shape;
        for (const SegmentSpec& spec : sc.segments) {
          SegmentResult seg;
          seg.pvs.resize(spec.sub_segments.size() * sc.guides[spec.from].candidates.size() *
                         sc.guides[spec.to].candidates.size());
          shape.push_back(seg);
        }
        cache.segments.resize(shape.size());
        for (size_t n = 0; n < shape.size(); ++n) cache.segments[n].resize(shape[n].pvs.size());
        cache.held.resize(shape.size());
        for (size_t n = 0; n < shape.size(); ++n) cache.held[n].assign(shape[n].pvs.size(), 0);
        for (size_t n = 0; n < shape.size(); ++n)
          for (int64_t i = 0; i < static_cast<int64_t>(shape[n].pvs.size()); i += 3) {
            ASSERT_NE(cache.Claim(static_cast<int>(n), i, motions.front().q.front()), nullptr);
            outside.emplace_back(static_cast<int>(n), i);
          }
      }
      const std::vector<MotionResult> together = OptimizeMotions(sc, all, pooled);
      for (const auto& [n, i] : outside) {
        EXPECT_FALSE(cache.segments[n][i].valid) << what << ": slot " << n << ":" << i << " was written";
        cache.Release(n, i);
      }
      ASSERT_EQ(together.size(), motions.size());
      for (size_t m = 0; m < motions.size(); ++m) {
        const MotionResult own = OptimizeMotion(sc, motions[m], alone);
        EXPECT_EQ(together[m].name, motions[m].name);
        EXPECT_EQ(PvsCsv(sc, together[m]), PvsCsv(sc, own)) << what << ", " << motions[m].name;
        for (size_t n = 0; n < own.segments.size(); ++n)
          EXPECT_EQ(together[m].segments[n].simulated, own.segments[n].simulated) << what << ", " << motions[m].name;
        EXPECT_EQ(together[m].d3, own.d3) << what;
      }
      for (const auto& held : cache.held)
        for (const int h : held) EXPECT_EQ(h, 0) << what << ": a start state left held";
    }
  // Two motions of one name would share their checkpoints: refused.
  EXPECT_THROW(OptimizeMotions(sc, {all[0], all[0]}, Quiet(2)), std::invalid_argument);
}

}  // namespace
}  // namespace cablepath

namespace cablepath {
namespace {

// The KR5 cell (real STL meshes from dart-doc: every contact with the arm goes through FCL's mesh
// queries), cut to three PVs: G1 at 280 mm with S = 63, 64, 65. Run through (no stop at the first
// violation), 63 and 64 sag onto the forearm during the motion and stay on it; 65 rests on it
// already in its start state (settled there: the static solve with the contacts' moments). Each
// record bit-identical at 1, 2 and 8 threads, pvs.csv byte for byte, and a PV run again on its
// own, after the others, gives its record again.
TEST(Determinism, MeshContactRecordsBitIdenticalAtOneTwoAndEightThreads) {
  Scenario sc = LoadScenario(std::string(CABLEPATH_SOURCE_DIR) + "/data/scenarios/kr5-transit.yaml");
  for (const RobotLink& link : sc.robot->links)
    for (const CollisionGeometry& g : link.collisions) EXPECT_EQ(g.type, GeometryType::kMesh) << link.name;
  sc.guides[0].candidates = {sc.guides[0].candidates[0]};
  sc.segments[0].sub_segments = {63, 64, 65};
  sc.stop_at_first_violation = false;
  const Motion motion = sc.BuildMotion(sc.motions.front());
  std::vector<MotionResult> runs;
  for (const int threads : {1, 2, 8}) {
    OptimizeOptions opt = Quiet(threads);
    opt.exhaustive = true;  // all three PVs, whatever their windows hold
    runs.push_back(OptimizeMotion(sc, motion, opt));
  }
  const SegmentResult& seg = runs[0].segments[0];
  ASSERT_EQ(seg.pvs.size(), 3u);
  EXPECT_GT(seg.pvs[0].run.max_impulse.value, 0.0);
  EXPECT_GT(seg.pvs[1].run.max_impulse.value, 0.0);
  EXPECT_EQ(seg.pvs[2].run.status, RunStatus::kOk) << seg.pvs[2].run.message;
  EXPECT_GT(seg.pvs[2].run.max_impulse.value, 0.0);
  const std::string csv = PvsCsv(sc, runs[0]);
  for (size_t r = 1; r < runs.size(); ++r) {
    const std::string what = std::to_string(r == 1 ? 2 : 8) + " threads";
    ExpectSameRecords(runs[0], runs[r], what);
    EXPECT_EQ(PvsCsv(sc, runs[r]), csv) << what;
  }
  // S = 64 once more, alone, after every other run in this process.
  const auto world = std::make_shared<const CollisionWorld>(sc.robot.get(), sc.fixtures);
  const auto poses = LinkPosesOverMotion(*sc.robot, motion);
  const GuideSpec& g1 = sc.guides[0];
  const GuideSpec& g2 = sc.guides[1];
  const std::vector<GuideFrame> guides{{g1.name, g1.link_index, g1.candidates[0].ToPose()},
                                       {g2.name, g2.link_index, g2.candidates[0].ToPose()}};
  const RunRecord again = RunCable(*sc.robot, world, sc.cable, guides, {64}, motion, sc.run, nullptr, &poses);
  ExpectSameRecord(again, seg.pvs[1].run, "S = 64 rerun");
}

}  // namespace
}  // namespace cablepath
