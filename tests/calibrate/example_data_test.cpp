// The example tables of docs/CALIBRATION.md (data/calibration/) are what their header says they
// are: regenerated here from the independent elastica and the stated line, noise and rounding.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "tests/cable/elastica_reference.h"

namespace cablepath {
namespace {

// Deterministic pseudo-noise uniform in [-amplitude, amplitude): a 64-bit LCG (Knuth's MMIX
// constants), the same generator as sag_test.cpp.
struct PseudoNoise {
  uint64_t x;
  double Next(double amplitude) {
    x = x * 6364136223846793005ULL + 1442695040888963407ULL;
    return amplitude * (2.0 * (static_cast<double>(x >> 11) / 9007199254740992.0) - 1.0);
  }
};

// The file's lines that are not comments.
std::string DataLines(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path;
  std::string line, out;
  while (std::getline(in, line))
    if (!line.empty() && line[0] != '#') out += line + "\n";
  return out;
}

TEST(ExampleData, SagTableIsTheElasticaWithOneMillimetreOfNoiseReadToHalfAMillimetre) {
  // EI = kappa_theta l_ss = 7.1e-2 N m/rad x 5 mm, 0.08 kg/m, g = 9.8 m/s^2.
  const double ei = 7.1e-2 * 0.005, w = 0.08 * 9.8;
  PseudoNoise noise{2024};
  std::string expected = "length_mm,drop_mm\n";
  for (int length_mm = 100; length_mm <= 200; length_mm += 20) {
    const double drop = testing::ElasticaByBackwardShooting(length_mm * 1e-3, ei, w, 0.0).drop * 1e3;
    char line[64];
    std::snprintf(line, sizeof line, "%d,%.1f\n", length_mm, std::round(2.0 * (drop + noise.Next(1.0))) / 2.0);
    expected += line;
  }
  EXPECT_EQ(DataLines(std::string(CABLEPATH_SOURCE_DIR) + "/data/calibration/sag-example.csv"), expected);
}

TEST(ExampleData, TwistTableIsTheAppendixSlopeWithGaugeNoise) {
  // kappa'_phi = 2.57e-2 N m/rad (Appendix, Fig. 16), 0 to 180 deg in 15 deg steps, noise
  // uniform in +-0.5 mN m, read to 0.1 mN m.
  PseudoNoise noise{16};
  std::string expected = "angle_deg,moment_nm\n";
  for (int deg = 0; deg <= 180; deg += 15) {
    const double m = 2.57e-2 * deg * M_PI / 180.0 + noise.Next(5e-4);
    char line[64];
    std::snprintf(line, sizeof line, "%d,%.4f\n", deg, std::round(m * 1e4) / 1e4);
    expected += line;
  }
  EXPECT_EQ(DataLines(std::string(CABLEPATH_SOURCE_DIR) + "/data/calibration/twist-example.csv"), expected);
}

}  // namespace
}  // namespace cablepath
