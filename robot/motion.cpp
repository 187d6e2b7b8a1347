#include "robot/motion.h"

#include "robot/parse.h"

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <map>
#include <sstream>
#include <stdexcept>

namespace cablepath {
namespace {

constexpr double kDeg = M_PI / 180.0;

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::stringstream ss(line);
  while (std::getline(ss, cell, ',')) {
    const size_t b = cell.find_first_not_of(" \t\r");
    const size_t e = cell.find_last_not_of(" \t\r");
    out.push_back(b == std::string::npos ? "" : cell.substr(b, e - b + 1));
  }
  return out;
}

}  // namespace

Motion LoadMotionCsv(const std::string& path, const RobotModel& robot, double dt) {
  auto fail = [&](int line, const std::string& what) {
    throw std::runtime_error("motion CSV '" + path + "' line " + std::to_string(line) + ": " + what);
  };
  if (!(std::isfinite(dt) && dt > 0)) throw std::runtime_error("motion CSV '" + path + "': invalid dt");
  std::ifstream in(path);
  if (!in) throw std::runtime_error("motion CSV '" + path + "': cannot be opened");
  std::string line;
  int lineno = 0;
  // Header.
  while (std::getline(in, line)) {
    ++lineno;
    if (line.find_first_not_of(" \t\r") != std::string::npos && line[0] != '#') break;
  }
  // A UTF-8 byte order mark (spreadsheet exports) is not part of the first column's name.
  if (line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);
  const std::vector<std::string> header = SplitCsv(line);
  int time_col = -1;
  std::vector<int> col_of_dof(robot.num_dofs(), -1);
  std::vector<double> scale(robot.num_dofs(), 1.0);
  for (size_t c = 0; c < header.size(); ++c) {
    const std::string& h = header[c];
    if (h == "time_s" || h == "t_s") {
      if (time_col >= 0)
        fail(lineno, "column '" + h + "': a second time column (the first is '" + header[time_col] + "')");
      time_col = static_cast<int>(c);
      continue;
    }
    const size_t us = h.rfind('_');
    if (us == std::string::npos) fail(lineno, "column '" + h + "': name it <joint>_deg, <joint>_rad or <joint>_m");
    const std::string joint = h.substr(0, us), unit = h.substr(us + 1);
    int ji = -1;
    try {
      ji = robot.JointIndex(joint);
    } catch (const std::exception&) {
      fail(lineno, "column '" + h + "': robot has no joint '" + joint + "'");
    }
    const int dof = robot.joints[ji].dof;
    if (dof < 0) fail(lineno, "column '" + h + "': joint '" + joint + "' is fixed");
    if (unit != "deg" && unit != "rad" && unit != "m")
      fail(lineno, "column '" + h + "': unit '" + unit + "' (use deg, rad or m)");
    // An angle for a revolute or continuous joint, a length for a prismatic one.
    const bool prismatic = robot.joints[ji].type == JointType::kPrismatic;
    if (prismatic != (unit == "m"))
      fail(lineno, "column '" + h + "': unit '" + unit + "' for the " + (prismatic ? "prismatic" : "revolute") +
                       " joint '" + joint + "' (use " + (prismatic ? "m" : "deg or rad") + ")");
    scale[dof] = unit == "deg" ? kDeg : 1.0;
    if (col_of_dof[dof] >= 0) fail(lineno, "column '" + h + "': joint given twice");
    col_of_dof[dof] = static_cast<int>(c);
  }
  if (time_col < 0) fail(lineno, "no time column (time_s)");
  for (int d = 0; d < robot.num_dofs(); ++d)
    if (col_of_dof[d] < 0) fail(lineno, "no column for joint '" + robot.joints[robot.dof_joints[d]].name + "'");
  std::vector<double> times;
  std::vector<Eigen::VectorXd> rows;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.find_first_not_of(" \t\r") == std::string::npos || line[0] == '#') continue;
    const std::vector<std::string> cells = SplitCsv(line);
    if (cells.size() != header.size())
      fail(lineno, std::to_string(cells.size()) + " cells, header has " + std::to_string(header.size()));
    auto number = [&](int c) {
      double v = 0;
      if (!ParseWholeDouble(cells[c], &v) || !std::isfinite(v))
        fail(lineno, "column '" + header[c] + "': not a finite number: '" + cells[c] + "'");
      return v;
    };
    const double t = number(time_col);
    if (!times.empty() && !(t > times.back())) fail(lineno, "time_s = " + cells[time_col] + " does not increase");
    Eigen::VectorXd q(robot.num_dofs());
    for (int d = 0; d < robot.num_dofs(); ++d) q[d] = number(col_of_dof[d]) * scale[d];
    robot.CheckLimits(q, "motion CSV '" + path + "' line " + std::to_string(lineno));
    times.push_back(t);
    rows.push_back(q);
  }
  if (rows.size() < 2) throw std::runtime_error("motion CSV '" + path + "': fewer than two samples");
  Motion m;
  m.name = path;
  m.dt = dt;
  const double t0 = times.front();
  // Sample k at t0 + k dt, the last at or after the last row (which it then holds): the motion
  // always reaches its last row, however coarse dt.
  const double samples = std::ceil((times.back() - t0) / dt - 1e-9) + 1;
  if (!(samples <= static_cast<double>(kMaxMotionSamplesOfAnyMotion))) {
    std::ostringstream os;
    os << "motion CSV '" << path << "': " << times.back() - t0 << " s at the step dt_s = " << dt << " s is " << samples
       << " samples, more than the limit " << kMaxMotionSamplesOfAnyMotion;
    throw std::runtime_error(os.str());
  }
  const int n = static_cast<int>(samples);
  size_t seg = 0;
  for (int k = 0; k < n; ++k) {
    const double t = t0 + k * dt;
    while (seg + 2 < times.size() && times[seg + 1] < t) ++seg;
    const double f = std::clamp((t - times[seg]) / (times[seg + 1] - times[seg]), 0.0, 1.0);
    m.q.push_back(rows[seg] + f * (rows[seg + 1] - rows[seg]));
  }
  return m;
}

void SaveMotionCsv(const std::string& path, const RobotModel& robot, const Motion& motion) {
  const std::string text = MotionCsvText(robot, motion);
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary);
    out << text;
    out.flush();
    if (!out) {
      std::remove(tmp.c_str());
      throw std::runtime_error("motion CSV '" + path + "': cannot be written");
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw std::runtime_error("motion CSV '" + path + "': cannot be written (is it a folder?)");
  }
}

std::string MotionCsvText(const RobotModel& robot, const Motion& motion) {
  std::ostringstream out;
  {
    out << "time_s";
    for (int d = 0; d < robot.num_dofs(); ++d) {
      const RobotJoint& j = robot.joints[robot.dof_joints[d]];
      out << "," << j.name << (j.type == JointType::kPrismatic ? "_m" : "_deg");
    }
    out << "\n" << std::setprecision(12);
    for (size_t k = 0; k < motion.q.size(); ++k) {
      out << k * motion.dt;
      for (int d = 0; d < robot.num_dofs(); ++d) {
        const bool prism = robot.joints[robot.dof_joints[d]].type == JointType::kPrismatic;
        out << "," << motion.q[k][d] / (prism ? 1.0 : kDeg);
      }
      out << "\n";
    }
  }
  return out.str();
}

Motion PlanMotion(const std::string& name, const RobotModel& robot, const LinkFrame& tool,
                  const std::vector<TransitPose>& poses, const Eigen::VectorXd& seed, const MotionLimits& limits,
                  double dt) {
  const int n = robot.num_dofs();
  if (poses.empty()) throw std::runtime_error("motion '" + name + "': no transit poses");
  if (limits.max_velocity.size() != n || limits.max_acceleration.size() != n ||
      !(limits.max_velocity.array() > 0).all() || !(limits.max_acceleration.array() > 0).all())
    throw std::runtime_error("motion '" + name + "': velocity/acceleration limits must be > 0 for every joint");
  const double f = limits.accel_fraction;
  if (!(f > 0 && f <= 0.5)) throw std::runtime_error("motion '" + name + "': accel_fraction must be in (0, 0.5]");
  // Joint configuration of every pose.
  std::vector<Eigen::VectorXd> qs;
  Eigen::VectorXd prev = seed;
  for (size_t i = 0; i < poses.size(); ++i) {
    const TransitPose& p = poses[i];
    const std::string where = "motion '" + name + "' pose " + std::to_string(i) +
                              (p.name.empty() ? "" : " ('" + p.name + "')");
    Eigen::VectorXd q(n);
    if (p.cartesian) {
      const Pose target{p.xyz_mm * 1e-3, QuatFromRpy(p.rpy_deg.x() * kDeg, p.rpy_deg.y() * kDeg, p.rpy_deg.z() * kDeg)};
      if (!SolveIk(robot, tool, target, prev, &q)) {
        std::ostringstream os;
        os << where << ": unreachable (xyz_mm " << p.xyz_mm.transpose() << ", rpy_deg " << p.rpy_deg.transpose() << ")";
        throw std::runtime_error(os.str());
      }
    } else {
      if (p.joints_deg.size() != n)
        throw std::runtime_error(where + ": " + std::to_string(p.joints_deg.size()) + " joint values, robot has " +
                                 std::to_string(n));
      q = p.joints_deg * kDeg;
    }
    robot.CheckLimits(q, where);
    qs.push_back(q);
    prev = q;
  }
  // Piecewise schedule: dwell at pose i, then move i -> i+1 in time T_i.
  struct Piece {
    double t0, duration;
    Eigen::VectorXd from, to;
    bool move;
  };
  std::vector<Piece> pieces;
  std::vector<PoseVisit> visits;
  double t = 0;
  for (size_t i = 0; i < qs.size(); ++i) {
    visits.push_back({poses[i].name, t, t});
    if (poses[i].dwell_s > 0) {
      pieces.push_back({t, poses[i].dwell_s, qs[i], qs[i], false});
      t += poses[i].dwell_s;
      visits.back().leave = t;
    }
    if (i + 1 == qs.size()) break;
    // Trapezoid: accelerate for f T, cruise, decelerate for f T. Peak speed |d| / ((1 - f) T) and
    // acceleration |d| / (f (1 - f) T^2) must stay within each joint's limits.
    double T = 0;
    for (int d = 0; d < n; ++d) {
      const double delta = std::abs(qs[i + 1][d] - qs[i][d]);
      T = std::max({T, delta / (limits.max_velocity[d] * (1 - f)),
                    std::sqrt(delta / (limits.max_acceleration[d] * f * (1 - f)))});
    }
    // A move shorter than a step takes one step (slower, so within the limits): else it could fall
    // between two samples and be skipped.
    if (T > 0) T = std::max(T, dt);
    if (T > 0) {
      pieces.push_back({t, T, qs[i], qs[i + 1], true});
      t += T;
    }
  }
  auto profile = [f](double u) {  // normalised trapezoid position, u in [0, 1]
    const double vp = 1.0 / (1.0 - f);
    const double a = vp / f;
    if (u < f) return 0.5 * a * u * u;
    if (u < 1 - f) return 0.5 * a * f * f + vp * (u - f);
    const double r = 1 - u;
    return 1.0 - 0.5 * a * r * r;
  };
  Motion m;
  m.name = name;
  m.dt = dt;
  m.visits = std::move(visits);
  // Sample k at k dt, the last at or after t (where the last pose holds): the motion always
  // reaches its last pose, however coarse dt.
  const double num_samples = std::ceil(t / dt - 1e-9) + 1;
  if (!(num_samples <= static_cast<double>(kMaxMotionSamplesOfAnyMotion))) {
    std::ostringstream os;
    os << "motion '" << name << "': " << t << " s (the dwells dwell_s and the moves at the velocity and acceleration "
       << "limits) at the step dt_s = " << dt << " s is " << num_samples << " samples, more than the limit "
       << kMaxMotionSamplesOfAnyMotion;
    throw std::runtime_error(os.str());
  }
  const int samples = static_cast<int>(num_samples);
  size_t pi = 0;
  for (int k = 0; k < samples; ++k) {
    const double tk = k * dt;
    while (pi + 1 < pieces.size() && tk >= pieces[pi].t0 + pieces[pi].duration) ++pi;
    if (pieces.empty()) {
      m.q.push_back(qs.front());
      continue;
    }
    const Piece& p = pieces[pi];
    const double u = std::clamp((tk - p.t0) / p.duration, 0.0, 1.0);
    m.q.push_back(p.move ? Eigen::VectorXd(p.from + profile(u) * (p.to - p.from)) : p.from);
  }
  if (m.q.size() < 2) m.q.push_back(m.q.back());
  return m;
}

std::vector<TransitPose> PickAndPlacePoses(const Eigen::VectorXd& start_deg, double yaw_deg, double dwell_s) {
  TransitPose start;
  start.name = "start";
  start.joints_deg = start_deg;
  start.dwell_s = dwell_s;
  TransitPose pick;
  pick.name = "pick";
  pick.cartesian = true;
  pick.xyz_mm = Vec3(500, 0, 170);
  pick.rpy_deg = Vec3(180, 0, 0);
  pick.dwell_s = dwell_s;
  TransitPose place = pick;
  place.name = "place";
  place.xyz_mm = Vec3(400, 400, 170);
  place.rpy_deg = Vec3(180, 0, yaw_deg);
  // Sec. 3.2: from the initial pose to the pick pose, then through the place pose back to the
  // initial pose.
  return {start, pick, place, start};
}

}  // namespace cablepath
