// cablepath calibrate: the torsional stiffness kappa_phi of a virtual joint from a twist test
// (paper, Appendix, Eq. 7 and Figs. 14-16): one end of a cable L long held in a torque gauge, the
// other turned by phi; the moment M grows as M = kappa'_phi phi. The least-squares slope is the
// whole cable's kappa'_phi; the cable's N joints act in series, kappa'_phi = kappa_phi / N.
//
// N in cablepath's chain (docs/MODEL.md, "Where the clamps sit"): a cable of S = L / l_ss
// sub-segments between two clamps has S - 1 internal joints of compliance 1 / kappa_phi and two
// clamp joints that lump half a pitch each (compliance 1 / (2 kappa_phi)), so its twist compliance
// is S / kappa_phi exactly: N = S = L / l_ss. The Appendix's 300 mm at 5 mm gives N = 60, as the
// paper counts.
#pragma once

#include <string>
#include <vector>

namespace cablepath {

struct TwistRow {
  double angle = 0.0;   // rad, twist of the turned end (the CSV's angle_deg)
  double moment = 0.0;  // N m, torsional moment at the gauge (moment_nm)
  int line = 0;
};

struct TwistTable {
  std::string file;
  std::vector<TwistRow> rows;
};

// Reads columns angle_deg and moment_nm (others are ignored); twists either way are allowed, so
// both may be negative. Throws std::runtime_error naming the file, line, column and value for a
// non-numeric cell, and naming the file for fewer than 2 rows or fewer than 2 distinct angles.
TwistTable ReadTwistCsv(const std::string& path);

// Joints N of a cable `length` long at `pitch` (both m): length / pitch. Throws
// std::invalid_argument when that is not a whole number >= 2.
int TwistJointCount(double length, double pitch);

struct TwistResult {
  double whole_cable = 0.0;  // N m/rad, kappa'_phi: the least-squares slope of M over phi
  double offset = 0.0;       // N m, the fit's intercept (the gauge's zero)
  double rms = 0.0;          // N m, root mean square of the fit's residuals
  int joints = 0;            // N
  double joint = 0.0;        // N m/rad, kappa_phi = kappa'_phi N
};

// The ordinary least-squares line M = kappa'_phi phi + offset through the rows, and
// kappa_phi = kappa'_phi N for a cable `length` long at `pitch` (m). Throws std::runtime_error
// naming the file when the slope is not positive, std::invalid_argument as TwistJointCount.
TwistResult IdentifyTwistStiffness(const TwistTable& table, double length, double pitch);

}  // namespace cablepath
