// `cablepath calibrate`: the Appendix's identification of the joint stiffnesses from a sag table
// (kappa_theta) and a twist table (kappa_phi); prints the scenario's cable lines to paste
// (docs/CALIBRATION.md). Millimetres and degrees at this edge, SI inside.
#include <cstdio>
#include <iostream>

#include <nlohmann/json.hpp>

#include "calibrate/sag.h"
#include "calibrate/twist.h"
#include "cli/commands.h"
#include "cli/parse.h"

namespace cablepath::cli {

int Calibrate(const std::vector<std::string>& argv) {
  const std::string usage =
      "usage: cablepath calibrate --sag-csv SAG.csv --mass-per-m M [--segment-mm 5] "
      "[--twist-csv TWIST.csv --length-mm L] [--json]";
  CLI::App app(
      "The joint stiffnesses of the cable model from measurements (the paper's Appendix): kappa_theta from the "
      "drop of a horizontally clamped cable at several lengths (SAG.csv: length_mm,drop_mm), kappa_phi from a "
      "twist test of a cable L long (TWIST.csv: angle_deg,moment_nm).\n" +
          usage,
      "cablepath calibrate");
  std::string sag_csv, mass, segment, twist_csv, length;
  bool json = false;
  app.add_option("--sag-csv", sag_csv, "the sag table: columns length_mm, drop_mm (required)");
  app.add_option("--mass-per-m", mass, "the cable's mass per length [kg/m] (required)");
  app.add_option("--segment-mm", segment, "sub-segment pitch l_ss the stiffness is for [mm] (default 5)");
  app.add_option("--twist-csv", twist_csv, "the twist table: columns angle_deg, moment_nm");
  app.add_option("--length-mm", length, "length of the cable in the twist test [mm] (with --twist-csv)");
  app.add_flag("--json", json, "JSON instead of the table and the scenario lines");
  if (const int rc = Parse(app, argv, usage); rc >= 0) return rc;
  if (sag_csv.empty()) throw std::invalid_argument("missing required option --sag-csv\n" + usage);
  if (mass.empty()) throw std::invalid_argument("missing required option --mass-per-m\n" + usage);
  if (twist_csv.empty() != length.empty())
    throw std::invalid_argument("--twist-csv and --length-mm go together (the twist test's cable length)\n" + usage);
  SagOptions opt;
  opt.mass_per_length = Number("--mass-per-m", mass);
  if (!(opt.mass_per_length > 0)) throw std::invalid_argument("option --mass-per-m: must be > 0, got " + mass);
  const double pitch_mm = NumberOr("--segment-mm", segment, 5.0);
  if (!(pitch_mm > 0)) throw std::invalid_argument("option --segment-mm: must be > 0, got " + segment);
  opt.pitch = pitch_mm * 1e-3;
  double length_m = 0.0;
  if (!length.empty()) {
    length_m = Number("--length-mm", length) * 1e-3;
    if (!(length_m > 0)) throw std::invalid_argument("option --length-mm: must be > 0, got " + length);
  }

  const SagTable sag = ReadSagCsv(sag_csv);
  TwistTable twist;
  if (!twist_csv.empty()) twist = ReadTwistCsv(twist_csv);  // read both before the slow part
  const SagResult bend = IdentifyBendStiffness(sag, opt);
  TwistResult tw;
  if (!twist_csv.empty()) tw = IdentifyTwistStiffness(twist, length_m, opt.pitch);

  if (json) {
    nlohmann::ordered_json j;
    j["sag_csv"] = sag_csv;
    j["segment_mm"] = pitch_mm;
    j["mass_per_m_kg"] = opt.mass_per_length;
    j["gravity_m_s2"] = opt.gravity;
    j["bend_stiffness_nm_per_rad"] = bend.fit;
    j["bend_stiffness_mean_nm_per_rad"] = bend.mean;
    j["bend_rigidity_nm2"] = bend.fit * opt.pitch;
    j["rms_residual_mm"] = bend.rms_fit * 1e3;
    j["rms_residual_at_mean_mm"] = bend.rms_mean * 1e3;
    nlohmann::ordered_json rows = nlohmann::ordered_json::array();
    for (const SagRowResult& r : bend.rows) {
      nlohmann::ordered_json row;
      row["line"] = r.row.line;
      row["length_mm"] = r.row.length * 1e3;
      row["drop_mm"] = r.row.drop * 1e3;
      row["bend_stiffness_nm_per_rad"] = r.stiffness;
      row["residual_mm"] = r.residual_fit * 1e3;
      row["residual_at_mean_mm"] = r.residual_mean * 1e3;
      rows.push_back(row);
    }
    j["per_row"] = rows;
    j["static_solves"] = bend.solves;
    if (twist_csv.empty()) {
      j["twist_csv"] = nullptr;
      j["twist_stiffness_nm_per_rad"] = nullptr;
      j["whole_cable_twist_nm_per_rad"] = nullptr;
    } else {
      j["twist_csv"] = twist_csv;
      j["twist_length_mm"] = length_m * 1e3;
      j["joints"] = tw.joints;
      j["twist_stiffness_nm_per_rad"] = tw.joint;
      j["whole_cable_twist_nm_per_rad"] = tw.whole_cable;
      j["twist_offset_nm"] = tw.offset;
      j["twist_rms_residual_nm"] = tw.rms;
    }
    std::cout << j.dump(2) << "\n";
    return 0;
  }

  std::printf("bending stiffness from %s (%zu rows; pitch %g mm, %g kg/m, g = %g m/s^2)\n", sag_csv.c_str(),
              bend.rows.size(), pitch_mm, opt.mass_per_length, opt.gravity);
  std::printf("  %10s %10s %14s %14s %14s\n", "length_mm", "drop_mm", "kappa_theta", "residual_mm", "at_mean_mm");
  for (const SagRowResult& r : bend.rows)
    std::printf("  %10.2f %10.3f %14.4e %+14.3f %+14.3f\n", r.row.length * 1e3, r.row.drop * 1e3, r.stiffness,
                r.residual_fit * 1e3, r.residual_mean * 1e3);
  std::printf("  mean of the rows (the Appendix's choice)  %.4e N m/rad   rms residual %.3f mm\n", bend.mean,
              bend.rms_mean * 1e3);
  std::printf("  least-squares fit over all rows           %.4e N m/rad   rms residual %.3f mm\n", bend.fit,
              bend.rms_fit * 1e3);
  std::printf("  (EI = kappa_theta x pitch = %.4e N m^2; kappa_theta holds for this pitch only)\n",
              bend.fit * opt.pitch);
  if (!twist_csv.empty()) {
    std::printf("torsional stiffness from %s (%zu rows; L = %g mm)\n", twist_csv.c_str(), twist.rows.size(),
                length_m * 1e3);
    std::printf("  whole cable kappa'_phi  %.4e N m/rad (least-squares slope; offset %.3e N m, rms %.3e N m)\n",
                tw.whole_cable, tw.offset, tw.rms);
    std::printf("  N = L / pitch = %d joints: kappa_phi = kappa'_phi x N = %.4e N m/rad\n", tw.joints, tw.joint);
  }
  std::printf("scenario lines (docs/SCENARIO.md):\n");
  std::printf("cable:\n");
  std::printf("  pitch_mm: %g\n", pitch_mm);
  std::printf("  mass_per_m_kg: %g\n", opt.mass_per_length);
  std::printf("  stiffness_bend_nm_per_rad: %.4g   # least-squares fit; mean of the rows %.4g\n", bend.fit, bend.mean);
  if (!twist_csv.empty()) std::printf("  stiffness_twist_nm_per_rad: %.4g\n", tw.joint);
  return 0;
}

}  // namespace cablepath::cli
