#include "calibrate/sag.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "cable/cable.h"
#include "calibrate/root.h"
#include "calibrate/table.h"

namespace cablepath {
namespace {

std::string Mm(double metres) {
  std::ostringstream os;
  os << metres * 1e3;
  return os.str();
}

// Sub-segments of a cantilever `length` long, or 0 when it is not a whole number of pitches from 2
// to the scenario's 10 000 of a segment (each row's chain is built and solved: a 1e-9 mm pitch
// once ran out of memory).
int SubSegments(double length, double pitch) {
  const double n = length / pitch;
  if (!(std::abs(n - std::round(n)) <= 1e-6 * std::max(1.0, n)) || std::round(n) < 2 ||
      std::round(n) > kMaxSubSegmentsPerSegment)
    return 0;
  return static_cast<int>(std::lround(n));
}

}  // namespace

SagTable ReadSagCsv(const std::string& path) {
  const CsvTable t = ReadCsv(path);
  const int cl = t.Column("length_mm"), cd = t.Column("drop_mm");
  SagTable out;
  out.file = path;
  for (const CsvTable::Row& r : t.rows) {
    const double length_mm = t.Number(r, cl), drop_mm = t.Number(r, cd);
    if (!(length_mm > 0)) throw std::runtime_error(t.Where(r) + ", column length_mm: must be > 0, got " + r.cells[cl]);
    // No drop at all is no measure of the bending stiffness (it would take an infinite one).
    if (!(drop_mm > 0))
      throw std::runtime_error(t.Where(r) + ", column drop_mm: must be > 0 (downwards), got " + r.cells[cd]);
    if (drop_mm > length_mm)
      throw std::runtime_error(t.Where(r) + ", column drop_mm: " + r.cells[cd] + " is larger than the length " +
                               r.cells[cl] + " (a cable cannot drop further)");
    out.rows.push_back({length_mm * 1e-3, drop_mm * 1e-3, r.line});
  }
  if (out.rows.size() < 2)
    throw std::runtime_error("file '" + path + "': " + std::to_string(out.rows.size()) +
                             " rows, at least 2 measurements are needed");
  return out;
}

EquilibriumOptions SagOptions::TightEquilibrium() {
  EquilibriumOptions o;
  // 1e-9 N is 1/400000 of a 5 mm sub-segment's weight at 0.08 kg/m, and no point moving more than
  // 1e-11 m in the last step: the drop is then converged far below the root find's resolution
  // (tests/calibrate/sag_test.cpp, StaticSolveIsConvergedBelowTheRootFindsResolution).
  o.force_tolerance = 1e-9;
  o.move_tolerance = 1e-11;
  // Measured: with pseudo-steps up to 0.5 s the solve of a heavy cantilever (w L^3 / EI above
  // about 10) alternates between accepted and retried steps a few micrometres from its
  // equilibrium and does not converge; up to 0.1 s it converges in 5 to 110 steps over
  // w L^3 / EI from 1e-3 to 100 and L from 100 to 300 mm. ChainCantileverDrop retries with
  // shorter steps where even that fails (short, very soft cantilevers).
  o.max_step = 0.1;
  o.max_iterations = 800;
  o.max_time = 1e4;
  return o;
}

void SagOptions::Validate() const {
  auto bad = [](const char* name, double v, const char* why) {
    std::ostringstream os;
    os << "invalid sag option " << name << " = " << v << " (" << why << ")";
    throw std::invalid_argument(os.str());
  };
  if (!(std::isfinite(pitch) && pitch > 0)) bad("pitch [m]", pitch, "must be > 0");
  if (!(std::isfinite(mass_per_length) && mass_per_length > 0))
    bad("mass_per_length [kg/m]", mass_per_length, "must be > 0");
  if (!(std::isfinite(gravity) && gravity > 0)) bad("gravity [m/s^2]", gravity, "must be > 0");
  if (!(std::isfinite(min_load_ratio) && min_load_ratio > 0)) bad("min_load_ratio", min_load_ratio, "must be > 0");
  if (!(std::isfinite(max_load_ratio) && max_load_ratio > min_load_ratio))
    bad("max_load_ratio", max_load_ratio, "must be > min_load_ratio");
  if (!(std::isfinite(tolerance) && tolerance > 0 && tolerance < 0.1))
    bad("tolerance", tolerance, "must be in (0, 0.1)");
  equilibrium.Validate();
}

double ChainCantileverDrop(const CableProperties& props, double length, double gravity,
                           const EquilibriumOptions& options) {
  const int s = SubSegments(length, props.pitch);
  if (s == 0) {
    std::ostringstream os;
    os << "cantilever length " << length << " m is not a whole number (>= 2) of pitches " << props.pitch << " m";
    throw std::invalid_argument(os.str());
  }
  const Cable c = Cable::Cantilever(props, s, Vec3(0, 0, -gravity));
  ChainWorkspace ws(c.model());
  ChainState state;
  EquilibriumReport rep;
  // From the straight cable; where the solve does not converge, again from straight with the
  // largest pseudo-step cut to a third, then a tenth (a cantilever's equilibrium is unique).
  for (const double cut : {1.0, 1.0 / 3.0, 0.1}) {
    EquilibriumOptions o = options;
    o.max_step = std::max(options.max_step * cut, o.first_step);
    state = ChainState::AtRest(c.StraightPoses(Pose{}));
    rep = Equilibrate(c.model(), state, o, ws);
    if (rep.converged && state.status.ok()) break;
  }
  if (!state.status.ok() || !rep.converged) {
    std::ostringstream os;
    os << "static solve of a " << length * 1e3 << " mm cantilever with kappa_theta " << props.stiffness_bend
       << " N m/rad did not converge (" << rep.iterations << " steps, residual " << rep.residual_force << " N"
       << (state.status.ok() ? "" : ", " + state.status.message) << ")";
    throw std::runtime_error(os.str());
  }
  const int last = c.BodyOf(s - 1);
  const Vec3 tip = state.p[last] + state.q[last] * Vec3(0.5 * props.pitch, 0, 0);
  return -tip.z();
}

SagResult IdentifyBendStiffness(const SagTable& table, const SagOptions& options) {
  options.Validate();
  SagResult res;
  CableProperties props;
  props.pitch = options.pitch;
  props.cylinder_length = std::min(props.cylinder_length, 0.7 * options.pitch);
  props.mass_per_length = options.mass_per_length;
  const double w = options.mass_per_length * options.gravity;  // N/m
  auto where = [&](const SagRow& r) {
    return "file '" + table.file + "' line " + std::to_string(r.line) + " (length_mm " + Mm(r.length) + ", drop_mm " +
           Mm(r.drop) + ")";
  };
  // The chain's drop at kappa_theta = exp(u), for one row.
  auto drop_at = [&](const SagRow& r, double u) {
    CableProperties p = props;
    p.stiffness_bend = std::exp(u);
    ++res.solves;
    try {
      return ChainCantileverDrop(p, r.length, options.gravity, options.equilibrium);
    } catch (const std::runtime_error& e) {
      throw std::runtime_error(where(r) + ": " + e.what());
    }
  };
  for (const SagRow& r : table.rows) {
    if (SubSegments(r.length, options.pitch) == 0)
      throw std::runtime_error(where(r) + ": the length is not a whole number from 2 to 10 000 of sub-segments of " +
                               Mm(options.pitch) + " mm (--segment-mm)");
  }
  // Per row: the root of ln(drop(kappa)) - ln(d) in u = ln(kappa). The drop falls monotonically
  // with kappa; in log-log it is nearly a straight line (drop ~ 1/kappa for small deflections),
  // which the secant and inverse quadratic steps of Brent's method take in a few evaluations.
  for (const SagRow& r : table.rows) {
    // u = ln(kappa). Start from the small-deflection cantilever, d = w L^4 / (8 EI) (a large
    // deflection needs a softer cable for the same drop), and widen by factors of 2 until the
    // drop is bracketed, within the load ratios w L^3 / (kappa l_ss) of the options.
    const double ratio_scale = w * r.length * r.length * r.length / options.pitch;  // kappa at w L^3 / EI = 1
    const double u_soft_end = std::log(ratio_scale / options.max_load_ratio);
    const double u_stiff_end = std::log(ratio_scale / options.min_load_ratio);
    const double u0 = std::clamp(std::log(ratio_scale * r.length / (8.0 * std::max(r.drop, 1e-300))), u_soft_end,
                                 u_stiff_end);
    const double log_d = std::log(r.drop);
    auto f = [&](double u) { return std::log(drop_at(r, u)) - log_d; };
    double u_a = u0, f_a = f(u_a);  // f > 0: the drop is too large, the cable too soft
    double u_b = u_a, f_b = f_a;
    const double widen = std::log(2.0);
    auto unreachable = [&](double u_end, double drop_end) {
      std::ostringstream os;
      os << where(r) << ": unreachable: kappa_theta " << (f_a > 0 ? "up to " : "down to ") << std::exp(u_end)
         << " N m/rad (w L^3 / EI = " << ratio_scale / std::exp(u_end) << ") gives a drop of " << drop_end * 1e3
         << " mm at this length and mass per metre";
      throw std::runtime_error(os.str());
    };
    if (f_a > 0) {  // too soft: stiffen until the drop is smaller than measured
      while (f_b > 0) {
        if (u_b >= u_stiff_end) unreachable(u_b, std::exp(f_b + log_d));
        u_a = u_b, f_a = f_b;
        u_b = std::min(u_b + widen, u_stiff_end);
        f_b = f(u_b);
      }
    } else {  // too stiff: soften until the drop is larger
      while (f_a <= 0) {
        if (f_a == 0) break;
        if (u_a <= u_soft_end) unreachable(u_a, std::exp(f_a + log_d));
        u_b = u_a, f_b = f_a;
        u_a = std::max(u_a - widen, u_soft_end);
        f_a = f(u_a);
      }
    }
    const double u = FindRootBrent(f, u_a, u_b, f_a, f_b, options.tolerance, 200);
    res.rows.push_back({r, std::exp(u), 0.0, 0.0});
  }
  double sum = 0.0;
  for (const SagRowResult& r : res.rows) sum += r.stiffness;
  res.mean = sum / static_cast<double>(res.rows.size());

  // Least squares: S(u) = sum r_i(u)^2 with r_i = drop_i(exp u) - d_i. Every r_i falls with u and
  // is zero at the row's own u_i, so below min u_i all r_i >= 0 and S falls, above max u_i all
  // r_i <= 0 and S rises: the minimum lies in [min u_i, max u_i], where the root of
  // S'(u) / 2 = sum r_i r_i' is found (r_i' by central differences of step h in u).
  double u_lo = std::numeric_limits<double>::infinity(), u_hi = -u_lo;
  for (const SagRowResult& r : res.rows) {
    u_lo = std::min(u_lo, std::log(r.stiffness));
    u_hi = std::max(u_hi, std::log(r.stiffness));
  }
  const double h = 1e-4;
  auto gradient = [&](double u) {
    double g = 0.0;
    for (const SagRowResult& r : res.rows) {
      const double ri = drop_at(r.row, u) - r.row.drop;
      const double dri = (drop_at(r.row, u + h) - drop_at(r.row, u - h)) / (2 * h);
      g += ri * dri;
    }
    return g;
  };
  double u_fit = u_lo;
  if (u_hi - u_lo > options.tolerance) {
    const double g_lo = gradient(u_lo), g_hi = gradient(u_hi);
    if (g_lo < 0 && g_hi > 0) {
      u_fit = FindRootBrent(gradient, u_lo, u_hi, g_lo, g_hi, options.tolerance, 200);
    } else {
      // Only when the bracket is so narrow that the differences' error decides the signs.
      u_fit = std::abs(g_lo) < std::abs(g_hi) ? u_lo : u_hi;
    }
  }
  res.fit = std::exp(u_fit);
  double ss_fit = 0.0, ss_mean = 0.0;
  for (SagRowResult& r : res.rows) {
    r.residual_fit = drop_at(r.row, u_fit) - r.row.drop;
    r.residual_mean = drop_at(r.row, std::log(res.mean)) - r.row.drop;
    ss_fit += r.residual_fit * r.residual_fit;
    ss_mean += r.residual_mean * r.residual_mean;
  }
  res.rms_fit = std::sqrt(ss_fit / static_cast<double>(res.rows.size()));
  res.rms_mean = std::sqrt(ss_mean / static_cast<double>(res.rows.size()));
  return res;
}

}  // namespace cablepath
