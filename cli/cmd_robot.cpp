// `cablepath fk` (forward kinematics of a URDF) and `cablepath motion` (a scenario's motion
// written as CSV). Degrees and millimetres at this edge, SI inside.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "cli/parse.h"
#include "cli/commands.h"
#include "optimize/files.h"
#include "optimize/scenario.h"
#include "robot/kinematics.h"
#include "robot/urdf_loader.h"

namespace cablepath::cli {

int Fk(const std::vector<std::string>& argv) {
  const std::string usage = "usage: cablepath fk ROBOT.urdf --joints-deg q1,...,qn [--search-root DIR] [--json]";
  CLI::App app("Forward kinematics: the world pose of every link of a URDF robot.\n" + usage, "cablepath fk");
  std::vector<std::string> positional;
  std::string joints, search_root;
  bool json = false;
  app.add_option("urdf", positional, "the robot (URDF)");
  app.add_option("--joints-deg", joints, "joint values, comma-separated [deg] (default all 0)");
  app.add_option("--search-root", search_root, "folder in which package:// mesh paths are looked up");
  app.add_flag("--json", json, "JSON (metres, quaternions w x y z) instead of the table");
  if (const int rc = Parse(app, argv, usage); rc >= 0) return rc;
  if (positional.size() != 1) throw std::invalid_argument(usage);
  UrdfLoadOptions opt;
  if (!search_root.empty()) opt.search_roots.push_back(search_root);
  const RobotModel robot = LoadUrdf(positional[0], opt);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(robot.num_dofs());
  if (!joints.empty()) {
    std::stringstream ss(joints);
    std::string cell;
    std::vector<double> v;
    while (std::getline(ss, cell, ',')) v.push_back(Number("--joints-deg", cell));
    if (static_cast<int>(v.size()) != robot.num_dofs())
      throw std::invalid_argument("--joints-deg: " + std::to_string(v.size()) + " values, robot '" + robot.name +
                                  "' has " + std::to_string(robot.num_dofs()) + " joints");
    for (int d = 0; d < robot.num_dofs(); ++d) q[d] = v[d] * M_PI / 180.0;
  }
  robot.CheckLimits(q, "--joints-deg");
  const std::vector<Pose> X = robot.ForwardKinematics(q);
  if (json) {
    std::printf("{");
    for (size_t l = 0; l < robot.links.size(); ++l) {
      const Pose& p = X[l];
      std::printf("%s\"%s\": {\"xyz_m\": [%.12g, %.12g, %.12g], \"quat_wxyz\": [%.12g, %.12g, %.12g, %.12g]}",
                  l ? ", " : "", robot.links[l].name.c_str(), p.p.x(), p.p.y(), p.p.z(), p.q.w(), p.q.x(), p.q.y(),
                  p.q.z());
    }
    std::printf("}\n");
  } else {
    for (size_t l = 0; l < robot.links.size(); ++l) {
      const Vec3 rpy = RpyFromQuat(X[l].q) * 180.0 / M_PI;
      std::printf("%-16s xyz_mm (%9.3f %9.3f %9.3f)  rpy_deg (%8.3f %8.3f %8.3f)\n", robot.links[l].name.c_str(),
                  X[l].p.x() * 1e3, X[l].p.y() * 1e3, X[l].p.z() * 1e3, rpy.x(), rpy.y(), rpy.z());
    }
  }
  return 0;
}

int MotionCsv(const std::vector<std::string>& argv) {
  const std::string usage = "usage: cablepath motion SCENARIO.yaml --motion NAME --out FILE.csv";
  CLI::App app("A scenario's motion (joint angles over time) written as CSV.\n" + usage, "cablepath motion");
  std::vector<std::string> positional;
  std::string motion, out;
  app.add_option("scenario", positional, "the scenario (YAML)");
  app.add_option("--motion", motion, "the motion's name (required)");
  app.add_option("--out", out, "the CSV file to write (required)");
  if (const int rc = Parse(app, argv, usage); rc >= 0) return rc;
  if (positional.size() != 1 || motion.empty() || out.empty()) throw std::invalid_argument(usage);
  CheckValue("--out", out);
  CheckValue("--motion", motion);
  const Scenario sc = LoadScenario(positional[0]);
  CheckOutputPath("--out", out, sc.Inputs());
  if (std::filesystem::is_directory(out))
    throw std::invalid_argument("option --out: '" + out + "' is a folder; give the CSV file to write");
  const Motion m = sc.BuildMotion(sc.motions[sc.MotionIndex(motion)]);
  WriteFileAtomically(out, MotionCsvText(*sc.robot, m));
  std::printf("motion %s: %zu samples, %.3f s, written to %s\n", m.name.c_str(), m.q.size(), m.duration(), out.c_str());
  return 0;
}

}  // namespace cablepath::cli
