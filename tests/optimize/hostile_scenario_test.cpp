// Hostile scenarios: each is refused at load with an error naming the file, the key and the value,
// before anything is allocated or run (docs/RELIABILITY.md, "Limits" and "What is checked where").
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "optimize/pipeline.h"
#include "optimize/scenario.h"

namespace cablepath {
namespace {

namespace fs = std::filesystem;
const std::string kMini = std::string(CABLEPATH_SOURCE_DIR) + "/tests/data/mini-scenario.yaml";

std::string ReadFile(const std::string& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The error of loading (and, with `build`, building the first motion of) a variant of the mini
// scenario written next to it.
std::string ErrorOfVariant(const std::string& from, const std::string& to, bool build = false) {
  std::string text = ReadFile(kMini);
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  const std::string path = std::string(CABLEPATH_SOURCE_DIR) + "/tests/data/hostile-" + std::to_string(::getpid()) +
                           ".yaml";
  std::ofstream(path) << text;
  std::string e;
  try {
    const Scenario sc = LoadScenario(path);
    if (build) sc.BuildMotion(sc.motions.front());
  } catch (const std::exception& x) {
    e = x.what();
  }
  fs::remove(path);
  EXPECT_FALSE(e.empty()) << "accepted: " << to;
  return e;
}

#define EXPECT_HAS(text, part) EXPECT_NE((text).find(part), std::string::npos) << (text)

TEST(HostileScenario, KeyGivenTwice) {
  std::string e = ErrorOfVariant("robustness_r: 1", "robustness_r: 1\nrobustness_r: 0");
  EXPECT_HAS(e, "key 'robustness_r': given twice (line ");
  e = ErrorOfVariant("dt_s: 0.002", "dt_s: 0.002\n  dt_s: 0.001");
  EXPECT_HAS(e, "key 'simulation.dt_s': given twice");
}

TEST(HostileScenario, SegmentNamesUnique) {
  const std::string e = ErrorOfVariant("{name: C4,", "{name: C3,");
  EXPECT_HAS(e, "key 'segments[1].name': duplicate segment name 'C3'");
}

TEST(HostileScenario, UnknownNamesUnderSimulate) {
  const std::string sim = "\nsimulate:\n  motion: nod\n  sub_segments: {C3: 36, C4: 64}\n";
  std::string e = ErrorOfVariant("robustness_r: 1", "robustness_r: 1" + sim + "  guides: {G9: {xyz_mm: [0, 0, 0]}}");
  EXPECT_HAS(e, "key 'simulate.guides.G9': unknown key");
  e = ErrorOfVariant("robustness_r: 1",
                     "robustness_r: 1\nsimulate:\n  motion: nod\n  sub_segments: {C3: 36, C4: 64, C5: 2}");
  EXPECT_HAS(e, "key 'simulate.sub_segments.C5': unknown key");
}

TEST(HostileScenario, FixtureMeshOutsideTheSearchRoots) {
  const std::string e = ErrorOfVariant("box_mm: [300, 300, 120]",
                                       "mesh: /usr/share/doc/dart/data/urdf/KR5/meshes/bicep.STL");
  EXPECT_HAS(e, "key 'fixtures[0].mesh'");
  EXPECT_HAS(e, "outside every search root");
}

TEST(HostileScenario, CountsBeyondTheirLimits) {
  std::string e = ErrorOfVariant("settle_s: 6", "settle_s: 1e7");
  EXPECT_HAS(e, "key 'simulation.settle_s': 1e+07 s");
  e = ErrorOfVariant("settle_s: 6", "settle_s: 6\n  substeps: 1e9");
  EXPECT_HAS(e, "key 'simulation.substeps': must be <= 1000, got 1000000000");
  e = ErrorOfVariant("{min: 32, max: 40, step: 4}", "{min: 32, max: 1000000, step: 4}");
  EXPECT_HAS(e, "key 'segments[0].sub_segments.max': must be <= 10000");
  // 10^12 guide configurations: refused before the grid is built (no std::bad_alloc).
  std::string many = "[0";
  for (int i = 1; i < 10000; ++i) many += ", " + std::to_string(i);
  many += "]";
  e = ErrorOfVariant("candidates: {y_mm: [0, 40], z_mm: [20]}",
                     "candidates: {x_mm: " + many + ", y_mm: " + many + ", z_mm: " + many + "}");
  EXPECT_HAS(e, "key 'guides[0].candidates': 1000000000000 configurations, more than the limit 100000");
  // A dwell of 1e7 s, or velocity limits of 1e-300, or a step of 1e-9 s: too many samples, named.
  e = ErrorOfVariant("- {joints_deg: [10, -85, 175, 0, 115, 190]}",
                     "- {joints_deg: [10, -85, 175, 0, 115, 190], dwell_s: 1e7}", true);
  EXPECT_HAS(e, "motion 'nod': 1e+07 s");
  EXPECT_HAS(e, "more than the limit 1000000");
  e = ErrorOfVariant("max_velocity_deg_s: [328,", "max_velocity_deg_s: [1e-300,", true);
  EXPECT_HAS(e, "more than the limit 1000000");
  e = ErrorOfVariant("dt_s: 0.002", "dt_s: 1e-9", true);
  EXPECT_HAS(e, "at the step dt_s = 1e-09 s");
}

TEST(HostileScenario, StiffnessThatMakesTheModelNonFinite) {
  std::string e = ErrorOfVariant("robustness_r: 1", "robustness_r: 1\ncable: {stiffness_xyz_n_per_m: 1e308}");
  EXPECT_HAS(e, "key 'cable.stiffness_xyz_n_per_m': 1e+308");
  e = ErrorOfVariant("robustness_r: 1", "robustness_r: 1\ncable: {mass_per_m_kg: 1e-300}");
  EXPECT_HAS(e, "key 'cable.stiffness_xyz_n_per_m'");
  e = ErrorOfVariant("robustness_r: 1", "robustness_r: 1\ncable: {damping_rot_nms_per_rad: 1e300}");
  EXPECT_HAS(e, "key 'cable.damping_rot_nms_per_rad'");
}

TEST(HostileScenario, InputFilesListed) {
  const Scenario sc = LoadScenario(kMini);
  ASSERT_GE(sc.input_files.size(), 2u);
  EXPECT_EQ(sc.input_files[0], kMini);
  EXPECT_NE(sc.input_files[1].find("viper850.urdf"), std::string::npos);
}

// The fingerprint covers every input file: a motion CSV or the URDF edited after a run gives
// another fingerprint, and the old checkpoint is refused, not reused.
TEST(HostileScenario, CheckpointFingerprintCoversTheFilesTheScenarioNames) {
  const fs::path dir = fs::temp_directory_path() / ("cablepath-fp-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  fs::copy_file(std::string(CABLEPATH_SOURCE_DIR) + "/data/robots/viper850/viper850.urdf", dir / "robot.urdf");
  const Scenario mini = LoadScenario(kMini);
  { std::ofstream(dir / "nod.csv") << MotionCsvText(*mini.robot, mini.BuildMotion(mini.motions.front())); }
  std::string text = ReadFile(kMini);
  text.replace(text.find("../../data/robots/viper850/viper850.urdf"), 40, "robot.urdf");
  const size_t poses = text.find("    poses:");
  text.replace(poses, text.find("guides:") - poses, "    csv: nod.csv\n");
  std::ofstream(dir / "s.yaml") << text;
  auto fingerprint = [&] {
    return StudyCheckpoints(LoadScenario((dir / "s.yaml").string()), "nod", false)[0].fingerprint;
  };
  const uint64_t before = fingerprint();
  EXPECT_EQ(fingerprint(), before);
  // The study, checkpointed; then the CSV edited and the study run into the same folder.
  const Scenario sc = LoadScenario((dir / "s.yaml").string());
  OptimizeOptions opt;
  opt.threads = 2;
  opt.progress = false;
  opt.checkpoint_dir = (dir / "out").string();
  OptimizeMotion(sc, sc.BuildMotion(sc.motions.front()), opt);
  std::string csv = ReadFile((dir / "nod.csv").string());
  csv.replace(csv.rfind("\n", csv.size() - 2) + 1, 1, "9");  // the last row's time
  std::ofstream(dir / "nod.csv") << csv;
  const uint64_t edited_csv = fingerprint();
  EXPECT_NE(edited_csv, before);
  const Scenario edited = LoadScenario((dir / "s.yaml").string());
  try {
    OptimizeMotion(edited, edited.BuildMotion(edited.motions.front()), opt);
    ADD_FAILURE() << "the old checkpoint was reused after the CSV changed";
  } catch (const std::runtime_error& e) {
    EXPECT_HAS(std::string(e.what()), "written for other inputs or another build");
  }
  std::ofstream(dir / "robot.urdf", std::ios::app) << "<!-- edited -->\n";
  EXPECT_NE(fingerprint(), edited_csv);
  fs::remove_all(dir);
}

TEST(HostileScenario, CheckpointNamesNeverShared) {
  const Scenario sc = LoadScenario(kMini);
  Scenario renamed = sc;
  renamed.segments[0].name = "C 3";
  renamed.segments[1].name = "C_3";
  const auto ids = StudyCheckpoints(renamed, "nod", false);
  EXPECT_NE(ids[0].name, ids[1].name);
  EXPECT_NE(ids[0].fingerprint, ids[1].fingerprint);
  // A segment named "whole" and the whole-cable mode: each its own file and fingerprint (they
  // once shared `<motion>.whole.ckpt`, and a whole-cable run took the segment's records).
  renamed.segments[1].name = "whole";
  const auto segment_ids = StudyCheckpoints(renamed, "nod", false);
  const auto whole_ids = StudyCheckpoints(renamed, "nod", true);
  ASSERT_EQ(whole_ids.size(), 1u);
  EXPECT_NE(whole_ids[0].name, segment_ids[1].name);
  EXPECT_NE(whole_ids[0].fingerprint, segment_ids[1].fingerprint);
}

}  // namespace
}  // namespace cablepath
