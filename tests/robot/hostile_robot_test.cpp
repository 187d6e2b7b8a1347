// Hostile robots and motion CSVs: what urdfdom drops with only a log line, nesting that would
// exhaust the stack, joint cycles, and CSV headers that would silently mislead.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>

#include "robot/mesh.h"
#include "robot/motion.h"
#include "robot/urdf_loader.h"

namespace cablepath {
namespace {

namespace fs = std::filesystem;

std::string Temp(const std::string& name) {
  return (fs::temp_directory_path() / ("cablepath-hostile-" + std::to_string(::getpid()) + "-" + name)).string();
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

// A two-link robot whose base has the collision `geometry`, plus `extra` elements.
std::string UrdfError(const std::string& geometry, const std::string& extra = "") {
  const std::string path = Temp("r.urdf");
  std::ofstream(path) << "<robot name=\"r\">\n"
                      << "  <link name=\"base\"><collision><geometry>" << geometry << "</geometry></collision></link>\n"
                      << "  <link name=\"l1\"/>\n"
                      << "  <joint name=\"j1\" type=\"revolute\"><parent link=\"base\"/><child link=\"l1\"/>"
                      << "<axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" velocity=\"1\" effort=\"1\"/></joint>\n"
                      << extra << "</robot>\n";
  const std::string e = ErrorOf([&] { LoadUrdf(path); });
  fs::remove(path);
  return e;
}

#define EXPECT_HAS(text, part) EXPECT_NE((text).find(part), std::string::npos) << (text)

TEST(HostileUrdf, AWellFormedRobotLoads) { EXPECT_EQ(UrdfError("<box size=\"1 1 1\"/>"), ""); }

TEST(HostileUrdf, CollisionShapesUrdfdomDropsAreErrors) {
  EXPECT_HAS(UrdfError("<box size=\"nan 1 1\"/>"), "link 'base' collision 0 (line 2): <box size=\"nan 1 1\">");
  EXPECT_HAS(UrdfError("<cylinder radius=\"0.1\" length=\"1e400\"/>"),
             "<cylinder length=\"1e400\">: '1e400' is not a finite");
  EXPECT_HAS(UrdfError("<mesh filename=\"x.stl\" scale=\"nan 1 1\"/>"), "<mesh scale=\"nan 1 1\">");
  EXPECT_HAS(UrdfError(""), "no shape inside <geometry>");
}

TEST(HostileUrdf, DeepNestingRefusedBeforeParsing) {
  std::string deep;
  for (int i = 0; i < 200000; ++i) deep += "<a>";
  for (int i = 0; i < 200000; ++i) deep += "</a>";
  EXPECT_HAS(UrdfError("<box size=\"1 1 1\"/>", "<link name=\"x\">" + deep + "</link>"), "nested more than 32 deep");
  // Comments, CDATA and '>' inside attribute values do not count as elements.
  EXPECT_EQ(UrdfError("<box size=\"1 1 1\"/>", "<!-- <a><a><a> --><![CDATA[<a><a>]]><material name=\"a>b\"/>"), "");
}

TEST(HostileUrdf, JointCyclesRefused) {
  // A cycle below the root, and one that skips the root.
  const std::string cycle =
      "<link name=\"a\"/><link name=\"b\"/>"
      "<joint name=\"ja\" type=\"fixed\"><parent link=\"l1\"/><child link=\"a\"/></joint>"
      "<joint name=\"jb\" type=\"fixed\"><parent link=\"a\"/><child link=\"b\"/></joint>"
      "<joint name=\"jc\" type=\"fixed\"><parent link=\"b\"/><child link=\"a\"/></joint>";
  EXPECT_HAS(UrdfError("<box size=\"1 1 1\"/>", cycle), "joint cycle");
  const std::string apart =
      "<link name=\"a\"/><link name=\"b\"/>"
      "<joint name=\"ja\" type=\"fixed\"><parent link=\"a\"/><child link=\"b\"/></joint>"
      "<joint name=\"jb\" type=\"fixed\"><parent link=\"b\"/><child link=\"a\"/></joint>";
  EXPECT_HAS(UrdfError("<box size=\"1 1 1\"/>", apart), "4 links, 2 of them reached from the root link 'base'");
}

// Found by fuzz_robot: an ASCII STL with a '$' in a facet normal. assimp gives up on it (and
// leaks, tests/sanitizer/lsan.supp); the loader's error names the file.
TEST(HostileMesh, MalformedAsciiStlNamed) {
  const std::string path = std::string(CABLEPATH_SOURCE_DIR) + "/tests/data/fuzz/ascii-stl-bad-normal.stl";
  const std::string e = ErrorOf([&] { LoadMesh(path, Vec3::Ones()); });
  EXPECT_HAS(e, "mesh '" + path + "'");
}

class HostileCsv : public ::testing::Test {
 protected:
  void SetUp() override {
    robot_ = LoadUrdf(std::string(CABLEPATH_SOURCE_DIR) + "/data/robots/viper850/viper850.urdf");
  }
  std::string Load(const std::string& text) {
    const std::string path = Temp("m.csv");
    std::ofstream(path) << text;
    const std::string e = ErrorOf([&] { LoadMotionCsv(path, robot_, 0.01); });
    fs::remove(path);
    return e;
  }
  RobotModel robot_;
};

TEST_F(HostileCsv, TwoTimeColumnsRefused) {
  const std::string e = Load(
      "time_s,J1_deg,J2_deg,J3_deg,J4_deg,J5_deg,J6_deg,t_s\n0,0,-90,180,0,0,0,0\n1,0,-90,180,0,0,0,5\n");
  EXPECT_HAS(e, "column 't_s': a second time column (the first is 'time_s')");
}

TEST_F(HostileCsv, ByteOrderMarkIgnored) {
  const std::string names = "time_s,J1_deg,J2_deg,J3_deg,J4_deg,J5_deg,J6_deg\n";
  ASSERT_EQ(Load(names + "0,0,-90,180,0,0,0\n1,0,-90,180,0,0,0\n"), "") << "the joint names of this robot changed?";
  EXPECT_EQ(Load("\xEF\xBB\xBF" + names + "0,0,-90,180,0,0,0\n1,0,-90,180,0,0,0\n"), "");
}

TEST_F(HostileCsv, TooManySamplesRefusedBeforeAllocating) {
  const std::string e = Load(
      "time_s,J1_deg,J2_deg,J3_deg,J4_deg,J5_deg,J6_deg\n0,0,-90,180,0,0,0\n1e7,0,-90,180,0,0,0\n");
  EXPECT_HAS(e, "more than the limit 1000000");
}

}  // namespace
}  // namespace cablepath
