#include "calibrate/markers.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>
#include <stdexcept>

#include "calibrate/table.h"

namespace cablepath {

std::vector<MarkerSpec> DefaultMarkers(const std::vector<std::string>& segment_names,
                                       const std::vector<int>& sub_segments, double pitch) {
  std::vector<MarkerSpec> out;
  for (size_t m = 0; m < segment_names.size() && m < sub_segments.size(); ++m)
    out.push_back({segment_names[m] + "_mid", static_cast<int>(m), 0.5 * sub_segments[m] * pitch});
  return out;
}

Vec3 MarkerPosition(const Cable& cable, const ChainState& state, const MarkerSpec& marker) {
  if (marker.segment < 0 || marker.segment >= cable.num_segments())
    throw std::invalid_argument("marker '" + marker.name + "': segment " + std::to_string(marker.segment) +
                                " not in the cable (" + std::to_string(cable.num_segments()) + " segments)");
  const int s = cable.segment_sizes()[marker.segment];
  const double h = cable.properties().pitch;
  if (!(marker.arc >= 0 && marker.arc <= s * h * (1 + 1e-12))) {
    std::ostringstream os;
    os << "marker '" << marker.name << "': arc " << marker.arc * 1e3 << " mm outside its segment (0 to " << s * h * 1e3
       << " mm)";
    throw std::invalid_argument(os.str());
  }
  int first = 0;  // first sub-segment of the segment, over the whole cable
  for (int m = 0; m < marker.segment; ++m) first += cable.segment_sizes()[m];
  const int k = std::min(static_cast<int>(std::floor(marker.arc / h)), s - 1);
  const int b = cable.BodyOf(first + k);
  return state.p[b] + state.q[b] * Vec3(marker.arc - (k + 0.5) * h, 0, 0);
}

std::string MarkerCsvHeader() { return "pose,time_s,marker,segment,arc_mm,x_mm,y_mm,z_mm\n"; }

std::string MarkerCsvRow(const std::string& pose, double time, const MarkerSpec& marker,
                         const std::string& segment_name, const Vec3& p_W) {
  char line[160];
  std::snprintf(line, sizeof line, ",%.6f,", time);
  std::string out = pose + line + marker.name + "," + segment_name;
  std::snprintf(line, sizeof line, ",%.6g,%.6f,%.6f,%.6f\n", marker.arc * 1e3, p_W.x() * 1e3, p_W.y() * 1e3,
                p_W.z() * 1e3);
  return out + line;
}

std::vector<MarkerSample> ReadMarkerCsv(const std::string& path) {
  const CsvTable t = ReadCsv(path);
  const int cp = t.Column("pose"), cm = t.Column("marker");
  const int cx = t.Column("x_mm"), cy = t.Column("y_mm"), cz = t.Column("z_mm");
  std::vector<MarkerSample> out;
  std::map<std::pair<std::string, std::string>, int> seen;  // (pose, marker) -> line
  for (const CsvTable::Row& r : t.rows) {
    MarkerSample s;
    s.pose = r.cells[cp];
    s.marker = r.cells[cm];
    if (s.pose.empty()) throw std::runtime_error(t.Where(r) + ", column pose: empty");
    if (s.marker.empty()) throw std::runtime_error(t.Where(r) + ", column marker: empty");
    s.p = Vec3(t.Number(r, cx), t.Number(r, cy), t.Number(r, cz)) * 1e-3;
    s.line = r.line;
    const auto [it, fresh] = seen.emplace(std::make_pair(s.pose, s.marker), r.line);
    if (!fresh)
      throw std::runtime_error(t.Where(r) + ": marker '" + s.marker + "' at pose '" + s.pose +
                               "' given twice (also line " + std::to_string(it->second) + ")");
    out.push_back(s);
  }
  if (out.empty()) throw std::runtime_error("file '" + path + "': no rows");
  return out;
}

MarkerComparison CompareMarkers(const std::vector<MarkerSample>& simulated, const std::string& simulated_file,
                                const std::vector<MarkerSample>& measured, const std::string& measured_file) {
  MarkerComparison c;
  auto add_unique = [](std::vector<std::string>& v, const std::string& s) {
    if (std::find(v.begin(), v.end(), s) == v.end()) v.push_back(s);
  };
  for (const MarkerSample& s : simulated) add_unique(c.poses, s.pose), add_unique(c.markers, s.marker);
  for (const MarkerSample& s : measured) add_unique(c.poses, s.pose), add_unique(c.markers, s.marker);
  std::map<std::pair<std::string, std::string>, const MarkerSample*> by_key;
  for (const MarkerSample& s : measured) by_key[{s.pose, s.marker}] = &s;
  std::map<std::pair<std::string, std::string>, bool> matched;
  for (const MarkerSample& s : simulated) {
    const auto it = by_key.find({s.pose, s.marker});
    if (it == by_key.end()) {
      c.missing.push_back(s);
      continue;
    }
    matched[it->first] = true;
    // hypot: the distance of coordinates as large as 1e200 m without squaring them to infinity.
    const Vec3 d = s.p - it->second->p;
    c.pairs.push_back({s.pose, s.marker, s.p, it->second->p, std::hypot(d.x(), d.y(), d.z())});
  }
  for (const MarkerSample& s : measured)
    if (!matched.count({s.pose, s.marker})) c.extra.push_back(s);
  if (c.pairs.empty()) {
    auto sample = [](const std::vector<MarkerSample>& v) {
      std::string out;
      for (size_t i = 0; i < v.size() && i < 3; ++i) out += (i ? ", " : "") + v[i].marker + "@" + v[i].pose;
      return out + (v.size() > 3 ? ", ..." : "");
    };
    throw std::runtime_error("no marker of '" + measured_file + "' (" + sample(measured) + ") matches one of '" +
                             simulated_file + "' (" + sample(simulated) + ") by pose and marker name");
  }
  for (const std::string& pose : c.poses) {
    PoseErrors e;
    e.pose = pose;
    double sum = 0.0;
    for (const MarkerPair& p : c.pairs) {
      if (p.pose != pose) continue;
      ++e.count;
      sum += p.error;
      if (p.error > e.max || e.max_marker.empty()) e.max = p.error, e.max_marker = p.marker;
    }
    if (e.count == 0) continue;
    e.mean = sum / e.count;
    c.per_pose.push_back(e);
  }
  double sum = 0.0;
  for (const MarkerPair& p : c.pairs) {
    sum += p.error;
    c.max = std::max(c.max, p.error);
  }
  c.mean = sum / static_cast<double>(c.pairs.size());
  return c;
}

}  // namespace cablepath
