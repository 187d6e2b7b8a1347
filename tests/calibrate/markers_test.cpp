// Markers on the cable and their comparison with measured positions (calibrate/markers.h): the
// position of a marker on known poses, and errors that come out exactly as constructed.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include "calibrate/markers.h"

namespace cablepath {
namespace {

TEST(MarkerPosition, OnAStraightCableIsTheArcLengthAlongIt) {
  CableProperties p;
  // Two segments of 10 and 6 sub-segments through three guides on the x-axis.
  const Cable cable = Cable::ThroughGuides(p, {10, 6}, Vec3::Zero());
  const std::vector<Pose> guides = {Pose{}, Pose{Vec3(0.05, 0, 0), Quat::Identity()},
                                    Pose{Vec3(0.08, 0, 0), Quat::Identity()}};
  const ChainState s = ChainState::AtRest(cable.InitialPoses(guides));
  for (double arc : {0.0, 0.0025, 0.0125, 0.025, 0.0499, 0.05}) {
    const Vec3 x = MarkerPosition(cable, s, {"m", 0, arc});
    EXPECT_NEAR((x - Vec3(arc, 0, 0)).norm(), 0.0, 1e-12) << arc;
  }
  // The second segment's arc starts at its first guide.
  EXPECT_NEAR((MarkerPosition(cable, s, {"m", 1, 0.01}) - Vec3(0.06, 0, 0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((MarkerPosition(cable, s, {"m", 1, 0.03}) - Vec3(0.08, 0, 0)).norm(), 0.0, 1e-12);
}

TEST(MarkerPosition, FollowsTheSubSegmentThatHoldsIt) {
  CableProperties p;
  const Cable cable = Cable::BetweenGuides(p, 4, Vec3::Zero());
  ChainState s = ChainState::AtRest(cable.InitialPoses(Pose{}, Pose{Vec3(0.02, 0, 0), Quat::Identity()}));
  // Turn sub-segment 2 (arc 10 to 15 mm, centre at 12.5 mm) by 90 deg about z and move it.
  const int b = cable.BodyOf(2);
  s.q[b] = Quat(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitZ()));
  s.p[b] = Vec3(0.1, 0.2, 0.3);
  const Vec3 x = MarkerPosition(cable, s, {"m", 0, 0.014});
  EXPECT_NEAR((x - Vec3(0.1, 0.2 + 0.0015, 0.3)).norm(), 0.0, 1e-12);
}

TEST(MarkerPosition, OutsideTheCableIsAnErrorNamingTheMarker) {
  CableProperties p;
  const Cable cable = Cable::BetweenGuides(p, 4, Vec3::Zero());
  const ChainState s = ChainState::AtRest(cable.InitialPoses(Pose{}, Pose{Vec3(0.02, 0, 0), Quat::Identity()}));
  try {
    MarkerPosition(cable, s, {"far", 0, 0.021});
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("marker 'far': arc 21 mm outside its segment (0 to 20 mm)"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(MarkerPosition(cable, s, {"x", 1, 0.0}), std::invalid_argument);
}

TEST(DefaultMarkers, OneAtTheMiddleOfEachSegment) {
  const auto m = DefaultMarkers({"C3", "C4"}, {32, 64}, 0.005);
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m[0].name, "C3_mid");
  EXPECT_EQ(m[0].segment, 0);
  EXPECT_DOUBLE_EQ(m[0].arc, 0.08);
  EXPECT_EQ(m[1].name, "C4_mid");
  EXPECT_DOUBLE_EQ(m[1].arc, 0.16);
}

std::string TempFile(const std::string& name, const std::string& text) {
  const std::string path = std::filesystem::temp_directory_path() / (name + "-" + std::to_string(::getpid()) + ".csv");
  std::ofstream(path) << text;
  return path;
}

TEST(CompareMarkers, ErrorsComeOutAsConstructed) {
  // Simulated: three markers at three poses, written as `simulate` writes them.
  const std::map<std::string, Vec3> base = {{"C3_mid", Vec3(0.1, 0.2, 0.3)},
                                            {"C4_mid", Vec3(0.4, -0.05, 0.6)},
                                            {"tip", Vec3(0.45, 0.1, 0.2)}};
  const std::vector<std::string> poses = {"pick", "pick..place", "place"};
  std::string sim = MarkerCsvHeader();
  for (size_t k = 0; k < poses.size(); ++k)
    for (const auto& [name, x] : base)
      sim += MarkerCsvRow(poses[k], 0.5 * k, {name, 0, 0.01}, "C3", x + Vec3(0.01 * k, 0, 0));
  // Measured: each offset by a vector of known length (mm): 5, 2, 3 / 13, 10, 7 / 9, 6, (missing).
  const std::map<std::pair<std::string, std::string>, Vec3> offset_mm = {{{"pick", "C3_mid"}, Vec3(3, 4, 0)},
                                                                         {{"pick", "C4_mid"}, Vec3(0, 0, -2)},
                                                                         {{"pick", "tip"}, Vec3(1, 2, 2)},
                                                                         {{"pick..place", "C3_mid"}, Vec3(0, 5, 12)},
                                                                         {{"pick..place", "C4_mid"}, Vec3(-6, 0, 8)},
                                                                         {{"pick..place", "tip"}, Vec3(2, 3, 6)},
                                                                         {{"place", "C3_mid"}, Vec3(1, 4, 8)},
                                                                         {{"place", "C4_mid"}, Vec3(2, -4, 4)}};
  std::string meas = "# measured by hand\nmarker,pose,x_mm,y_mm,z_mm\n";
  for (size_t k = 0; k < poses.size(); ++k)
    for (const auto& [name, x] : base) {
      const auto it = offset_mm.find({poses[k], name});
      if (it == offset_mm.end()) continue;
      const Vec3 y = (x + Vec3(0.01 * k, 0, 0)) * 1e3 + it->second;
      char line[200];
      std::snprintf(line, sizeof line, "%s,%s,%.6f,%.6f,%.6f\n", name.c_str(), poses[k].c_str(), y.x(), y.y(), y.z());
      meas += line;
    }
  meas += "elbow,pick,1,2,3\n";
  const std::string sim_path = TempFile("sim", sim), meas_path = TempFile("meas", meas);
  const MarkerComparison c = CompareMarkers(ReadMarkerCsv(sim_path), sim_path, ReadMarkerCsv(meas_path), meas_path);
  std::filesystem::remove(sim_path);
  std::filesystem::remove(meas_path);
  ASSERT_EQ(c.pairs.size(), 8u);
  for (const MarkerPair& p : c.pairs)
    EXPECT_NEAR(p.error * 1e3, offset_mm.at({p.pose, p.marker}).norm(), 1e-9) << p.pose << " " << p.marker;
  ASSERT_EQ(c.per_pose.size(), 3u);
  EXPECT_EQ(c.per_pose[0].pose, "pick");
  EXPECT_EQ(c.per_pose[0].count, 3);
  EXPECT_NEAR(c.per_pose[0].mean * 1e3, (5.0 + 2.0 + 3.0) / 3, 1e-9);
  EXPECT_NEAR(c.per_pose[0].max * 1e3, 5.0, 1e-9);
  EXPECT_EQ(c.per_pose[0].max_marker, "C3_mid");
  EXPECT_EQ(c.per_pose[1].pose, "pick..place");
  EXPECT_NEAR(c.per_pose[1].mean * 1e3, (13.0 + 10.0 + 7.0) / 3, 1e-9);
  EXPECT_NEAR(c.per_pose[1].max * 1e3, 13.0, 1e-9);
  EXPECT_EQ(c.per_pose[2].count, 2);
  EXPECT_NEAR(c.per_pose[2].mean * 1e3, (9.0 + 6.0) / 2, 1e-9);
  EXPECT_NEAR(c.per_pose[2].max * 1e3, 9.0, 1e-9);
  EXPECT_NEAR(c.max * 1e3, 13.0, 1e-9);
  EXPECT_NEAR(c.mean * 1e3, (5.0 + 2 + 3 + 13 + 10 + 7 + 9 + 6) / 8, 1e-9);
  ASSERT_EQ(c.missing.size(), 1u);
  EXPECT_EQ(c.missing[0].marker, "tip");
  EXPECT_EQ(c.missing[0].pose, "place");
  ASSERT_EQ(c.extra.size(), 1u);
  EXPECT_EQ(c.extra[0].marker, "elbow");
  EXPECT_EQ(c.extra[0].line, 11);
}

TEST(CompareMarkers, NothingInCommonIsAnError) {
  std::vector<MarkerSample> a = {{"pick", "m1", Vec3::Zero(), 2}}, b = {{"place", "m1", Vec3::Zero(), 2}};
  try {
    CompareMarkers(a, "sim.csv", b, "meas.csv");
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no marker of 'meas.csv' (m1@place) matches one of 'sim.csv' (m1@pick)"),
              std::string::npos)
        << e.what();
  }
}

std::string MarkerError(const std::string& text) {
  const std::string path = TempFile("bad-markers", text);
  std::string e;
  try {
    ReadMarkerCsv(path);
  } catch (const std::exception& x) {
    e = x.what();
  }
  std::filesystem::remove(path);
  EXPECT_NE(e.find(path), std::string::npos) << "file not named: " << e;
  return e;
}

TEST(MarkerCsv, AByteOrderMarkIsNotPartOfTheHeader) {
  // A spreadsheet's UTF-8 export once failed with "no column 'pose'".
  const std::string path = TempFile("bom-markers", "\xEF\xBB\xBFpose,marker,x_mm,y_mm,z_mm\npick,m1,1,2,3\n");
  const std::vector<MarkerSample> m = ReadMarkerCsv(path);
  std::filesystem::remove(path);
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(m[0].pose, "pick");
}

TEST(CompareMarkers, HugeFiniteCoordinatesGiveAFiniteError) {
  // 1e200 m apart once squared to infinity (error_mm null in the JSON).
  std::vector<MarkerSample> a = {{"pick", "m1", Vec3(1e200, 0, 0), 2}}, b = {{"pick", "m1", Vec3::Zero(), 2}};
  const MarkerComparison c = CompareMarkers(a, "sim.csv", b, "meas.csv");
  ASSERT_EQ(c.pairs.size(), 1u);
  EXPECT_EQ(c.pairs[0].error, 1e200);
}

TEST(MarkerCsv, BadRowsNamed) {
  EXPECT_NE(MarkerError("pose,marker,x_mm,y_mm,z_mm\npick,m1,1,2,3\npick,m1,1,2,4\n")
                .find("line 3: marker 'm1' at pose 'pick' given twice (also line 2)"),
            std::string::npos);
  EXPECT_NE(MarkerError("pose,marker,x_mm,y_mm,z_mm\npick,m1,1,2,3\npick,m2,1,-,3\n")
                .find("line 3, column y_mm: not a finite number: '-'"),
            std::string::npos);
  EXPECT_NE(MarkerError("pose,marker,x_mm,y_mm,z_mm\npick,,1,2,3\n").find("line 2, column marker: empty"),
            std::string::npos);
  EXPECT_NE(MarkerError("pose,marker,x_mm,y_mm\npick,m1,1,2\n").find("no column 'z_mm'"), std::string::npos);
  EXPECT_NE(MarkerError("pose,marker,x_mm,y_mm,z_mm\n").find("no rows"), std::string::npos);
}

}  // namespace
}  // namespace cablepath
