// cablepath calibrate: markers on the cable, to validate a simulated cable against the installed
// one (paper, Sec. 4): where the simulation puts points of the cable at chosen poses
// (`cablepath simulate` writes them to markers.csv), and the position error of each against a
// measured file (`cablepath compare-markers`). docs/CALIBRATION.md.
#pragma once

#include <string>
#include <vector>

#include "cable/cable.h"

namespace cablepath {

// A point of the cable: on the axis of the cable at arc length `arc` from the start of segment
// `segment` (its first guide's clamp face), 0 <= arc <= the segment's length.
struct MarkerSpec {
  std::string name;
  int segment = 0;   // index of the segment (C_n in cable order)
  double arc = 0.0;  // m
};

// One marker per segment at its middle (arc = S l_ss / 2), named "<segment>_mid".
std::vector<MarkerSpec> DefaultMarkers(const std::vector<std::string>& segment_names,
                                       const std::vector<int>& sub_segments, double pitch);

// World position (m) of a marker: the point of the sub-segment that holds that arc length, on
// its axis, as the rigid sub-segment carries it (its centre plus (arc - its centre's arc) along
// its x-axis). Throws std::invalid_argument for a segment or arc outside the cable.
Vec3 MarkerPosition(const Cable& cable, const ChainState& state, const MarkerSpec& marker);

// A marker's position at a pose: a row of markers.csv (simulated) or of a measured file.
struct MarkerSample {
  std::string pose;  // the pose's label (a transit pose's name, "A..B", or "<t>s")
  std::string marker;
  Vec3 p = Vec3::Zero();  // m
  int line = 0;           // line in the file
};

// The header of markers.csv: pose,time_s,marker,segment,arc_mm,x_mm,y_mm,z_mm.
std::string MarkerCsvHeader();
// One row of markers.csv (with its newline).
std::string MarkerCsvRow(const std::string& pose, double time, const MarkerSpec& marker,
                         const std::string& segment_name, const Vec3& p_W);

// Reads a markers file: columns pose, marker, x_mm, y_mm, z_mm (others, such as markers.csv's
// time_s, segment and arc_mm, are ignored). Throws std::runtime_error naming the file, line,
// column and value for a non-numeric coordinate or an empty name, the two lines of a marker given
// twice at one pose, and the file when it has no rows.
std::vector<MarkerSample> ReadMarkerCsv(const std::string& path);

struct MarkerPair {
  std::string pose, marker;
  Vec3 simulated = Vec3::Zero(), measured = Vec3::Zero();  // m
  double error = 0.0;                                      // m, |simulated - measured|
};

struct PoseErrors {
  std::string pose;
  int count = 0;      // markers matched at this pose
  double mean = 0.0;  // m
  double max = 0.0;   // m
  std::string max_marker;
};

struct MarkerComparison {
  std::vector<std::string> poses;     // in the simulated file's order (then measured-only poses)
  std::vector<std::string> markers;   // likewise
  std::vector<MarkerPair> pairs;      // matched by (pose, marker), in the simulated file's order
  std::vector<PoseErrors> per_pose;   // one per pose with at least one match, in `poses` order
  std::vector<MarkerSample> missing;  // simulated, not in the measured file
  std::vector<MarkerSample> extra;    // measured, not in the simulated file
  double mean = 0.0, max = 0.0;       // m, over all pairs
};

// Matches the two files' rows by (pose, marker). Throws std::runtime_error when no row matches
// (naming both files and a sample of each one's keys).
MarkerComparison CompareMarkers(const std::vector<MarkerSample>& simulated, const std::string& simulated_file,
                                const std::vector<MarkerSample>& measured, const std::string& measured_file);

}  // namespace cablepath
