// kappa_theta from sag tables (calibrate/sag.h). The tables are made by an independent solve: the
// heavy cantilever elastica shot backwards from the free end (tests/cable/elastica_reference.h,
// not cablepath's chain nor cable/elastica.cpp), for a known EI = kappa_theta l_ss and mass.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "calibrate/sag.h"
#include "tests/cable/elastica_reference.h"

namespace cablepath {
namespace {

constexpr double kG = 9.8;
constexpr double kPitch = 0.005;
const std::vector<double> kLengths = {0.100, 0.120, 0.140, 0.160, 0.180, 0.200};  // Table 2

// The elastica's tip drop (m) for joint stiffness kappa at the pitch.
double ElasticaDrop(double length, double kappa, double mass) {
  return testing::ElasticaByBackwardShooting(length, kappa * kPitch, mass * kG, 0.0).drop;
}

SagTable ElasticaTable(double kappa, double mass, const std::vector<double>& noise = {}) {
  SagTable t;
  t.file = "elastica.csv";
  for (size_t i = 0; i < kLengths.size(); ++i)
    t.rows.push_back({kLengths[i], ElasticaDrop(kLengths[i], kappa, mass) + (noise.empty() ? 0.0 : noise[i]),
                      static_cast<int>(i + 2)});
  return t;
}

SagOptions Options(double mass) {
  SagOptions o;
  o.pitch = kPitch;
  o.mass_per_length = mass;
  o.gravity = kG;
  return o;
}

// Deterministic pseudo-noise in [-amplitude, amplitude] (a 64-bit LCG, Knuth's MMIX constants).
std::vector<double> PseudoNoise(size_t n, double amplitude, uint64_t seed) {
  std::vector<double> out;
  uint64_t x = seed;
  for (size_t i = 0; i < n; ++i) {
    x = x * 6364136223846793005ULL + 1442695040888963407ULL;
    const double u = static_cast<double>(x >> 11) / 9007199254740992.0;  // [0, 1)
    out.push_back(amplitude * (2.0 * u - 1.0));
  }
  return out;
}

TEST(ChainCantileverDrop, AgreesWithTheElasticaAtThePapersPitch) {
  // The identification rests on this: the 5 mm chain's drop against the continuum, for the
  // Appendix's kappa_theta and 0.08 kg/m (w L^3 / EI from 2.2 to 17.7), within 0.5 % of the drop.
  CableProperties p;
  p.mass_per_length = 0.08;
  p.stiffness_bend = 7.1e-2;
  for (double length : kLengths) {
    const double chain = ChainCantileverDrop(p, length, kG);
    const double ref = ElasticaDrop(length, p.stiffness_bend, p.mass_per_length);
    EXPECT_NEAR(chain, ref, 0.005 * ref) << length;
  }
}

TEST(ChainCantileverDrop, StaticSolveIsConvergedBelowTheRootFindsResolution) {
  // Ten times tighter force and move tolerances move the tip by less than 1e-9 relative.
  CableProperties p;
  p.stiffness_bend = 7.1e-2;
  EquilibriumOptions tighter = SagOptions::TightEquilibrium();
  tighter.force_tolerance *= 0.1;
  tighter.move_tolerance *= 0.1;
  for (double length : {0.1, 0.2}) {
    const double a = ChainCantileverDrop(p, length, kG);
    const double b = ChainCantileverDrop(p, length, kG, tighter);
    EXPECT_NEAR(a, b, 1e-9 * a) << length;
  }
}

struct Case {
  double kappa, mass;  // N m/rad, kg/m
};

class ExactTable : public ::testing::TestWithParam<Case> {};

TEST_P(ExactTable, RecoversKappaWithinHalfPercent) {
  const Case c = GetParam();
  const SagResult r = IdentifyBendStiffness(ElasticaTable(c.kappa, c.mass), Options(c.mass));
  ASSERT_EQ(r.rows.size(), kLengths.size());
  for (const SagRowResult& row : r.rows) {
    EXPECT_NEAR(row.stiffness, c.kappa, 0.005 * c.kappa) << row.row.length;
    // At the fit, every row's simulated drop is within 0.5 % of its (exact) drop.
    EXPECT_LT(std::abs(row.residual_fit), 0.005 * row.row.drop) << row.row.length;
  }
  EXPECT_NEAR(r.mean, c.kappa, 0.005 * c.kappa);
  EXPECT_NEAR(r.fit, c.kappa, 0.005 * c.kappa);
  std::printf("kappa %.4g, mass %.3g: fit %.6g (%+.3f %%), mean %.6g (%+.3f %%), %d static solves\n", c.kappa, c.mass,
              r.fit, 100 * (r.fit / c.kappa - 1), r.mean, 100 * (r.mean / c.kappa - 1), r.solves);
}

// The Appendix's kappa with 0.08 kg/m (large sag), and a stiffer, lighter cable (small sag).
INSTANTIATE_TEST_SUITE_P(Sag, ExactTable, ::testing::Values(Case{7.1e-2, 0.08}, Case{0.3, 0.05}));

TEST(NoisyTable, RecoversKappaWithinTheNoisesEffect) {
  // 1 mm of deterministic noise on every drop of the Appendix's cable (drops 26 to 140 mm).
  // The bound: with J_i = d drop_i / d ln(kappa) of the elastica at the true kappa (central
  // differences), noise n_i moves row i's ln(kappa) by n_i / J_i and the least-squares fit's by
  // sum J_i n_i / sum J_i^2, to first order. Each recovered value must sit at the true kappa
  // shifted by that prediction, within 0.5 % (the chain against the continuum, as above) plus
  // 10 % of the shift (second order: n / (2 d) is below 2 % here). The worst case of any noise
  // within 1 mm, 1 mm * sum |J_i| / sum J_i^2 for the fit, is printed beside it.
  const double kappa = 7.1e-2, mass = 0.08;
  const std::vector<double> noise = PseudoNoise(kLengths.size(), 1e-3, 20240521);
  const SagResult r = IdentifyBendStiffness(ElasticaTable(kappa, mass, noise), Options(mass));
  const double du = 1e-3;
  std::vector<double> jac;
  double sjn = 0.0, sjj = 0.0, sabs = 0.0;
  for (double length : kLengths) {
    const double j = (ElasticaDrop(length, kappa * std::exp(du), mass) -
                      ElasticaDrop(length, kappa * std::exp(-du), mass)) /
                     (2 * du);
    jac.push_back(j);
  }
  double mean_pred = 0.0;
  for (size_t i = 0; i < kLengths.size(); ++i) {
    const double shift = noise[i] / jac[i];  // predicted ln(kappa_i / kappa)
    const double got = std::log(r.rows[i].stiffness / kappa);
    EXPECT_NEAR(got, shift, 0.005 + 0.1 * std::abs(shift)) << kLengths[i];
    mean_pred += kappa * std::exp(shift) / static_cast<double>(kLengths.size());
    sjn += jac[i] * noise[i];
    sjj += jac[i] * jac[i];
    sabs += std::abs(jac[i]);
  }
  EXPECT_NEAR(r.mean / mean_pred - 1, 0.0, 0.005 + 0.1 * std::abs(mean_pred / kappa - 1));
  const double fit_shift = sjn / sjj;
  EXPECT_NEAR(std::log(r.fit / kappa), fit_shift, 0.005 + 0.1 * std::abs(fit_shift));
  const double worst = 1e-3 * sabs / sjj;
  EXPECT_LT(std::abs(std::log(r.fit / kappa)), 0.005 + 1.1 * worst);
  std::printf("noisy: fit %.5g (%+.2f %%, predicted %+.2f %%, worst case for 1 mm +-%.2f %%), mean %.5g (%+.2f %%)\n",
              r.fit, 100 * (r.fit / kappa - 1), 100 * (std::exp(fit_shift) - 1), 100 * worst, r.mean,
              100 * (r.mean / kappa - 1));
}

TEST(Unreachable, DropBeyondTheBracketNamesTheRow) {
  SagTable t;
  t.file = "sag.csv";
  t.rows = {{0.1, 0.02, 2}, {0.1, 0.0999, 3}};  // 99.9 mm of 100: no kappa in the bracket hangs that far
  try {
    IdentifyBendStiffness(t, Options(0.08));
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("file 'sag.csv' line 3 (length_mm 100, drop_mm 99.9)"), std::string::npos) << m;
    EXPECT_NE(m.find("unreachable"), std::string::npos) << m;
  }
  t.rows = {{0.1, 0.02, 2}, {0.1, 1e-6, 3}};  // 0.001 mm: stiffer than the bracket
  try {
    IdentifyBendStiffness(t, Options(0.08));
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("line 3 (length_mm 100, drop_mm 0.001): unreachable"), std::string::npos)
        << e.what();
  }
}

TEST(Unreachable, LengthNotAWholeNumberOfPitchesNamesTheRow) {
  SagTable t;
  t.file = "sag.csv";
  t.rows = {{0.1, 0.02, 2}, {0.103, 0.02, 3}};
  try {
    IdentifyBendStiffness(t, Options(0.08));
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("line 3 (length_mm 103, drop_mm 20): the length is not a whole number"),
              std::string::npos)
        << e.what();
  }
  // A pitch of 1e-9 mm: 10^11 sub-segments once ran out of memory; bounded as a segment is.
  SagOptions tiny = Options(0.08);
  tiny.pitch = 1e-12;
  t.rows = {{0.1, 0.02, 2}, {0.12, 0.03, 3}};
  try {
    IdentifyBendStiffness(t, tiny);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "line 2 (length_mm 100, drop_mm 20): the length is not a whole number from 2 to "
                  "10 000"),
              std::string::npos)
        << e.what();
  }
}

// Writes `text` to a temporary file and returns the error ReadSagCsv gives for it.
std::string SagError(const std::string& text) {
  const std::string path = (std::filesystem::temp_directory_path() / ("sag-" + std::to_string(::getpid()) + ".csv"));
  std::ofstream(path) << text;
  std::string e;
  try {
    ReadSagCsv(path);
  } catch (const std::exception& x) {
    e = x.what();
  }
  std::filesystem::remove(path);
  EXPECT_NE(e.find(path), std::string::npos) << "file not named: " << e;
  return e;
}

TEST(SagCsv, BadTablesNameFileLineColumnAndValue) {
  EXPECT_NE(SagError("length_mm,drop_mm\n100,20\n120,abc\n").find("line 3, column drop_mm: not a finite number: 'abc'"),
            std::string::npos);
  EXPECT_NE(SagError("length_mm,drop_mm\n100,20\n120,nan\n").find("line 3, column drop_mm: not a finite number: 'nan'"),
            std::string::npos);
  EXPECT_NE(SagError("length_mm,drop_mm\n100,-2\n120,30\n").find("line 2, column drop_mm: must be > 0"),
            std::string::npos);
  // No drop: once reported as "a drop of -nan mm".
  EXPECT_NE(
      SagError("length_mm,drop_mm\n100,20\n120,0\n").find("line 3, column drop_mm: must be > 0 (downwards), got 0"),
      std::string::npos);
  EXPECT_NE(SagError("length_mm,drop_mm\n-100,2\n120,30\n").find("line 2, column length_mm: must be > 0, got -100"),
            std::string::npos);
  EXPECT_NE(SagError("# a comment\nlength_mm,drop_mm\n100,20\n120,130\n")
                .find("line 4, column drop_mm: 130 is larger than the length 120"),
            std::string::npos);
  EXPECT_NE(SagError("length_mm,drop_mm\n100,20\n").find("1 rows, at least 2"), std::string::npos);
  EXPECT_NE(SagError("length_mm,sag_mm\n100,20\n120,30\n").find("no column 'drop_mm' (header: length_mm,sag_mm)"),
            std::string::npos);
  EXPECT_NE(SagError("length_mm,drop_mm\n100,20\n120\n").find("line 3: 1 cells, the header has 2"), std::string::npos);
}

TEST(SagCsv, ReadsMillimetresAsMetresSkippingCommentsAndBlankLines) {
  const std::string path = (std::filesystem::temp_directory_path() / ("sag-ok-" + std::to_string(::getpid()) + ".csv"));
  std::ofstream(path) << "# measured 2024\n\ndrop_mm, length_mm, note\n 20.5 ,100, a\r\n31,120,b\n";
  const SagTable t = ReadSagCsv(path);
  std::filesystem::remove(path);
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_DOUBLE_EQ(t.rows[0].length, 0.1);
  EXPECT_DOUBLE_EQ(t.rows[0].drop, 0.0205);
  EXPECT_EQ(t.rows[0].line, 4);
  EXPECT_DOUBLE_EQ(t.rows[1].drop, 0.031);
}

}  // namespace
}  // namespace cablepath
