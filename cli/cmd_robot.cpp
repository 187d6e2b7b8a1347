// `cablepath fk` (forward kinematics of a URDF) and `cablepath motion` (a scenario's motion
// written as CSV). Degrees and millimetres at this edge, SI inside.
#include <cstdio>
#include <iostream>
#include <sstream>

#include "cli/args.h"
#include "cli/commands.h"
#include "optimize/scenario.h"
#include "robot/kinematics.h"
#include "robot/urdf_loader.h"

namespace cablepath::cli {

int Fk(const std::vector<std::string>& argv) {
  const Args a(argv, {"--joints-deg", "--search-root"}, {"--json"});
  if (a.positional().size() != 1) throw std::invalid_argument("usage: cablepath fk ROBOT.urdf --joints-deg q1,...,qn [--json]");
  UrdfLoadOptions opt;
  if (a.Has("--search-root")) opt.search_roots.push_back(a.String("--search-root"));
  const RobotModel robot = LoadUrdf(a.positional()[0], opt);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(robot.num_dofs());
  if (a.Has("--joints-deg")) {
    std::stringstream ss(a.String("--joints-deg"));
    std::string cell;
    std::vector<double> v;
    while (std::getline(ss, cell, ',')) v.push_back(Args::ParseNumber("--joints-deg", cell));
    if (static_cast<int>(v.size()) != robot.num_dofs())
      throw std::invalid_argument("--joints-deg: " + std::to_string(v.size()) + " values, robot '" + robot.name +
                                  "' has " + std::to_string(robot.num_dofs()) + " joints");
    for (int d = 0; d < robot.num_dofs(); ++d) q[d] = v[d] * M_PI / 180.0;
  }
  robot.CheckLimits(q, "--joints-deg");
  const std::vector<Pose> X = robot.ForwardKinematics(q);
  if (a.Flag("--json")) {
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
  const Args a(argv, {"--motion", "--out"}, {});
  if (a.positional().size() != 1 || !a.Has("--motion") || !a.Has("--out"))
    throw std::invalid_argument("usage: cablepath motion SCENARIO.yaml --motion NAME --out FILE.csv");
  const Scenario sc = LoadScenario(a.positional()[0]);
  const Motion m = sc.BuildMotion(sc.motions[sc.MotionIndex(a.String("--motion"))]);
  SaveMotionCsv(a.String("--out"), *sc.robot, m);
  std::printf("motion %s: %zu samples, %.3f s, written to %s\n", m.name.c_str(), m.q.size(), m.duration(),
              a.String("--out").c_str());
  return 0;
}

}  // namespace cablepath::cli
