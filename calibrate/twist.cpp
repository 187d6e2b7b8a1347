#include "calibrate/twist.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "cable/properties.h"
#include "calibrate/table.h"

namespace cablepath {

TwistTable ReadTwistCsv(const std::string& path) {
  const CsvTable t = ReadCsv(path);
  const int ca = t.Column("angle_deg"), cm = t.Column("moment_nm");
  TwistTable out;
  out.file = path;
  for (const CsvTable::Row& r : t.rows) out.rows.push_back({t.Number(r, ca) * M_PI / 180.0, t.Number(r, cm), r.line});
  if (out.rows.size() < 2)
    throw std::runtime_error("file '" + path + "': " + std::to_string(out.rows.size()) +
                             " rows, at least 2 measurements are needed");
  bool distinct = false;
  for (const TwistRow& r : out.rows) distinct = distinct || r.angle != out.rows.front().angle;
  if (!distinct)
    throw std::runtime_error("file '" + path + "': every row has the same angle_deg, no slope can be fitted");
  return out;
}

int TwistJointCount(double length, double pitch) {
  const double n = length / pitch;
  // At most the scenario's 10 000 sub-segments of a segment (optimize/scenario.h): beyond, N
  // overflowed an int (a 10^12 mm cable gave N = -1863462912 and a negative kappa_phi).
  if (!(std::isfinite(n) && std::abs(n - std::round(n)) <= 1e-6 * std::max(1.0, n) && std::round(n) >= 2 &&
        std::round(n) <= kMaxSubSegmentsPerSegment)) {
    std::ostringstream os;
    os << "twist test length " << length * 1e3 << " mm is not a whole number from 2 to 10 000 of sub-segments of "
       << pitch * 1e3 << " mm";
    throw std::invalid_argument(os.str());
  }
  return static_cast<int>(std::lround(n));
}

TwistResult IdentifyTwistStiffness(const TwistTable& table, double length, double pitch) {
  TwistResult r;
  r.joints = TwistJointCount(length, pitch);
  // Ordinary least squares about the means (the centred form keeps the sums well conditioned).
  const double n = static_cast<double>(table.rows.size());
  double mean_a = 0.0, mean_m = 0.0;
  for (const TwistRow& row : table.rows) {
    mean_a += row.angle / n;
    mean_m += row.moment / n;
  }
  double saa = 0.0, sam = 0.0;
  for (const TwistRow& row : table.rows) {
    saa += (row.angle - mean_a) * (row.angle - mean_a);
    sam += (row.angle - mean_a) * (row.moment - mean_m);
  }
  r.whole_cable = sam / saa;
  r.offset = mean_m - r.whole_cable * mean_a;
  if (!(r.whole_cable > 0)) {
    std::ostringstream os;
    os << "file '" << table.file << "': the moment does not grow with the twist (least-squares slope " << r.whole_cable
       << " N m/rad)";
    throw std::runtime_error(os.str());
  }
  double ss = 0.0;
  for (const TwistRow& row : table.rows) {
    const double e = row.moment - (r.whole_cable * row.angle + r.offset);
    ss += e * e;
  }
  r.rms = std::sqrt(ss / n);
  if (!std::isfinite(r.whole_cable) || !std::isfinite(r.rms)) {
    std::ostringstream os;
    os << "file '" << table.file << "': the fit overflows (least-squares slope " << r.whole_cable
       << " N m/rad): the moments are beyond what a double can square";
    throw std::runtime_error(os.str());
  }
  // Appendix: kappa'_phi = kappa_phi / N.
  r.joint = r.whole_cable * r.joints;
  return r;
}

}  // namespace cablepath
