// RunCable (sim/cable_run.cpp) on a small synthetic cell: a bench (the robot's root link, a box
// whose top is at z = 0) and a slider on a prismatic joint along x. Guide A sits on the bench, guide
// B on the slider, both 5 mm above the bench top with the cable along +x: the sub-segments next to
// the guides are 1 mm from the bench, inside the 2 mm contact margin.
// Tested: a segment too short for its guides, which contacts the guide exclusion leaves out, ignored
// obstacles, stopping at the first violation against running through, shared link poses.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "optimize/pipeline.h"
#include "sim/cable_run.h"
#include "tests/sim/same_record.h"

namespace cablepath {
namespace {

constexpr double kHeight = 0.005;  // m, guides above the bench top
constexpr double kSpan = 0.15;     // m, guide A to guide B at q = 0

// Links: the bench (root; its top, optionally), the slider (prismatic along x; guide B, no
// geometry) and the lift (prismatic along z) with a bump, a box 40 mm wide under the middle of the
// span whose top starts 20 mm below the bench top and rises with the lift.
std::shared_ptr<const RobotModel> BenchRobot(bool bench_box) {
  auto robot = std::make_shared<RobotModel>();
  robot->name = "bench";
  RobotLink bench, slider, lift;
  bench.name = "bench";
  if (bench_box) {
    CollisionGeometry top;
    top.type = GeometryType::kBox;
    top.size = Vec3(0.4, 0.2, 0.05);
    top.X_LG.p = Vec3(0.075, 0, -0.025);
    bench.collisions.push_back(top);
  }
  slider.name = "slider";
  slider.parent_joint = 0;
  lift.name = "lift";
  lift.parent_joint = 1;
  CollisionGeometry bump;
  bump.type = GeometryType::kBox;
  bump.size = Vec3(0.04, 0.1, 0.04);
  bump.X_LG.p = Vec3(0.5 * kSpan, 0, -0.04);
  lift.collisions.push_back(bump);
  auto prismatic = [](const char* name, int child, const Vec3& axis, int dof) {
    RobotJoint j;
    j.name = name;
    j.type = JointType::kPrismatic;
    j.parent_link = 0;
    j.child_link = child;
    j.axis = axis;
    j.lower = -1;
    j.upper = 1;
    j.dof = dof;
    return j;
  };
  robot->links = {bench, slider, lift};
  robot->joints = {prismatic("slide", 1, Vec3::UnitX(), 0), prismatic("raise", 2, Vec3::UnitZ(), 1)};
  robot->dof_joints = {0, 1};
  return robot;
}

// The bench top as a fixture instead (robot without geometry).
std::vector<Fixture> BenchFixture() {
  Fixture f;
  f.name = "bench_top";
  f.size = Vec3(0.4, 0.2, 0.05);
  f.X_WF.p = Vec3(0.075, 0, -0.025);
  return {f};
}

std::vector<GuideFrame> Guides() {
  return {{"A", 0, Pose{Vec3(0, 0, kHeight), Quat::Identity()}},
          {"B", 1, Pose{Vec3(kSpan, 0, kHeight), Quat::Identity()}}};
}

// `samples` samples at 1 ms; the slider moves by `slide` and the lift by `raise` (m), linearly.
Motion CellMotion(int samples, double slide, double raise = 0.0) {
  Motion m;
  m.name = "cell";
  m.dt = 1e-3;
  for (int k = 0; k < samples; ++k) {
    const double f = static_cast<double>(k) / (samples - 1);
    m.q.push_back(Eigen::Vector2d(slide * f, raise * f));
  }
  return m;
}

RunOptions Options() {
  RunOptions o;
  o.settle_time = 2.0;
  return o;
}

struct Cell {
  std::shared_ptr<const RobotModel> robot;
  std::shared_ptr<const CollisionWorld> world;
  explicit Cell(bool bench_box, const std::vector<Fixture>& fixtures = {})
      : robot(BenchRobot(bench_box)), world(std::make_shared<const CollisionWorld>(robot.get(), fixtures)) {}
};

// Which sub-segments ever had a contact plane over a run (the bump stays below the cable here).
struct Touched {
  std::set<int> sub_segments;
  int observed = 0;
};

RunRecord RunObserved(const Cell& cell, const std::vector<int>& subs, const Motion& motion, const RunOptions& opt,
                      Touched* touched) {
  const StepObserver observer = [&](double, const Cable& cable, const ChainState&, const StepResult& step,
                                    const CableMetrics&) {
    ++touched->observed;
    for (const ContactPlane& c : step.contacts)
      for (int k = 0; k < cable.sub_segments(); ++k)
        if (cable.BodyOf(k) == c.body) touched->sub_segments.insert(k);
  };
  return RunCable(*cell.robot, cell.world, CableProperties{}, Guides(), subs, motion, opt, observer);
}

TEST(CableRun, SegmentShorterThanItsGuidesDistanceIsTooShortAndNotSimulated) {
  const Cell cell(true);
  const Motion motion = CellMotion(50, 0.0);
  int observed = 0;
  const StepObserver count = [&](double, const Cable&, const ChainState&, const StepResult&, const CableMetrics&) {
    ++observed;
  };
  // 29 sub-segments are 145 mm, the guides 150 mm apart at Theta(0).
  const RunRecord r = RunCable(*cell.robot, cell.world, CableProperties{}, Guides(), {29}, motion, Options(), count);
  EXPECT_EQ(r.status, RunStatus::kTooShort);
  EXPECT_TRUE(r.stopped_early);
  EXPECT_EQ(r.steps, 0);
  EXPECT_EQ(observed, 0);
  EXPECT_DOUBLE_EQ(r.max_stretch.value, kSpan / (29 * 0.005));
  EXPECT_EQ(r.max_stretch.time, 0.0);
  EXPECT_NE(r.message.find("too short"), std::string::npos) << r.message;
  // The distance at Theta(0) decides: with the slider moved 10 mm toward A at t = 0 the same
  // segment is long enough.
  Motion closer = motion;
  for (auto& q : closer.q) q[0] = -0.01;
  const RunRecord fits = RunCable(*cell.robot, cell.world, CableProperties{}, Guides(), {29}, closer, Options());
  EXPECT_NE(fits.status, RunStatus::kTooShort) << fits.message;
  // 31 sub-segments (155 mm) fit at q = 0 and are simulated over every sample.
  const RunRecord ok = RunCable(*cell.robot, cell.world, CableProperties{}, Guides(), {31}, motion, Options());
  EXPECT_EQ(ok.status, RunStatus::kOk) << ok.message;
  EXPECT_EQ(ok.steps, 49);
  // A cable of two segments is too short when one of them is, with that segment's stretch.
  std::vector<GuideFrame> three = Guides();
  three.push_back({"C", 0, Pose{Vec3(2 * kSpan, 0, kHeight), Quat::Identity()}});
  const RunRecord two = RunCable(*cell.robot, cell.world, CableProperties{}, three, {31, 20}, motion, Options());
  EXPECT_EQ(two.status, RunStatus::kTooShort);
  EXPECT_DOUBLE_EQ(two.max_stretch.value, kSpan / (20 * 0.005));
}

TEST(CableRun, GuideExclusionLeavesOutOnlyTheGuidesOwnLinks) {
  // ConfigureContacts: the `guide_exclusion` sub-segments next to a guide never touch the obstacles
  // of the link that guide sits on. Guide A is on the bench: its first sub-segments never touch
  // the bench. Guide B is on the slider (no geometry): the last sub-segment, as close to the
  // bench as the first, does touch it.
  const Cell cell(true);
  const Motion motion = CellMotion(100, 0.0);
  const int n = 36;
  // The contacts are speculative (within the margin, none pushing), so leaving some out changes
  // nothing else: with exclusion e the touching sub-segments are those of no exclusion but 0..e-1.
  Touched all;
  RunOptions none = Options();
  none.guide_exclusion = 0;
  ASSERT_EQ(RunObserved(cell, {n}, motion, none, &all).status, RunStatus::kOk);
  EXPECT_EQ(all.observed, 100);
  EXPECT_EQ(all.sub_segments.count(0), 1u);
  EXPECT_EQ(all.sub_segments.count(n - 1), 1u);
  for (const int exclusion : {1, 2}) {
    RunOptions opt = Options();
    opt.guide_exclusion = exclusion;
    Touched t;
    const RunRecord r = RunObserved(cell, {n}, motion, opt, &t);
    SCOPED_TRACE("guide_exclusion " + std::to_string(exclusion));
    ASSERT_EQ(r.status, RunStatus::kOk) << r.message;
    std::set<int> expected = all.sub_segments;
    for (int k = 0; k < exclusion; ++k) expected.erase(k);
    EXPECT_EQ(t.sub_segments, expected);
    EXPECT_EQ(t.sub_segments.count(n - 1), 1u) << "the last sub-segment, at guide B on the slider";
  }
}

TEST(CableRun, IgnoredObstaclesTouchNothingWhetherLinkOrFixture) {
  const Motion motion = CellMotion(100, 0.0);
  const int n = 36;
  // The bench as the guide's link (ignored by its link name) and as a fixture (by its name); a
  // fixture is no guide's link, so without ignoring it even the first sub-segment touches it.
  const Cell link_cell(true), fixture_cell(false, BenchFixture());
  for (const auto& [cell, name] : {std::pair{&link_cell, "bench"}, std::pair{&fixture_cell, "bench_top"}}) {
    SCOPED_TRACE(name);
    Touched all, none, other;
    RunOptions opt = Options();
    const RunRecord touching = RunObserved(*cell, {n}, motion, opt, &all);
    ASSERT_EQ(touching.status, RunStatus::kOk) << touching.message;
    EXPECT_FALSE(all.sub_segments.empty());
    if (cell == &fixture_cell) {
      EXPECT_EQ(all.sub_segments.count(0), 1u);
    }
    opt.ignored_obstacles = {"lift", name};
    const RunRecord ignored = RunObserved(*cell, {n}, motion, opt, &none);
    ASSERT_EQ(ignored.status, RunStatus::kOk) << ignored.message;
    EXPECT_TRUE(none.sub_segments.empty());
    EXPECT_EQ(ignored.max_impulse.value, 0.0);
    // Ignoring another name changes nothing.
    opt.ignored_obstacles = {"lift", "no_such_obstacle"};
    const RunRecord same = RunObserved(*cell, {n}, motion, opt, &other);
    ExpectSameRecord(same, touching, name);
    EXPECT_EQ(other.sub_segments, all.sub_segments);
  }
}

// Running extremes as RunCable records them (first occurrence of the largest impulse and stretch
// and of the smallest curvature radius), rebuilt from the per-step metrics up to time t_end.
struct Running {
  struct Sample {
    double t;
    CableMetrics m;
  };
  std::vector<Sample> samples;
  RunRecord Until(double t_end) const {
    RunRecord r;
    r.min_curvature.value = INFINITY;
    for (const Sample& s : samples) {
      if (s.t > t_end) break;
      if (s.m.max_impulse > r.max_impulse.value || r.max_impulse.time < 0)
        r.max_impulse = {s.m.max_impulse, s.t, s.m.max_impulse_sub_segment};
      if (s.m.max_stretch > r.max_stretch.value || r.max_stretch.time < 0)
        r.max_stretch = {s.m.max_stretch, s.t, s.m.max_stretch_joint};
      if (s.m.min_curvature_radius < r.min_curvature.value || r.min_curvature.time < 0)
        r.min_curvature = {s.m.min_curvature_radius, s.t, s.m.min_curvature_joint};
    }
    return r;
  }
};

TEST(CableRun, StoppingAtTheFirstViolationGivesTheRunThroughExtremesAtThatStep) {
  // The bump rises 60 mm under the cable's middle over 0.3 s: it lifts the cable (impulses) and
  // stretches it; guide B moves 10 mm in meanwhile, deepening the sag (a smaller curvature
  // radius). For each condition a limit halfway between its
  // value at the first step and its extreme over the whole run: the stopped run must end at the
  // first step that crosses it, holding exactly the run-through's extremes up to that step, and
  // fail the same conditions as the run-through did up to there (a subset of its final ones).
  const Cell cell(true);
  const Motion motion = CellMotion(301, -0.01, 0.06);
  const std::vector<int> subs{36};
  Running run;
  const StepObserver observe = [&](double t, const Cable&, const ChainState&, const StepResult&,
                                   const CableMetrics& m) {
    run.samples.push_back({t, m});
  };
  const RunRecord through = RunCable(*cell.robot, cell.world, CableProperties{}, Guides(), subs, motion, Options(),
                                     observe);
  ASSERT_EQ(through.status, RunStatus::kOk) << through.message;
  ASSERT_FALSE(through.stopped_early);
  ASSERT_EQ(run.samples.size(), motion.q.size());
  // The rebuilt extremes are the recorded ones.
  const RunRecord rebuilt = run.Until(INFINITY);
  ExpectSameExtreme(rebuilt.max_impulse, through.max_impulse, "rebuilt max_impulse");
  ExpectSameExtreme(rebuilt.max_stretch, through.max_stretch, "rebuilt max_stretch");
  ExpectSameExtreme(rebuilt.min_curvature, through.min_curvature, "rebuilt min_curvature");
  const CableMetrics& first = run.samples[1].m;
  for (const char* which : {"impulse", "stretch", "curvature"}) {
    SCOPED_TRACE(which);
    RunOptions opt = Options();
    Thresholds th{INFINITY, INFINITY, -1.0};
    const std::string w = which;
    if (w == "impulse") {
      ASSERT_GT(through.max_impulse.value, first.max_impulse);
      opt.stop_impulse = th.impulse = 0.5 * (first.max_impulse + through.max_impulse.value);
    } else if (w == "stretch") {
      ASSERT_GT(through.max_stretch.value, first.max_stretch);
      opt.stop_stretch = th.stretch = 0.5 * (first.max_stretch + through.max_stretch.value);
    } else {
      ASSERT_LT(through.min_curvature.value, first.min_curvature_radius);
      opt.stop_curvature = th.curvature = 0.5 * (first.min_curvature_radius + through.min_curvature.value);
    }
    // The first step that crosses the limit, from the run-through's metrics.
    double t_stop = -1;
    for (const auto& s : run.samples)
      if (s.m.max_impulse > opt.stop_impulse || s.m.max_stretch >= opt.stop_stretch ||
          s.m.min_curvature_radius < opt.stop_curvature) {
        t_stop = s.t;
        break;
      }
    ASSERT_GT(t_stop, 0.0);
    ASSERT_LT(t_stop, motion.duration());
    const RunRecord stopped = RunCable(*cell.robot, cell.world, CableProperties{}, Guides(), subs, motion, opt);
    EXPECT_TRUE(stopped.stopped_early);
    EXPECT_EQ(stopped.steps, std::lround(t_stop / motion.dt));
    RunRecord expected = run.Until(t_stop);
    expected.steps = stopped.steps;
    expected.stopped_early = true;
    expected.settle_iterations = through.settle_iterations;
    expected.settle_residual = through.settle_residual;
    ExpectSameRecord(stopped, expected, w);
    std::string v_stopped, v_until, v_through;
    EXPECT_FALSE(MeetsConditions(stopped, th, &v_stopped));
    EXPECT_FALSE(MeetsConditions(expected, th, &v_until));
    EXPECT_FALSE(MeetsConditions(through, th, &v_through));
    EXPECT_EQ(v_stopped, v_until);
    EXPECT_NE(v_stopped.find(w), std::string::npos) << v_stopped;
    EXPECT_NE(v_through.find(w), std::string::npos) << v_through;
  }
  // A limit never crossed: the same record as running through.
  RunOptions loose = Options();
  loose.stop_curvature = 0.5 * through.min_curvature.value;
  ExpectSameRecord(RunCable(*cell.robot, cell.world, CableProperties{}, Guides(), subs, motion, loose), through,
                   "never crossed");
}

TEST(CableRun, SharedLinkPosesGiveTheRecordOfPerStepKinematics) {
  const Cell cell(true);
  const Motion motion = CellMotion(201, -0.03, 0.06);
  const auto poses = LinkPosesOverMotion(*cell.robot, motion);
  ASSERT_EQ(poses.size(), motion.q.size());
  EXPECT_DOUBLE_EQ(poses.back()[1].p.x(), -0.03);
  std::vector<double> shared_p, own_p;
  auto keep = [](std::vector<double>* out) {
    return [out](double, const Cable&, const ChainState& s, const StepResult& step, const CableMetrics&) {
      for (const Vec3& p : s.p) out->insert(out->end(), p.data(), p.data() + 3);
      out->insert(out->end(), step.impulse.begin(), step.impulse.end());
    };
  };
  const RunRecord own = RunCable(*cell.robot, cell.world, CableProperties{}, Guides(), {36}, motion, Options(),
                                 keep(&own_p));
  const RunRecord shared = RunCable(*cell.robot, cell.world, CableProperties{}, Guides(), {36}, motion, Options(),
                                    keep(&shared_p), &poses);
  ASSERT_EQ(own.status, RunStatus::kOk) << own.message;
  EXPECT_GT(own.max_impulse.value, 0.0);
  ExpectSameRecord(shared, own, "shared poses");
  ASSERT_EQ(shared_p.size(), own_p.size());
  EXPECT_EQ(0, std::memcmp(shared_p.data(), own_p.data(), sizeof(double) * own_p.size()));
  // Poses for another number of samples are refused.
  std::vector<std::vector<Pose>> short_poses(poses.begin(), poses.end() - 1);
  EXPECT_THROW(RunCable(*cell.robot, cell.world, CableProperties{}, Guides(), {36}, motion, Options(), nullptr,
                        &short_poses),
               std::invalid_argument);
}

// RunCables: several cables of one build stepped together give, job by job, RunCable's record.
// The jobs differ in their guides (B moved along and above the bench, turned), so their lanes
// meet the bump at different times; one is too short, one has a guide on no link. With a stop
// limit the lanes leave the batch at different steps; the six jobs that get past their start
// states make a batch of four and one of two. Each record must be RunCable's, bit for bit.
TEST(CableRun, RunCablesGivesEachJobTheRecordItsRunAloneGives) {
  const Cell cell(true);
  const Motion motion = CellMotion(301, -0.01, 0.06);
  const auto poses = LinkPosesOverMotion(*cell.robot, motion);
  const std::vector<int> subs{36};
  std::vector<CableJob> jobs;
  for (int v = 0; v < 8; ++v) {
    std::vector<GuideFrame> g = Guides();
    g[1].X_LG.p += Vec3(-0.004 * v, 0.0, 0.001 * (v % 3));
    g[1].X_LG.q = Quat(Eigen::AngleAxisd(0.05 * v, Vec3::UnitY()));
    jobs.push_back({g, nullptr});
  }
  jobs[2].guides[1].X_LG.p.x() = 0.3;  // too short: 180 mm of cable, 300 mm apart
  jobs[4].guides[0].link = 7;          // no such link
  auto alone = [&](const CableJob& job, const RunOptions& o, StartState* start, const std::vector<int>& s = {36}) {
    try {
      return RunCable(*cell.robot, cell.world, CableProperties{}, job.guides, s, motion, o, nullptr, &poses, start);
    } catch (const std::exception& e) {
      RunRecord r;
      r.status = RunStatus::kFailed;
      r.message = e.what();
      return r;
    }
  };
  RunOptions through = Options();
  RunOptions stopping = Options();
  const RunRecord first = alone(jobs[0], through, nullptr);
  ASSERT_EQ(first.status, RunStatus::kOk) << first.message;
  ASSERT_GT(first.max_impulse.value, 0.0);
  stopping.stop_impulse = 0.5 * first.max_impulse.value;
  for (const RunOptions* o : {&through, &stopping}) {
    const std::vector<RunRecord> together = RunCables(*cell.robot, cell.world, CableProperties{}, jobs, subs, motion,
                                                      *o, &poses);
    ASSERT_EQ(together.size(), jobs.size());
    std::set<int64_t> stopped_at;
    int stepped = 0;
    for (size_t j = 0; j < jobs.size(); ++j) {
      const RunRecord expected = alone(jobs[j], *o, nullptr);
      ExpectSameRecord(together[j], expected, "job " + std::to_string(j));
      if (expected.status == RunStatus::kOk && expected.stopped_early) stopped_at.insert(expected.steps);
      stepped += expected.steps > 0;
    }
    EXPECT_EQ(stepped, 6);  // a group of four lanes and one of two
    EXPECT_EQ(together[2].status, RunStatus::kTooShort);
    EXPECT_EQ(together[4].status, RunStatus::kFailed);
    EXPECT_NE(together[4].message.find("has no link"), std::string::npos) << together[4].message;
    // The stop limit ends lanes at different steps (else the test would not try it).
    if (o == &stopping) {
      EXPECT_GE(stopped_at.size(), 3u);
    }
  }
  // Start states kept by the jobs, then reused: the same records again.
  std::vector<StartState> starts(jobs.size());
  for (size_t j = 0; j < jobs.size(); ++j) jobs[j].start = &starts[j];
  const auto filled = RunCables(*cell.robot, cell.world, CableProperties{}, jobs, subs, motion, stopping, &poses);
  const auto reused = RunCables(*cell.robot, cell.world, CableProperties{}, jobs, subs, motion, stopping, &poses);
  EXPECT_TRUE(starts[0].valid);
  for (size_t j = 0; j < jobs.size(); ++j) {
    const RunRecord expected = alone(jobs[j], stopping, nullptr);
    ExpectSameRecord(filled[j], expected, "filled " + std::to_string(j));
    ExpectSameRecord(reused[j], expected, "reused " + std::to_string(j));
  }
  // Inputs every job shares and RunCable refuses fail every job with RunCable's reason.
  const auto bad = RunCables(*cell.robot, cell.world, CableProperties{}, jobs, {36, 10}, motion, through, &poses);
  for (size_t j = 0; j < jobs.size(); ++j) {
    EXPECT_EQ(bad[j].status, RunStatus::kFailed);
    EXPECT_EQ(bad[j].message, alone(jobs[j], through, nullptr, {36, 10}).message);
    EXPECT_NE(bad[j].message.find("guides for 2 segments"), std::string::npos) << bad[j].message;
  }
}

// RunCableFeed: more jobs than run at once (kCablesAtOnce), given in two waves (the feed has none
// for a while, as the optimizer's queue may), so that later jobs start while earlier ones are
// part-way through the motion and share batches with lanes at other motion steps; once with a
// stop limit (lanes leave at different steps), once with start states that each need the damped
// dynamics (later jobs settle while earlier ones step their motions). Each record, handed over as
// soon as it is decided, must be RunCable's bit for bit; no more than kCablesAtOnce jobs run at
// once; the watch names every job whose motion is stepped, and only jobs given and not done.
TEST(CableRun, FedJobsJoinTheRunningOnesAndGetTheirRecordsAlone) {
  const Cell cell(true);
  const Motion motion = CellMotion(301, -0.01, 0.06);
  const auto poses = LinkPosesOverMotion(*cell.robot, motion);
  const std::vector<int> subs{36};
  const size_t n = kCablesAtOnce + 10;
  std::vector<CableJob> jobs;
  for (size_t v = 0; v < n; ++v) {
    std::vector<GuideFrame> g = Guides();
    g[1].X_LG.p += Vec3(-0.0015 * v, 0.0, 0.0005 * (v % 4));
    g[1].X_LG.q = Quat(Eigen::AngleAxisd(0.02 * v, Vec3::UnitY()));
    jobs.push_back({g, nullptr});
  }
  jobs[3].guides[1].X_LG.p.x() = 0.3;  // too short: decided at t = 0
  RunOptions stopping = Options();
  const RunRecord first = RunCable(*cell.robot, cell.world, CableProperties{}, jobs[0].guides, subs, motion, stopping,
                                   nullptr, &poses);
  ASSERT_EQ(first.status, RunStatus::kOk) << first.message;
  stopping.stop_impulse = 0.5 * first.max_impulse.value;  // lanes leave at different steps
  RunOptions settling = Options();
  settling.equilibrium.max_iterations = 3;  // no static solve converges: damped dynamics
  settling.settle_time = 6.0;
  for (const RunOptions* o : {&stopping, &settling}) {
    const std::string which = o == &stopping ? "stopping: " : "settling: ";
    std::vector<RunRecord> got(n);
    std::vector<int> done_at(n, -1);  // the order of the records
    std::vector<char> in_motion_watch(n, 0);
    int done = 0;
    size_t given = 0, running_at_second_wave = 0, most_running = 0;
    const size_t first_wave = kCablesAtOnce;
    CableJobFeed feed;
    feed.next = [&](CableJob& job) {
      EXPECT_LT(given - done, kCablesAtOnce) << which << "asked for a job with every lane taken";
      // The second wave once three records are decided.
      if (given == n || (given == first_wave && done < 3)) return false;
      if (given == first_wave)
        for (size_t j = 0; j < first_wave; ++j) running_at_second_wave += done_at[j] < 0;
      job = jobs[given++];
      most_running = std::max(most_running, given - done);
      return true;
    };
    feed.done = [&](size_t j, RunRecord r) {
      ASSERT_LT(j, given);
      ASSERT_LT(done_at[j], 0) << which << "job " << j << " done twice";
      got[j] = std::move(r);
      done_at[j] = done++;
    };
    const RunWatch watch = [&](RunPhase phase, std::span<const size_t> named) {
      for (size_t j : named) {
        EXPECT_LT(j, given) << which;
        EXPECT_LT(done_at[j], 0) << which << "job " << j << " named after its record";
        if (phase == RunPhase::kMotion) in_motion_watch[j] = 1;
      }
    };
    RunCableFeed(*cell.robot, cell.world, CableProperties{}, feed, subs, motion, *o, &poses, watch);
    ASSERT_EQ(given, n) << which;
    ASSERT_EQ(done, static_cast<int>(n)) << which;
    std::set<int64_t> stopped_at;
    for (size_t j = 0; j < n; ++j) {
      const RunRecord alone = RunCable(*cell.robot, cell.world, CableProperties{}, jobs[j].guides, subs, motion, *o,
                                       nullptr, &poses);
      ExpectSameRecord(got[j], alone, which + "job " + std::to_string(j));
      if (alone.stopped_early && alone.status == RunStatus::kOk) stopped_at.insert(alone.steps);
      if (alone.steps > 0) {
        EXPECT_TRUE(in_motion_watch[j]) << which << "job " << j << " stepped unnamed";
      }
      if (o == &settling && j != 3) {
        EXPECT_GT(alone.settle_iterations, 120) << which << "job " << j;
      }
    }
    EXPECT_EQ(got[3].status, RunStatus::kTooShort) << which;
    EXPECT_EQ(most_running, kCablesAtOnce) << which;
    // The second wave started beside jobs of the first still running.
    EXPECT_GE(running_at_second_wave, 2u) << which;
    if (o == &stopping) {
      EXPECT_EQ(done_at[3], 0);          // handed over at once, before any stepped job's
      EXPECT_GE(stopped_at.size(), 4u);  // the lanes left at different steps
    }
  }
}

// RunCables settles the start states that need damped dynamics together (StepBatch), each as
// RunCable settles it alone. A static solve of three implicit steps converges for none of them,
// so each takes the dynamics for a tenth of settle_s (6 s here), the static solve again, then the
// dynamics until calm: the jobs' guides differ, so they calm at different steps and leave the
// batch one by one (the last alone). Each record, settling's figures included, must be RunCable's bit for bit,
// and so must the start states the jobs keep.
TEST(CableRun, RunCablesSettlesStartStatesTogetherAsAlone) {
  const Cell cell(true);
  const Motion motion = CellMotion(61, -0.01, 0.06);
  const auto poses = LinkPosesOverMotion(*cell.robot, motion);
  const std::vector<int> subs{36};
  RunOptions o = Options();
  o.equilibrium.max_iterations = 3;
  o.settle_time = 6.0;
  std::vector<CableJob> jobs;
  for (int v = 0; v < 6; ++v) {
    std::vector<GuideFrame> g = Guides();
    g[1].X_LG.p += Vec3(-0.006 * v, 0.0, 0.002 * (v % 3));
    g[1].X_LG.q = Quat(Eigen::AngleAxisd(0.08 * v, Vec3::UnitY()));
    jobs.push_back({g, nullptr});
  }
  std::vector<StartState> starts(jobs.size()), alone_starts(jobs.size());
  for (size_t j = 0; j < jobs.size(); ++j) jobs[j].start = &starts[j];
  const std::vector<RunRecord> together = RunCables(*cell.robot, cell.world, CableProperties{}, jobs, subs, motion, o,
                                                    &poses);
  std::set<int> settle_iterations;
  for (size_t j = 0; j < jobs.size(); ++j) {
    const RunRecord alone = RunCable(*cell.robot, cell.world, CableProperties{}, jobs[j].guides, subs, motion, o,
                                     nullptr, &poses, &alone_starts[j]);
    ExpectSameRecord(together[j], alone, "job " + std::to_string(j));
    // Each went through the dynamics (a tenth of settle_s is 120 steps of 5 ms).
    EXPECT_GT(alone.settle_iterations, 120) << "job " << j;
    settle_iterations.insert(alone.settle_iterations);
    ASSERT_TRUE(starts[j].valid && alone_starts[j].valid) << "job " << j;
    EXPECT_EQ(starts[j].settled, alone_starts[j].settled) << "job " << j;
    ASSERT_EQ(starts[j].poses.size(), alone_starts[j].poses.size());
    for (size_t i = 0; i < starts[j].poses.size(); ++i) {
      EXPECT_EQ(std::memcmp(starts[j].poses[i].p.data(), alone_starts[j].poses[i].p.data(), sizeof(Vec3)), 0)
          << "job " << j << ", body " << i;
      EXPECT_EQ(std::memcmp(starts[j].poses[i].q.coeffs().data(), alone_starts[j].poses[i].q.coeffs().data(),
                            4 * sizeof(double)),
                0)
          << "job " << j << ", body " << i;
    }
  }
  // The jobs left the batch at different steps.
  EXPECT_GE(settle_iterations.size(), 3u);
}
}  // namespace
}  // namespace cablepath
