// view/gltf.cpp, view/recording.cpp, view/choice.cpp: the .glb read back with tinygltf against an
// independent run of the same cable.
#include "view/gltf.h"

#include <gtest/gtest.h>
#include <tiny_gltf.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <memory>
#include <random>

#include "view/choice.h"
#include "view/page.h"
#include "view/recording.h"

namespace cablepath {
namespace {

const std::string kScenario = std::string(CABLEPATH_SOURCE_DIR) + "/data/scenarios/viper850-pick-place.yaml";
const std::string kMini = std::string(CABLEPATH_SOURCE_DIR) + "/tests/data/mini-scenario.yaml";

// The cut-down scenario's PV C4:3 (a member of D2: it runs the whole motion).
struct Fixture {
  Scenario sc = LoadScenario(kMini);
  const MotionSpec& spec = sc.motions.front();
  Motion motion = sc.BuildMotion(spec);
  CableChoice choice = PvChoice(sc, "C4:3");
};

Fixture& Shared() {
  static Fixture f;
  return f;
}

const Recording& SharedRecording() {
  static const Recording r = RecordCable(Shared().sc, Shared().motion, Shared().choice);
  return r;
}

const std::vector<unsigned char>& SharedGlb() {
  static const std::vector<unsigned char> g = BuildGlb(Shared().sc, Shared().spec, Shared().motion, SharedRecording());
  return g;
}

tinygltf::Model Load(const std::vector<unsigned char>& glb) {
  tinygltf::Model model;
  tinygltf::TinyGLTF loader;
  std::string err, warn;
  const bool ok = loader.LoadBinaryFromMemory(&model, &err, &warn, glb.data(), static_cast<unsigned>(glb.size()));
  EXPECT_TRUE(ok) << err;
  EXPECT_TRUE(warn.empty()) << warn;
  return model;
}

// Element `i` of a float accessor with `n` components.
std::vector<float> Read(const tinygltf::Model& m, int accessor, size_t i, int n) {
  const tinygltf::Accessor& a = m.accessors[accessor];
  const tinygltf::BufferView& v = m.bufferViews[a.bufferView];
  const unsigned char* p = m.buffers[v.buffer].data.data() + v.byteOffset + a.byteOffset + i * n * sizeof(float);
  std::vector<float> out(n);
  std::memcpy(out.data(), p, n * sizeof(float));
  return out;
}

TEST(Gltf, NodesMeshesAndAnimationRange) {
  const Fixture& f = Shared();
  const Recording& rec = SharedRecording();
  ASSERT_EQ(rec.record.status, RunStatus::kOk) << rec.record.message;
  ASSERT_GT(rec.samples.size(), 25u);  // 0.57 s at 50 Hz and the extremes
  const tinygltf::Model m = Load(SharedGlb());

  int links = 0, geometries = 0, fixtures = 0, guides = 0, subs = 0, markers = 0;
  for (const tinygltf::Node& n : m.nodes) {
    const std::string& s = n.name;
    if (s.rfind("link:", 0) == 0) (s.find('#') == std::string::npos ? links : geometries)++;
    if (s.rfind("fixture:", 0) == 0) ++fixtures;
    if (s.rfind("guide:", 0) == 0) ++guides;
    if (s.rfind("cable:", 0) == 0) ++subs;
    if (s.rfind("marker:", 0) == 0) ++markers;
  }
  int robot_geometries = 0;
  for (const RobotLink& l : f.sc.robot->links) robot_geometries += static_cast<int>(l.collisions.size());
  EXPECT_EQ(links, static_cast<int>(f.sc.robot->links.size()));
  EXPECT_EQ(geometries, robot_geometries);
  EXPECT_EQ(fixtures, static_cast<int>(f.sc.fixtures.size()));
  EXPECT_EQ(guides, static_cast<int>(f.choice.guides.size()));
  EXPECT_EQ(subs, f.choice.sub_segments[0]);
  EXPECT_EQ(markers, rec.record.max_impulse.value > 0 ? 3 : 2);
  // root + cable root + the above.
  EXPECT_EQ(m.nodes.size(), static_cast<size_t>(2 + links + geometries + fixtures + guides + subs + markers));
  // One mesh per geometry and fixture, one guide mesh, four cable colours, one per marker.
  EXPECT_EQ(m.meshes.size(), static_cast<size_t>(geometries + fixtures + 1 + 4 + markers));

  // The animation spans the motion: inputs from 0 to its duration.
  ASSERT_EQ(m.animations.size(), 1u);
  double t_min = INFINITY, t_max = -INFINITY;
  for (const tinygltf::AnimationSampler& s : m.animations[0].samplers) {
    t_min = std::min(t_min, m.accessors[s.input].minValues[0]);
    t_max = std::max(t_max, m.accessors[s.input].maxValues[0]);
  }
  EXPECT_EQ(t_min, 0.0);
  EXPECT_NEAR(t_max, f.motion.duration(), 1e-6);
  // The extremes' steps are samples.
  for (const Extreme* e : {&rec.record.max_stretch, &rec.record.min_curvature, &rec.record.max_impulse}) {
    bool found = false;
    for (const CableSample& s : rec.samples) found |= std::abs(s.time - e->time) < 1e-9;
    EXPECT_TRUE(found) << e->time;
  }
}

TEST(Gltf, CablePositionsEqualAnIndependentRun) {
  const Fixture& f = Shared();
  const tinygltf::Model m = Load(SharedGlb());
  // The sub-segment 17 of C4 at t = 0.3 s, from the file's translation channel.
  std::map<std::string, int> node_of;
  for (size_t i = 0; i < m.nodes.size(); ++i) node_of[m.nodes[i].name] = static_cast<int>(i);
  ASSERT_TRUE(node_of.count("cable:C4:17"));
  const int node = node_of["cable:C4:17"];
  const double t_probe = 0.3;
  std::vector<float> from_file;
  for (const tinygltf::AnimationChannel& c : m.animations[0].channels) {
    if (c.target_node != node || c.target_path != "translation") continue;
    const tinygltf::AnimationSampler& s = m.animations[0].samplers[c.sampler];
    for (size_t i = 0; i < m.accessors[s.input].count; ++i)
      if (std::abs(Read(m, s.input, i, 1)[0] - t_probe) < 1e-6) from_file = Read(m, s.output, i, 3);
  }
  ASSERT_EQ(from_file.size(), 3u) << "no key at t = " << t_probe;

  // The same cable run again, its state read by an observer at that step.
  std::vector<GuideFrame> guides;
  for (size_t g = 0; g < f.choice.guides.size(); ++g) {
    const GuideSpec& spec = f.sc.guides[f.choice.guides[g]];
    guides.push_back({spec.name, spec.link_index, spec.candidates[f.choice.configs[g]].ToPose()});
  }
  const auto world = std::make_shared<const CollisionWorld>(f.sc.robot.get(), f.sc.fixtures);
  RunOptions run = f.sc.run;
  Vec3 p_run = Vec3::Constant(NAN);
  const int k = 17;  // of the segment C4 alone
  RunCable(*f.sc.robot, world, f.sc.cable, guides, f.choice.sub_segments, f.motion, run,
           [&](double t, const Cable& cable, const ChainState& s, const StepResult&, const CableMetrics&) {
             if (std::abs(t - t_probe) < 0.5 * f.motion.dt) p_run = s.p[cable.BodyOf(k)];
           });
  ASSERT_TRUE(p_run.allFinite());
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(from_file[i], p_run[i], 1e-6) << "axis " << i;
}

TEST(Gltf, SameInputSameBytes) {
  const Fixture& f = Shared();
  const Recording again = RecordCable(f.sc, f.motion, f.choice);
  EXPECT_EQ(BuildGlb(f.sc, f.spec, f.motion, again), SharedGlb());
}

TEST(Recording, ARateAboveTheStepRateSamplesEveryStepOnce) {
  // --rate-hz 1e9 once counted its sample grid up to rate x duration (minutes, gigabytes).
  const Fixture& f = Shared();
  RecordOptions o;
  o.sample_rate = 1e9;
  const Recording r = RecordCable(f.sc, f.motion, f.choice, o);
  EXPECT_EQ(r.sample_rate, 1.0 / f.motion.dt);
  ASSERT_EQ(r.samples.size(), f.motion.q.size());  // the whole motion (a member of D2), each step once
  for (size_t k = 0; k < r.samples.size(); ++k) ASSERT_EQ(r.samples[k].step, static_cast<long long>(k));
}

// A study's views made on several threads: each job's bytes are those it gives alone, in the
// jobs' order, and a job that throws fails alone.
TEST(Gltf, ViewsOnThreadsAreEachViewAlone) {
  const Fixture& f = Shared();
  CableChoice bad = f.choice;
  bad.configs[0] = 999;  // no such candidate
  CableChoice other = PvChoice(f.sc, "C4:0");
  const std::vector<ViewJob> jobs = {{&f.spec, &f.motion, f.choice},
                                     {&f.spec, &f.motion, bad},
                                     {&f.spec, &f.motion, other},
                                     {&f.spec, &f.motion, f.choice}};
  const std::vector<unsigned char> other_alone = BuildGlb(f.sc, f.spec, f.motion, RecordCable(f.sc, f.motion, other));
  ASSERT_NE(other_alone, SharedGlb());
  for (int threads : {1, 3}) {
    const std::vector<ViewGlb> got = BuildViewGlbs(f.sc, jobs, threads);
    ASSERT_EQ(got.size(), jobs.size());
    EXPECT_EQ(got[0].bytes, SharedGlb()) << threads << " threads";
    EXPECT_EQ(got[2].bytes, other_alone) << threads << " threads";
    EXPECT_EQ(got[3].bytes, SharedGlb()) << threads << " threads";
    for (int i : {0, 2, 3}) EXPECT_FALSE(got[i].error) << "job " << i;
    ASSERT_TRUE(got[1].error);
    EXPECT_TRUE(got[1].bytes.empty());
    try {
      std::rethrow_exception(got[1].error);
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("has no candidate 999"), std::string::npos) << e.what();
    }
  }
}

// The report's embedding of the .glb files: RFC 4648's test vectors (Sec. 10), and random bytes of
// every length mod 3 decoded back by a decoder written here.
TEST(Page, Base64IsRfc4648) {
  auto enc = [](const std::string& t) { return Base64(std::vector<unsigned char>(t.begin(), t.end())); };
  EXPECT_EQ(enc(""), "");
  EXPECT_EQ(enc("f"), "Zg==");
  EXPECT_EQ(enc("fo"), "Zm8=");
  EXPECT_EQ(enc("foo"), "Zm9v");
  EXPECT_EQ(enc("foob"), "Zm9vYg==");
  EXPECT_EQ(enc("fooba"), "Zm9vYmE=");
  EXPECT_EQ(enc("foobar"), "Zm9vYmFy");
  EXPECT_EQ(Base64({0xfb, 0xef, 0xff}), "++//");  // the alphabet's last two (62, 63)
  EXPECT_EQ(Base64({0xfb, 0xf0}), "+/A=");
  auto decode = [](const std::string& b64) {
    std::vector<unsigned char> out;
    unsigned acc = 0;
    int bits = 0;
    for (char c : b64) {
      if (c == '=') break;
      const int v = c >= 'A' && c <= 'Z'   ? c - 'A'
                    : c >= 'a' && c <= 'z' ? c - 'a' + 26
                    : c >= '0' && c <= '9' ? c - '0' + 52
                    : c == '+'             ? 62
                    : c == '/'             ? 63
                                           : -1;
      if (v < 0) {
        ADD_FAILURE() << "not in RFC 4648's alphabet: '" << c << "'";
        break;
      }
      acc = (acc << 6) | static_cast<unsigned>(v);
      bits += 6;
      if (bits >= 8) {
        bits -= 8;
        out.push_back(static_cast<unsigned char>((acc >> bits) & 0xff));
      }
    }
    return out;
  };
  std::mt19937 gen(7);
  for (size_t n = 0; n < 300; ++n) {
    std::vector<unsigned char> bytes(n);
    for (unsigned char& b : bytes) b = static_cast<unsigned char>(gen());
    const std::string b64 = Base64(bytes);
    ASSERT_EQ(b64.size(), (n + 2) / 3 * 4) << n;
    EXPECT_EQ(decode(b64), bytes) << n;
  }
}

// The root node turns the scenario's up (against gravity) to glTF's +Y, whatever the gravity.
TEST(Gltf, RootTurnsTheScenariosUpToGltfY) {
  const Vec3 y = Vec3::UnitY();
  for (const Vec3& g : {Vec3(0, 0, -9.8), Vec3(0, -9.8, 0), Vec3(0, 0, 9.8), Vec3(0, 9.81, 0), Vec3(-9.8, 0, 0),
                        Vec3(3, -4, -5), Vec3(1e-3, -9.8, 2e-3)}) {
    const Vec3 up = SceneUp(g);
    EXPECT_LT((up + g.normalized()).norm(), 1e-15) << g.transpose();
    EXPECT_LT((RootRotation(up) * up - y).norm(), 1e-12) << g.transpose();
  }
  EXPECT_EQ(SceneUp(Vec3::Zero()), Vec3::UnitZ());
  EXPECT_EQ(SceneUp(Vec3(0, NAN, 0)), Vec3::UnitZ());

  const Fixture& f = Shared();
  for (const Vec3& g : {Vec3(0, 0, -9.8), Vec3(0, -9.8, 0), Vec3(3, -4, -5)}) {
    Scenario sc = f.sc;
    sc.run.gravity = g;
    const tinygltf::Model m = Load(BuildGlb(sc, f.spec, f.motion, SharedRecording()));
    const tinygltf::Node* cell = nullptr;
    for (const tinygltf::Node& n : m.nodes)
      if (n.name == "cell") cell = &n;
    ASSERT_NE(cell, nullptr);
    // The node's rotation (none: identity), applied to the robot-frame up, is +Y.
    Quat q = Quat::Identity();
    if (!cell->rotation.empty()) {
      ASSERT_EQ(cell->rotation.size(), 4u);
      q = Quat(cell->rotation[3], cell->rotation[0], cell->rotation[1], cell->rotation[2]);
    }
    const Vec3 up = -g.normalized();
    EXPECT_LT((q * up - y).norm(), 1e-12) << g.transpose();
    if (g == Vec3(0, -9.8, 0)) {
      EXPECT_TRUE(cell->rotation.empty());
    }
    if (g == Vec3(0, 0, -9.8)) {
      EXPECT_EQ(cell->rotation, (std::vector<double>{-std::sqrt(0.5), 0, 0, std::sqrt(0.5)}));
    }
    // The scene's extras name that up in the robot's world frame.
    ASSERT_FALSE(m.scenes.empty());
    const tinygltf::Value& u = m.scenes[0].extras.Get("cablepath").Get("up");
    ASSERT_TRUE(u.IsArray());
    ASSERT_EQ(u.ArrayLen(), 3u);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(u.Get(i).GetNumberAsDouble(), up[i], 1e-9) << g.transpose();
  }
}

TEST(Gltf, PosesOfThePickAndPlace) {
  struct {
    Scenario sc = LoadScenario(kScenario);
    const MotionSpec& spec = sc.motions[sc.MotionIndex("yaw0")];
    Motion motion = sc.BuildMotion(spec);
  } f;
  const std::vector<MotionPose> poses = MotionPoses(f.spec, f.motion);
  ASSERT_GE(poses.size(), 3u);
  EXPECT_EQ(poses[0].time, 0.0);
  if (poses.size() == f.spec.poses.size()) {
    for (size_t i = 0; i < poses.size(); ++i) EXPECT_EQ(poses[i].name, f.spec.poses[i].name);
  }
  // At each pose the arm has arrived: it moved before (but at the start) and is still after (but at the end).
  const long long last = static_cast<long long>(f.motion.q.size()) - 1;
  for (const MotionPose& p : poses) {
    const long long k = std::llround(p.time / f.motion.dt);
    if (k < last) {
      EXPECT_EQ((f.motion.q[k] - f.motion.q[k + 1]).cwiseAbs().maxCoeff(), 0.0) << p.name;
    }
    if (k > 0) {
      EXPECT_GT((f.motion.q[k] - f.motion.q[k - 1]).cwiseAbs().maxCoeff(), 0.0) << p.name;
    }
  }
}

TEST(Choice, PvIndexAsInPvsCsv) {
  const Scenario sc = LoadScenario(kScenario);
  // C3: S over 11 values, G3 6 candidates, G4 72: index (i * 6 + j) * 72 + k.
  const int na = static_cast<int>(sc.guides[0].candidates.size()),
            nb = static_cast<int>(sc.guides[1].candidates.size());
  const int index = (3 * na + 2) * nb + 5;
  const CableChoice c = PvChoice(sc, "C3:" + std::to_string(index));
  EXPECT_EQ(c.sub_segments, std::vector<int>{sc.segments[0].sub_segments[3]});
  EXPECT_EQ(c.configs, (std::vector<int>{2, 5}));
  EXPECT_EQ(c.guides, (std::vector<int>{0, 1}));
  EXPECT_THROW(PvChoice(sc, "C9:0"), std::invalid_argument);
  EXPECT_THROW(PvChoice(sc, "C3:-1"), std::invalid_argument);
  EXPECT_THROW(PvChoice(sc, "C3:1.5"), std::invalid_argument);
  EXPECT_THROW(PvChoice(sc, "C3"), std::invalid_argument);
  try {
    PvChoice(sc, "C3:" + std::to_string(11 * na * nb));
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("0.." + std::to_string(11 * na * nb - 1)), std::string::npos) << e.what();
  }
}

TEST(Choice, PvsCsvOfAPrunedRunSkipsThePvsItDidNotSimulate) {
  // A pruned run's pvs.csv: its not_simulated rows have empty numbers (once refused as "not a
  // number" by `view --best` where a motion had no d*).
  const Scenario sc = LoadScenario(kScenario);
  const std::string path = ::testing::TempDir() + "choice_pvs.csv";
  {
    std::ofstream out(path);
    out << "motion,segment,index,sub_segments,length_mm,guide_a,config_a,guide_b,config_b,status,violated,"
           "stopped_early,max_impulse_ns,impulse_time_s,impulse_sub_segment,max_stretch_percent,stretch_time_s,"
           "stretch_joint,min_curvature_mm,curvature_time_s,curvature_joint,settle_iterations,settle_residual_n,"
           "in_D1,in_D2,message\n"
        << "yaw0,C3,0,20,100,G3,0,G4,0,not_simulated,none,,,,,,,,,,,,,0,0,\n"
        << "yaw0,C3,75,20,100,G3,1,G4,3,ok,curvature,1,0,0,0,99.99992307,0,7,28.29797108,0.5,21,15,1e-10,0,0,\n";
  }
  const auto pvs = ReadPvsCsv(sc, path, "yaw0", 2.49);
  // A PV index beyond the scenario's grid (a file of another scenario): refused, not read past it.
  std::ofstream(path, std::ios::app)
      << "yaw0,C3,999999,20,100,G3,1,G4,3,ok,curvature,1,0,0,0,99.9,0,7,28.2,0.5,21,15,1e-10,0,0,\n";
  try {
    ReadPvsCsv(sc, path, "yaw0", 2.49);
    ADD_FAILURE() << "an index past the grid was read";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("C3 index 999999 is not one of the scenario's"), std::string::npos)
        << e.what();
  }
  std::remove(path.c_str());
  ASSERT_EQ(pvs.size(), sc.segments.size());
  ASSERT_EQ(pvs[0].size(), 1u);
  EXPECT_EQ(pvs[0][0].index, 75);
  EXPECT_EQ(pvs[0][0].config_a, 1);
  EXPECT_EQ(pvs[0][0].config_b, 3);
  EXPECT_TRUE(pvs[1].empty());
}

TEST(Choice, ResultOfAnotherGuideGridIsRefused) {
  // result.json names each guide's candidate by index and gives its pose: an index into an edited
  // grid is another pose, refused rather than shown as d*.
  const Scenario sc = LoadScenario(kScenario);
  const std::string path = ::testing::TempDir() + "choice_result.json";
  auto write = [&](double g1_y_mm) {
    nlohmann::json guides = nlohmann::json::array();
    for (size_t g = 0; g < sc.guides.size(); ++g) {
      const int cand = static_cast<int>(sc.guides[g].candidates.size()) - 1;
      const GuideConfig& gc = sc.guides[g].candidates[cand];
      const double deg = 180.0 / M_PI;
      nlohmann::json xyz = {gc.xyz[0] * 1e3, gc.xyz[1] * 1e3, gc.xyz[2] * 1e3};
      if (g == 1) xyz[1] = g1_y_mm;
      guides.push_back({{"name", sc.guides[g].name},
                        {"candidate", cand},
                        {"xyz_mm", xyz},
                        {"rpy_deg", {gc.rpy[0] * deg, gc.rpy[1] * deg, gc.rpy[2] * deg}}});
    }
    nlohmann::json segs = nlohmann::json::array();
    for (const SegmentSpec& seg : sc.segments) segs.push_back({{"sub_segments", seg.sub_segments.front()}});
    const nlohmann::json j = {{"motions", {{{"name", "yaw0"}, {"best", {{"segments", segs}, {"guides", guides}}}}}}};
    std::ofstream(path) << j.dump();
  };
  const GuideConfig& last = sc.guides[1].candidates.back();
  write(last.xyz[1] * 1e3);
  const CableChoice c = ChoiceFromResult(sc, path, "yaw0", 2.49);
  EXPECT_EQ(c.label, "d*");
  EXPECT_EQ(c.configs[1], static_cast<int>(sc.guides[1].candidates.size()) - 1);
  write(last.xyz[1] * 1e3 + 40.0);
  try {
    ChoiceFromResult(sc, path, "yaw0", 2.49);
    ADD_FAILURE() << "a result of another grid was shown";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("best.guides[1] (" + sc.guides[1].name + " candidate"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("written for another scenario"), std::string::npos) << e.what();
  }
  std::remove(path.c_str());
}

TEST(Choice, ClosestJoinsOnASharedGuideConfiguration) {
  // A scenario's two segments; PVs built by hand. Segment 0 is best on (j=0, k=1), but segment 1
  // on k=1 is poor; on k=0 both are decent: the minimax choice is k = 0.
  Scenario sc = LoadScenario(kScenario);
  sc.guides.resize(3);
  for (auto& g : sc.guides) g.candidates.resize(2);
  sc.segments[0].sub_segments = {20, 24};
  sc.segments[1].sub_segments = {40};
  auto pv = [](int index, int s, int a, int b, double survived, int violated) {
    PvSummary p;
    p.index = index;
    p.s_index = s;
    p.config_a = a;
    p.config_b = b;
    p.ok = true;
    p.survived = survived;
    p.violated = violated;
    return p;
  };
  std::vector<std::vector<PvSummary>> pvs(2);
  pvs[0] = {pv(0, 0, 0, 0, 2.0, 1), pv(1, 0, 0, 1, 3.0, 1), pv(5, 1, 0, 0, 2.5, 1)};
  pvs[1] = {pv(0, 0, 0, 0, 2.2, 1), pv(1, 0, 1, 0, 0.5, 2)};
  const CableChoice c = ClosestChoice(sc, pvs);
  EXPECT_EQ(c.label, "closest candidate");
  EXPECT_EQ(c.configs, (std::vector<int>{0, 0, 0}));
  EXPECT_EQ(c.sub_segments, (std::vector<int>{24, 40}));  // segment 0 takes index 5 (2.5 s) on k = 0
  // A PV in D2 outranks any that is not.
  pvs[1][1].in_d1 = pvs[1][1].in_d2 = true;
  const CableChoice d = ClosestChoice(sc, pvs);
  EXPECT_EQ(d.configs, (std::vector<int>{0, 1, 0}));
}

}  // namespace
}  // namespace cablepath
