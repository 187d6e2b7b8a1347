// cablepath calibrate: the bending stiffness kappa_theta (= kappa_psi) of a virtual joint from the
// sag of a horizontally clamped cable (paper, Appendix, Fig. 13 and Table 2).
//
// For every measured (length, drop) the chain of cable/cable.h is built as a cantilever of
// length / pitch sub-segments (the clamp face at the clamp, the tip the far end of the last
// sub-segment, sub-segment mass = mass per metre x pitch, gravity 9.8 m/s^2), its static
// equilibrium is solved (engine/equilibrium.h), and kappa_theta is varied until the simulated
// drop equals the measured one (the Appendix's "repeated ... until the difference ... reduced to
// zero", here a bracketed root find). The paper takes the mean over the lengths; a least-squares
// fit over all rows is reported beside it. docs/CALIBRATION.md.
#pragma once

#include <string>
#include <vector>

#include "cable/properties.h"
#include "engine/equilibrium.h"

namespace cablepath {

// One measurement: SI inside; the CSV's columns are length_mm, drop_mm.
struct SagRow {
  double length = 0.0;  // m, free length from the clamp face
  double drop = 0.0;    // m, vertical drop of the free end, positive downwards
  int line = 0;         // line in the file, for errors
};

struct SagTable {
  std::string file;
  std::vector<SagRow> rows;
};

// Reads columns length_mm and drop_mm (others are ignored). Throws std::runtime_error naming the
// file, line, column and value for a non-numeric cell, a length <= 0, a negative drop or a drop
// larger than the length; and naming the file for fewer than 2 rows.
SagTable ReadSagCsv(const std::string& path);

struct SagOptions {
  double pitch = 0.005;           // m, sub-segment pitch l_ss; every length must be a multiple
  double mass_per_length = 0.08;  // kg/m
  double gravity = 9.8;           // m/s^2 (the Appendix's)
  // The range the root find may search, as w L^3 / EI (w = mass per metre x g,
  // EI = kappa_theta l_ss): from a nearly straight cable (drop L / 8000) to one hanging nearly
  // down (drop 0.94 L). A drop outside what that range gives is unreachable.
  double min_load_ratio = 1e-3;
  double max_load_ratio = 1e2;
  double tolerance = 1e-9;  // relative, on kappa_theta: the root find stops below this
  // Static solve of each cantilever, tighter than the simulation's start state (the drop must
  // be converged well below the root find's resolution).
  EquilibriumOptions equilibrium = TightEquilibrium();
  // Throws std::invalid_argument naming the field and value.
  void Validate() const;
  static EquilibriumOptions TightEquilibrium();
};

// The chain's static tip drop (m, positive downwards) of a cantilever of `length` (m, a multiple
// of props.pitch) under gravity `gravity` (m/s^2). Throws std::invalid_argument for a length that
// is not a multiple of the pitch and std::runtime_error if the static solve does not converge.
double ChainCantileverDrop(const CableProperties& props, double length, double gravity,
                           const EquilibriumOptions& options = SagOptions::TightEquilibrium());

struct SagRowResult {
  SagRow row;
  double stiffness = 0.0;      // N m/rad, kappa_theta whose simulated drop is this row's drop
  double residual_fit = 0.0;   // m, simulated drop at the fitted kappa minus the measured drop
  double residual_mean = 0.0;  // m, the same at the mean kappa
};

struct SagResult {
  std::vector<SagRowResult> rows;
  double mean = 0.0;      // N m/rad, mean of the rows' kappa_theta (the paper's choice)
  double fit = 0.0;       // N m/rad, least squares: minimises sum (drop_i(kappa) - d_i)^2
  double rms_fit = 0.0;   // m, root mean square of the residuals at the fit
  double rms_mean = 0.0;  // m, the same at the mean
  int solves = 0;         // static cantilever solves used
};

// Identifies kappa_theta from the table. Throws std::invalid_argument for invalid options and
// std::runtime_error naming the file and line of a row whose length is not a multiple of the
// pitch, or whose drop no kappa_theta in the bracket reaches (with the drops the bracket spans).
SagResult IdentifyBendStiffness(const SagTable& table, const SagOptions& options);

}  // namespace cablepath
