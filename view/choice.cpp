#include "view/choice.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include "robot/parse.h"

namespace cablepath {

CableChoice PvChoice(const Scenario& sc, const std::string& arg) {
  const size_t colon = arg.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == arg.size())
    throw std::invalid_argument("--pv: expected SEGMENT:INDEX (e.g. " + sc.segments.front().name + ":0), got '" + arg +
                                "'");
  const std::string name = arg.substr(0, colon), idx_text = arg.substr(colon + 1);
  int seg = -1;
  std::string list;
  for (size_t n = 0; n < sc.segments.size(); ++n) {
    if (sc.segments[n].name == name) seg = static_cast<int>(n);
    list += (n ? ", " : "") + sc.segments[n].name;
  }
  if (seg < 0) throw std::invalid_argument("--pv: no segment '" + name + "' (segments: " + list + ")");
  const SegmentSpec& spec = sc.segments[seg];
  const long long na = static_cast<long long>(sc.guides[spec.from].candidates.size());
  const long long nb = static_cast<long long>(sc.guides[spec.to].candidates.size());
  const long long total = static_cast<long long>(spec.sub_segments.size()) * na * nb;
  double v = 0;
  if (!ParseWholeDouble(idx_text, &v) || v != std::floor(v) || v < 0 || v >= static_cast<double>(total))
    throw std::invalid_argument("--pv: index '" + idx_text + "' of segment " + name + " is not a whole number in 0.." +
                                std::to_string(total - 1));
  const long long index = static_cast<long long>(v);
  CableChoice c;
  c.label = name + ":" + std::to_string(index);
  const int i = static_cast<int>(index / (na * nb)), j = static_cast<int>(index / nb % na),
            k = static_cast<int>(index % nb);
  c.detail = "PV " + c.label + " of pvs.csv: segment " + name + " alone, S = " + std::to_string(spec.sub_segments[i]) +
             ", " + sc.guides[spec.from].name + " candidate " + std::to_string(j) + ", " + sc.guides[spec.to].name +
             " candidate " + std::to_string(k);
  c.guides = {spec.from, spec.to};
  c.configs = {j, k};
  c.sub_segments = {spec.sub_segments[i]};
  c.segments = {seg};
  return c;
}

namespace {

double Survived(const RunRecord& r, double duration) {
  if (r.status == RunStatus::kTooShort) return 0.0;
  if (r.stopped_early || r.status != RunStatus::kOk)
    return std::max({0.0, r.max_impulse.time, r.max_stretch.time, r.min_curvature.time});
  return duration;
}

int CountViolations(const std::string& v) {
  if (v.empty() || v == "none") return 0;
  return static_cast<int>(std::count(v.begin(), v.end(), '+')) + 1;
}

int Class(const PvSummary& p) { return p.in_d2 ? 0 : p.in_d1 ? 1 : p.ok ? 2 : 3; }

}  // namespace

bool Closer(const PvSummary& a, const PvSummary& b) {
  if (Class(a) != Class(b)) return Class(a) < Class(b);
  if (a.survived != b.survived) return a.survived > b.survived;
  if (a.violated != b.violated) return a.violated < b.violated;
  if (a.min_curvature != b.min_curvature) return a.min_curvature > b.min_curvature;
  if (a.max_stretch != b.max_stretch) return a.max_stretch < b.max_stretch;
  if (a.max_impulse != b.max_impulse) return a.max_impulse < b.max_impulse;
  return a.index < b.index;
}

namespace {

PvSummary FromRecord(int index, int s, int a, int b, const RunRecord& r, bool d1, bool d2, const std::string& violated,
                     double duration) {
  PvSummary p;
  p.index = index;
  p.s_index = s;
  p.config_a = a;
  p.config_b = b;
  p.ok = r.status == RunStatus::kOk;
  p.in_d1 = d1;
  p.in_d2 = d2;
  p.violated = CountViolations(violated);
  p.survived = Survived(r, duration);
  p.min_curvature = r.min_curvature.value;
  p.max_stretch = r.max_stretch.value;
  p.max_impulse = r.max_impulse.value;
  return p;
}

}  // namespace

std::vector<std::vector<PvSummary>> Summaries(const Scenario& sc, const MotionResult& r, double duration) {
  (void)sc;
  std::vector<std::vector<PvSummary>> out;
  for (const SegmentResult& s : r.segments) {
    out.emplace_back();
    for (size_t i = 0; i < s.pvs.size(); ++i) {
      const PvRecord& pv = s.pvs[i];
      if (!pv.done) continue;
      out.back().push_back(FromRecord(static_cast<int>(i), pv.s_index, pv.config_a, pv.config_b, pv.run, pv.in_d1,
                                      pv.in_d2, pv.violated, duration));
    }
  }
  return out;
}

std::vector<std::vector<PvSummary>> ReadPvsCsv(const Scenario& sc, const std::string& path, const std::string& motion,
                                               double duration) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read '" + path + "' (the closest candidate needs the run's pvs.csv)");
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  {
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) header.push_back(cell);
  }
  auto col = [&](const std::string& name) {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) throw std::runtime_error("'" + path + "': no column '" + name + "' in the header");
    return static_cast<size_t>(it - header.begin());
  };
  const size_t c_motion = col("motion"), c_seg = col("segment"), c_index = col("index"), c_status = col("status"),
               c_viol = col("violated"), c_stop = col("stopped_early"), c_imp = col("max_impulse_ns"),
               c_imp_t = col("impulse_time_s"), c_str = col("max_stretch_percent"), c_str_t = col("stretch_time_s"),
               c_cur = col("min_curvature_mm"), c_cur_t = col("curvature_time_s"), c_d1 = col("in_D1"),
               c_d2 = col("in_D2");
  std::vector<std::vector<PvSummary>> out(sc.segments.size());
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    if (cells.size() < header.size() - 1)
      throw std::runtime_error("'" + path + "' line " + std::to_string(line_no) + ": " + std::to_string(cells.size()) +
                               " columns");
    cells.resize(header.size());
    if (cells[c_motion] != motion) continue;
    int seg = -1;
    for (size_t n = 0; n < sc.segments.size(); ++n)
      if (sc.segments[n].name == cells[c_seg]) seg = static_cast<int>(n);
    if (seg < 0) continue;  // "whole" rows of the whole-cable mode
    // A PV the pruned run decided without simulating it has no record (its numbers are empty):
    // not a candidate to show, as in Summaries.
    if (cells[c_status] == "not_simulated") continue;
    auto num = [&](size_t c) {
      double v = 0;
      if (!ParseWholeDouble(cells[c], &v))
        throw std::runtime_error("'" + path + "' line " + std::to_string(line_no) + " column '" + header[c] +
                                 "': not a number: '" + cells[c] + "'");
      return v;
    };
    const SegmentSpec& spec = sc.segments[seg];
    const int na = static_cast<int>(sc.guides[spec.from].candidates.size());
    const int nb = static_cast<int>(sc.guides[spec.to].candidates.size());
    const double index_value = num(c_index);
    const double pvs_of_segment = static_cast<double>(spec.sub_segments.size()) * na * nb;
    if (!(index_value >= 0 && index_value < pvs_of_segment && index_value == std::floor(index_value)))
      throw std::runtime_error("'" + path + "' line " + std::to_string(line_no) + ": " + spec.name + " index " +
                               cells[c_index] + " is not one of the scenario's " +
                               std::to_string(static_cast<long long>(pvs_of_segment)) +
                               " PVs: the file was written for another scenario");
    const int index = static_cast<int>(index_value);
    RunRecord r;
    const std::string& st = cells[c_status];
    if (!ParseRunStatus(st, &r.status)) r.status = RunStatus::kFailed;
    r.stopped_early = num(c_stop) != 0;
    r.max_impulse = {num(c_imp), num(c_imp_t), -1};
    r.max_stretch = {num(c_str) / 100, num(c_str_t), -1};
    r.min_curvature = {num(c_cur) * 1e-3, num(c_cur_t), -1};
    out[seg].push_back(FromRecord(index, index / (na * nb), index / nb % na, index % nb, r, num(c_d1) != 0,
                                  num(c_d2) != 0, cells[c_viol], duration));
  }
  return out;
}

CableChoice ClosestChoice(const Scenario& sc, const std::vector<std::vector<PvSummary>>& pvs) {
  const int nseg = static_cast<int>(sc.segments.size());
  for (int n = 0; n < nseg; ++n) {
    if (sc.segments[n].from != n || sc.segments[n].to != n + 1)
      throw std::invalid_argument("closest candidate: segment " + sc.segments[n].name + " does not join guides " +
                                  std::to_string(n) + " and " + std::to_string(n + 1));
    if (pvs[n].empty())
      throw std::invalid_argument("closest candidate: segment " + sc.segments[n].name + " has no PVs");
  }
  // Per segment and configuration pair (a, b): its closest PV.
  std::vector<std::map<std::pair<int, int>, const PvSummary*>> best(nseg);
  for (int n = 0; n < nseg; ++n)
    for (const PvSummary& p : pvs[n]) {
      const PvSummary*& slot = best[n][{p.config_a, p.config_b}];
      if (!slot || Closer(p, *slot)) slot = &p;
    }
  // Minimax over the chain of guides: per configuration of guide g, the best worst segment so far.
  struct Cell {
    const PvSummary* worst = nullptr;
    std::vector<int> configs;
    std::vector<const PvSummary*> chosen;
  };
  std::map<int, Cell> cells;  // configuration of the current guide
  for (int c = 0; c < static_cast<int>(sc.guides[0].candidates.size()); ++c) cells[c] = Cell{nullptr, {c}, {}};
  for (int n = 0; n < nseg; ++n) {
    std::map<int, Cell> next;
    for (const auto& [a, cell] : cells)
      for (const auto& [ab, pv] : best[n]) {
        if (ab.first != a) continue;
        const PvSummary* worst = (!cell.worst || Closer(*cell.worst, *pv)) ? pv : cell.worst;
        auto it = next.find(ab.second);
        if (it == next.end() || Closer(*worst, *it->second.worst)) {
          Cell c = cell;
          c.worst = worst;
          c.configs.push_back(ab.second);
          c.chosen.push_back(pv);
          next[ab.second] = c;
        }
      }
    cells = std::move(next);
  }
  const Cell* win = nullptr;
  for (const auto& [c, cell] : cells)
    if (!win || Closer(*cell.worst, *win->worst)) win = &cell;
  if (!win) throw std::invalid_argument("closest candidate: no guide configuration joins the segments");
  CableChoice ch;
  ch.label = "closest candidate";
  std::ostringstream why;
  why << "no d*: per segment the PV that ranks closest (in D2, in D1, simulated whole; longest before its first "
         "violation; fewest violations; largest radius) on the shared guide configurations whose worst segment ranks "
         "best:";
  for (int n = 0; n < nseg; ++n) {
    const PvSummary& p = *win->chosen[n];
    ch.guides.push_back(n);
    ch.configs.push_back(win->configs[n]);
    ch.sub_segments.push_back(sc.segments[n].sub_segments[p.s_index]);
    ch.segments.push_back(n);
    char line[160];
    std::snprintf(line, sizeof line, " %s:%d (%s, %.3f s)", sc.segments[n].name.c_str(), p.index,
                  p.in_d2   ? "D2"
                  : p.in_d1 ? "D1"
                            : "not in D1",
                  p.survived);
    why << line;
  }
  ch.guides.push_back(nseg);
  ch.configs.push_back(win->configs[nseg]);
  ch.detail = why.str();
  return ch;
}

CableChoice BestChoice(const Scenario& sc, const Combination& c) {
  CableChoice ch;
  ch.label = "d*";
  ch.detail = "d*: " + std::to_string(c.total_sub_segments) + " sub-segments";
  for (size_t g = 0; g < sc.guides.size(); ++g) {
    ch.guides.push_back(static_cast<int>(g));
    ch.configs.push_back(c.config[g]);
  }
  for (size_t n = 0; n < sc.segments.size(); ++n) {
    ch.sub_segments.push_back(sc.segments[n].sub_segments[c.s_index[n]]);
    ch.segments.push_back(static_cast<int>(n));
  }
  return ch;
}

CableChoice ChoiceFromResult(const Scenario& sc, const std::string& result_json, const std::string& motion,
                             double duration) {
  std::ifstream in(result_json);
  if (!in) throw std::runtime_error("cannot read '" + result_json + "'");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    throw std::runtime_error("'" + result_json + "': not JSON: " + e.what());
  }
  if (!j.contains("motions") || !j["motions"].is_array())
    throw std::runtime_error("'" + result_json + "': no key 'motions'");
  for (const auto& m : j["motions"]) {
    if (m.value("name", "") != motion) continue;
    const auto& best = m["best"];
    if (best.is_null()) {
      const std::string csv = (std::filesystem::path(result_json).parent_path() / "pvs.csv").string();
      return ClosestChoice(sc, ReadPvsCsv(sc, csv, motion, duration));
    }
    Combination c;
    c.total_sub_segments = best.value("total_sub_segments", 0);
    const auto& segs = best["segments"];
    const auto& guides = best["guides"];
    if (!segs.is_array() || segs.size() != sc.segments.size() || !guides.is_array() ||
        guides.size() != sc.guides.size())
      throw std::runtime_error("'" + result_json + "': motion '" + motion +
                               "': best.segments / best.guides do not match the scenario's segments and guides");
    for (size_t n = 0; n < sc.segments.size(); ++n) {
      const int s = segs[n].value("sub_segments", -1);
      const auto& list = sc.segments[n].sub_segments;
      const auto it = std::find(list.begin(), list.end(), s);
      if (it == list.end())
        throw std::runtime_error("'" + result_json + "': motion '" + motion + "': best.segments[" + std::to_string(n) +
                                 "].sub_segments = " + std::to_string(s) + " is not a candidate of segment " +
                                 sc.segments[n].name);
      c.s_index.push_back(static_cast<int>(it - list.begin()));
    }
    for (size_t g = 0; g < sc.guides.size(); ++g) {
      const int cand = guides[g].value("candidate", -1);
      if (cand < 0 || cand >= static_cast<int>(sc.guides[g].candidates.size()))
        throw std::runtime_error("'" + result_json + "': motion '" + motion + "': best.guides[" + std::to_string(g) +
                                 "].candidate = " + std::to_string(cand) + " is not a candidate of guide " +
                                 sc.guides[g].name);
      // The pose result.json gives for it must be the scenario's (to result.json's ten digits): a
      // result of an edited grid would otherwise show another guide pose, still labelled d*.
      const GuideConfig& gc = sc.guides[g].candidates[cand];
      const std::array<std::pair<const char*, Vec3>, 2> poses{
          {{"xyz_mm", gc.xyz * 1e3}, {"rpy_deg", gc.rpy * (180.0 / M_PI)}}};
      for (const auto& [key, want] : poses) {
        const auto& got = guides[g].contains(key) ? guides[g][key] : nlohmann::json();
        bool same = got.is_array() && got.size() == 3;
        for (int k = 0; same && k < 3; ++k)
          same = got[k].is_number() &&
                 std::abs(got[k].get<double>() - want[k]) <= 1e-9 * std::max(1.0, std::abs(want[k]));
        if (!same)
          throw std::runtime_error("'" + result_json + "': motion '" + motion + "': best.guides[" + std::to_string(g) +
                                   "] (" + sc.guides[g].name + " candidate " + std::to_string(cand) + ") has " + key +
                                   " " + got.dump() + ", the scenario's candidate " + std::to_string(cand) + " [" +
                                   std::to_string(want[0]) + ", " + std::to_string(want[1]) + ", " +
                                   std::to_string(want[2]) + "]: the result was written for another scenario");
      }
      c.config.push_back(cand);
    }
    return BestChoice(sc, c);
  }
  throw std::runtime_error("'" + result_json + "': no motion '" + motion + "'");
}

CableChoice ChoiceFromMotionResult(const Scenario& sc, const MotionResult& r, double duration) {
  if (r.best) return BestChoice(sc, *r.best);
  if (r.whole_cable) {
    // Whole-cable mode: the closest of the combinations themselves, by the same ranking.
    const int nseg = static_cast<int>(sc.segments.size());
    int win = -1;
    PvSummary best;
    for (size_t i = 0; i < r.whole_pvs.size(); ++i) {
      const auto& w = r.whole_pvs[i];
      const PvSummary p = FromRecord(static_cast<int>(i), 0, 0, 0, w.run, w.in_d1, w.in_d2, w.violated, duration);
      if (win < 0 || Closer(p, best)) {
        win = static_cast<int>(i);
        best = p;
      }
    }
    if (win < 0) throw std::invalid_argument("closest candidate: motion '" + r.name + "' has no combinations");
    const auto& digits = r.whole_pvs[win].digits;
    CableChoice ch;
    ch.label = "closest candidate";
    ch.detail = "no d*: the whole-cable combination " + std::to_string(win) + " that ranks closest";
    for (int n = 0; n < nseg; ++n) {
      ch.sub_segments.push_back(sc.segments[n].sub_segments[digits[n]]);
      ch.segments.push_back(n);
    }
    for (size_t g = 0; g < sc.guides.size(); ++g) {
      ch.guides.push_back(static_cast<int>(g));
      ch.configs.push_back(digits[nseg + g]);
    }
    return ch;
  }
  return ClosestChoice(sc, Summaries(sc, r, duration));
}

}  // namespace cablepath
