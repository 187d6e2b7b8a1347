// The pipeline end to end on the cut-down scenario: counts, determinism across thread counts,
// and resuming from a checkpoint.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "optimize/pipeline.h"
#include "optimize/report.h"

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

std::string Optimize(int threads, const std::string& checkpoint = "") {
  Mini& m = Shared();
  return ResultJson(m.sc, {OptimizeMotion(m.sc, m.motion, Quiet(threads, checkpoint))});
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

TEST(EndToEnd, ResultIdenticalForOneAndTwoThreads) {
  const std::string one = Optimize(1), two = Optimize(2);
  EXPECT_EQ(one, two);
}

TEST(EndToEnd, ResumingFromACheckpointGivesTheSameResult) {
  const fs::path dir = fs::temp_directory_path() / ("cablepath_ckpt_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const std::string uninterrupted = Optimize(2);
  Optimize(2, dir.string());
  // Simulate an interruption: keep the header and a few records, then a record cut short.
  for (const auto& f : fs::directory_iterator(dir)) {
    std::ifstream in(f.path());
    std::vector<std::string> lines;
    for (std::string l; std::getline(in, l);) lines.push_back(l);
    in.close();
    std::ofstream out(f.path(), std::ios::trunc);
    size_t kept = 0;
    for (size_t i = 0; i < lines.size() && kept < 4; ++i) {
      out << lines[i] << "\n";
      if (!lines[i].empty()) ++kept;
    }
    out << "\n7,0,0,12,0x1.8p-3";  // half-written
  }
  const std::string resumed = Optimize(2, dir.string());
  EXPECT_EQ(uninterrupted, resumed);
  // A finished checkpoint is reused as it is.
  EXPECT_EQ(uninterrupted, Optimize(1, dir.string()));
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
    const std::string path = (fs::temp_directory_path() / ("cablepath-shared-" + std::to_string(::getpid()) + ".csv")).string();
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

}  // namespace
}  // namespace cablepath
