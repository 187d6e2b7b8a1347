// Scenario validation: every bad input is an error naming the file, the key path and the value.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>

#include "optimize/scenario.h"

namespace cablepath {
namespace {

const std::string kMini = std::string(CABLEPATH_SOURCE_DIR) + "/tests/data/mini-scenario.yaml";
const std::string kDefault = std::string(CABLEPATH_SOURCE_DIR) + "/data/scenarios/viper850-pick-place.yaml";

std::string ReadMini() {
  std::ifstream in(kMini);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Writes a variant of the mini scenario next to it (so that its relative paths still resolve).
std::string ErrorOfVariant(const std::string& from, const std::string& to) {
  std::string text = ReadMini();
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  text.replace(at, from.size(), to);
  const std::string path = std::string(CABLEPATH_SOURCE_DIR) + "/tests/data/variant-" + std::to_string(::getpid()) +
                           ".yaml";
  std::ofstream(path) << text;
  std::string e;
  try {
    LoadScenario(path);
  } catch (const std::exception& x) {
    e = x.what();
  }
  std::filesystem::remove(path);
  EXPECT_NE(e.find("variant-"), std::string::npos) << "file not named: " << e;
  return e;
}

TEST(Scenario, DefaultStudyHasThePapersCandidateSets) {
  const Scenario sc = LoadScenario(kDefault);
  ASSERT_EQ(sc.guides.size(), 3u);
  EXPECT_EQ(sc.guides[0].candidates.size(), 6u);   // J3
  EXPECT_EQ(sc.guides[1].candidates.size(), 72u);  // J4
  EXPECT_EQ(sc.guides[2].candidates.size(), 1u);   // J6
  ASSERT_EQ(sc.segments.size(), 2u);
  EXPECT_EQ(sc.segments[0].sub_segments, (std::vector<int>{20, 24, 28, 32, 36, 40, 44, 48, 52, 56, 60}));
  EXPECT_EQ(sc.segments[1].sub_segments.size(), 13u);
  // |D0,3| = 4752 and |D0,4| = 936 (Sec. 3.3).
  EXPECT_EQ(sc.segments[0].sub_segments.size() * 6 * 72, 4752u);
  EXPECT_EQ(sc.segments[1].sub_segments.size() * 72 * 1, 936u);
  EXPECT_EQ(sc.robustness, 2);
  EXPECT_DOUBLE_EQ(sc.thresholds.stretch, 1.02);
  EXPECT_DOUBLE_EQ(sc.thresholds.curvature, 0.048);
  EXPECT_EQ(sc.motions.size(), 10u);
  EXPECT_EQ(sc.motions.front().name, "yaw-90");
  EXPECT_EQ(sc.motions.back().name, "yaw45");
}

TEST(Scenario, UnknownKeyNamed) {
  const std::string e = ErrorOfVariant("robustness_r: 1", "robustness_r: 1\nrobustnes: 2");
  EXPECT_NE(e.find("key 'robustnes': unknown key"), std::string::npos) << e;
}

TEST(Scenario, WrongTypeNamedWithValue) {
  const std::string e = ErrorOfVariant("dt_s: 0.002", "dt_s: fast");
  EXPECT_NE(e.find("key 'simulation.dt_s': expected a number, got 'fast'"), std::string::npos) << e;
}

TEST(Scenario, NaNAndInfRejected) {
  std::string e = ErrorOfVariant("curvature_mm: 5", "curvature_mm: .nan");
  EXPECT_NE(e.find("key 'thresholds.curvature_mm': expected a finite number, got '.nan'"), std::string::npos) << e;
  e = ErrorOfVariant("box_mm: [300, 300, 120]", "box_mm: [300, .inf, 120]");
  EXPECT_NE(e.find("key 'fixtures[0].box_mm[1]': expected a finite number"), std::string::npos) << e;
}

TEST(Scenario, NegativeAndEmptyRangesNamed) {
  std::string e = ErrorOfVariant("{min: 32, max: 40, step: 4}", "{min: 32, max: 24, step: 4}");
  EXPECT_NE(e.find("key 'segments[0].sub_segments.max': must be >= min (32), got 24"), std::string::npos) << e;
  e = ErrorOfVariant("{min: 32, max: 40, step: 4}", "{min: 32, max: 40, step: -4}");
  EXPECT_NE(e.find("key 'segments[0].sub_segments.step': must be >= 1, got -4"), std::string::npos) << e;
  e = ErrorOfVariant("candidates: {y_mm: [0, 40], z_mm: [20]}", "candidates: {y_mm: [], z_mm: [20]}");
  EXPECT_NE(e.find("key 'guides[0].candidates.y_mm': empty list"), std::string::npos) << e;
  e = ErrorOfVariant("settle_s: 6", "settle_s: -1");
  EXPECT_NE(e.find("key 'simulation.settle_s': must be >= 0, got -1"), std::string::npos) << e;
}

TEST(Scenario, EmptyValueRefusedNotDefaulted) {
  // `impulse_ns:` with nothing after it once ran with the default 0.
  std::string e = ErrorOfVariant("impulse_ns: 1.0", "impulse_ns: ");
  EXPECT_NE(e.find("key 'thresholds.impulse_ns': no value given (empty or null)"), std::string::npos) << e;
  e = ErrorOfVariant("robustness_r: 1", "robustness_r: ~");
  EXPECT_NE(e.find("key 'robustness_r': no value given"), std::string::npos) << e;
  e = ErrorOfVariant("dt_s: 0.002", "dt_s:");
  EXPECT_NE(e.find("key 'simulation.dt_s': no value given"), std::string::npos) << e;
}

TEST(Scenario, ASecondYamlDocumentRefused) {
  std::string e = ErrorOfVariant("robustness_r: 1", "robustness_r: 1\n---\nthresholds: {impulse_ns: 0}");
  EXPECT_NE(e.find("2 YAML documents"), std::string::npos) << e;
  e = ErrorOfVariant("robustness_r: 1", "robustness_r: 1\n...\ngarbage: [unclosed");
  EXPECT_NE(e.find("not valid YAML"), std::string::npos) << e;  // the second document is read, and refused
  // A closing '---' with nothing after it is no second document.
  const std::string path = std::string(CABLEPATH_SOURCE_DIR) + "/tests/data/closed-" + std::to_string(::getpid()) +
                           ".yaml";
  std::ofstream(path) << ReadMini() << "\n---\n";
  EXPECT_NO_THROW(LoadScenario(path));
  std::filesystem::remove(path);
}

TEST(Scenario, NamesThatWouldBreakTheCsvFilesRefused) {
  // pvs.csv and programs.csv carry motion, guide, segment and program names as cells.
  std::string e = ErrorOfVariant("- name: turn-j4", "- name: 'turn,j4'");
  EXPECT_NE(e.find("key 'motions[1].name': must be non-empty and without commas, double quotes or control"),
            std::string::npos)
      << e;
  e = ErrorOfVariant("- name: G4", "- name: 'G\"4'");
  EXPECT_NE(e.find("key 'guides[1].name': must be non-empty"), std::string::npos) << e;
  e = ErrorOfVariant("{name: C3,", "{name: \"C\\n3\",");
  EXPECT_NE(e.find("key 'segments[0].name': must be non-empty"), std::string::npos) << e;
  e = ErrorOfVariant("{name: both,", "{name: '',");
  EXPECT_NE(e.find("key 'programs[0].name': must be non-empty"), std::string::npos) << e;
  // "whole" is the whole-cable mode's part in pvs.csv and the checkpoints.
  e = ErrorOfVariant("{name: C4,", "{name: whole,");
  EXPECT_NE(e.find("key 'segments[1].name': 'whole' is the whole-cable mode's name"), std::string::npos) << e;
}

TEST(Scenario, ACandidateValueOrTieBreakGivenTwiceRefused) {
  std::string e = ErrorOfVariant("candidates: {y_mm: [0, 40], z_mm: [20]}",
                                 "candidates: {y_mm: [0, 40, 0], z_mm: [20]}");
  EXPECT_NE(e.find("candidates.y_mm': 0 given twice"), std::string::npos) << e;
  e = ErrorOfVariant("robustness_r: 1", "robustness_r: 1\ntie_break: [impulse, impulse, stretch]");
  EXPECT_NE(e.find("key 'tie_break[1]': 'impulse' given twice"), std::string::npos) << e;
}

TEST(Scenario, AFolderGivenAsAFileNamed) {
  const std::string e = ErrorOfVariant("viper850/viper850.urdf", "viper850");
  EXPECT_NE(e.find("key 'robot.urdf': a folder, not a file"), std::string::npos) << e;
}

TEST(Scenario, NumbersBeyondRangeNamedAsSuch) {
  std::string e = ErrorOfVariant("curvature_mm: 5", "curvature_mm: 1e400");
  EXPECT_NE(e.find("key 'thresholds.curvature_mm': expected a finite number, got '1e400' (beyond the range"),
            std::string::npos)
      << e;
  e = ErrorOfVariant("robustness_r: 1", "robustness_r: 10000000000");
  EXPECT_NE(e.find("key 'robustness_r': expected an integer of at most 10^9 in size, got 10000000000"),
            std::string::npos)
      << e;
}

TEST(Scenario, MissingFileNamed) {
  const std::string e = ErrorOfVariant("viper850/viper850.urdf", "viper850/nope.urdf");
  EXPECT_NE(e.find("key 'robot.urdf': file not found"), std::string::npos) << e;
  EXPECT_NE(e.find("nope.urdf"), std::string::npos) << e;
}

TEST(Scenario, SRangeWithNoRoomForRNamed) {
  const std::string e = ErrorOfVariant("robustness_r: 1", "robustness_r: 2");
  EXPECT_NE(e.find("key 'segments[0].sub_segments': 3 candidates leave no room for R = 2"), std::string::npos) << e;
}

TEST(Scenario, IgnoredContactMustNameALinkOrFixture) {
  const std::string e = ErrorOfVariant("settle_s: 6", "settle_s: 6\n  ignore_contacts: [pick_table, shelf]");
  EXPECT_NE(e.find("key 'simulation.ignore_contacts[1]': no link or fixture named 'shelf'"), std::string::npos) << e;
}

TEST(Scenario, UnknownLinkNamed) {
  const std::string e = ErrorOfVariant("link: p3", "link: p9");
  EXPECT_NE(e.find("key 'guides[0].link'"), std::string::npos) << e;
  EXPECT_NE(e.find("no link 'p9'"), std::string::npos) << e;
}

}  // namespace
}  // namespace cablepath
