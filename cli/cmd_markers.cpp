// `cablepath compare-markers SIMULATED.csv MEASURED.csv [--json]`: the position error of every
// marker at every pose, simulated against measured (paper, Sec. 4), with the per-pose mean and
// maximum (docs/CALIBRATION.md).
#include <cstdio>
#include <iostream>

#include <nlohmann/json.hpp>

#include "calibrate/markers.h"
#include "cli/commands.h"
#include "cli/parse.h"

namespace cablepath::cli {

int CompareMarkers(const std::vector<std::string>& argv) {
  const std::string usage = "usage: cablepath compare-markers SIMULATED.csv MEASURED.csv [--json]";
  CLI::App app(
      "Each marker's position error [mm] between a simulated markers.csv (from `cablepath simulate`) and a measured "
      "file (columns pose, marker, x_mm, y_mm, z_mm), matched by pose and marker name, with each pose's mean and "
      "maximum.\n" +
          usage,
      "cablepath compare-markers");
  std::vector<std::string> positional;
  bool json = false;
  app.add_option("files", positional, "SIMULATED.csv MEASURED.csv");
  app.add_flag("--json", json, "JSON instead of the table");
  if (const int rc = Parse(app, argv, usage); rc >= 0) return rc;
  if (positional.size() != 2) throw std::invalid_argument(usage);
  const std::vector<MarkerSample> sim = ReadMarkerCsv(positional[0]);
  const std::vector<MarkerSample> meas = ReadMarkerCsv(positional[1]);
  const MarkerComparison c = CompareMarkers(sim, positional[0], meas, positional[1]);

  if (json) {
    auto mm = [](const Vec3& p) { return nlohmann::ordered_json::array({p.x() * 1e3, p.y() * 1e3, p.z() * 1e3}); };
    nlohmann::ordered_json j;
    j["simulated"] = positional[0];
    j["measured"] = positional[1];
    j["pairs"] = nlohmann::ordered_json::array();
    for (const MarkerPair& p : c.pairs)
      j["pairs"].push_back({{"pose", p.pose},
                            {"marker", p.marker},
                            {"error_mm", p.error * 1e3},
                            {"simulated_mm", mm(p.simulated)},
                            {"measured_mm", mm(p.measured)}});
    j["per_pose"] = nlohmann::ordered_json::array();
    for (const PoseErrors& e : c.per_pose)
      j["per_pose"].push_back({{"pose", e.pose},
                               {"markers", e.count},
                               {"mean_error_mm", e.mean * 1e3},
                               {"max_error_mm", e.max * 1e3},
                               {"max_marker", e.max_marker}});
    j["mean_error_mm"] = c.mean * 1e3;
    j["max_error_mm"] = c.max * 1e3;
    auto keys = [](const std::vector<MarkerSample>& v) {
      nlohmann::ordered_json a = nlohmann::ordered_json::array();
      for (const MarkerSample& s : v) a.push_back({{"pose", s.pose}, {"marker", s.marker}, {"line", s.line}});
      return a;
    };
    j["missing_from_measured"] = keys(c.missing);
    j["not_simulated"] = keys(c.extra);
    std::cout << j.dump(2) << "\n";
    return 0;
  }

  // Table 1's layout: a row per marker, a column per pose, then each pose's mean and maximum.
  std::printf("marker position error [mm]: %s (simulated) against %s (measured)\n", positional[0].c_str(),
              positional[1].c_str());
  std::vector<std::string> poses;
  for (const PoseErrors& e : c.per_pose) poses.push_back(e.pose);
  std::printf("  %-16s", "marker");
  for (const std::string& p : poses) std::printf(" %14s", p.c_str());
  std::printf("\n");
  for (const std::string& m : c.markers) {
    bool any = false;
    for (const MarkerPair& p : c.pairs) any = any || p.marker == m;
    if (!any) continue;
    std::printf("  %-16s", m.c_str());
    for (const std::string& pose : poses) {
      const MarkerPair* found = nullptr;
      for (const MarkerPair& p : c.pairs)
        if (p.marker == m && p.pose == pose) found = &p;
      if (found)
        std::printf(" %14.2f", found->error * 1e3);
      else
        std::printf(" %14s", "-");
    }
    std::printf("\n");
  }
  std::printf("  %-16s", "mean");
  for (const PoseErrors& e : c.per_pose) std::printf(" %14.2f", e.mean * 1e3);
  std::printf("\n  %-16s", "max");
  for (const PoseErrors& e : c.per_pose) std::printf(" %14.2f", e.max * 1e3);
  std::printf("\n  all %zu pairs: mean %.2f mm, max %.2f mm\n", c.pairs.size(), c.mean * 1e3, c.max * 1e3);
  for (const MarkerSample& s : c.missing)
    std::printf("  not measured: %s at %s (%s line %d)\n", s.marker.c_str(), s.pose.c_str(), positional[0].c_str(),
                s.line);
  for (const MarkerSample& s : c.extra)
    std::printf("  not simulated: %s at %s (%s line %d)\n", s.marker.c_str(), s.pose.c_str(), positional[1].c_str(),
                s.line);
  return 0;
}

}  // namespace cablepath::cli
