#include "optimize/report.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <map>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <type_traits>

namespace cablepath {
namespace {

constexpr double kRad = 180.0 / M_PI;

std::string Num(double v) {
  if (std::isinf(v)) return v > 0 ? "1e999" : "-1e999";  // JSON has no infinity
  if (std::isnan(v)) return "null";
  // printf's "%.10g", as std::to_chars gives it (the standard's definition; several times faster
  // than snprintf, which took most of pvs.csv's 20 ms).
  char b[40];
  return std::string(b, std::to_chars(b, b + sizeof b, v, std::chars_format::general, 10).ptr);
}

std::string Quote(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    if (static_cast<unsigned char>(c) < 0x20) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", c);
      o += b;
      continue;
    }
    o += c;
  }
  return o + "\"";
}

std::string Vec(const Vec3& v, double scale) {
  return "[" + Num(v.x() * scale) + ", " + Num(v.y() * scale) + ", " + Num(v.z() * scale) + "]";
}

// d* as result.json gives it: lengths per segment, configurations per guide, margins.
void WriteBest(std::ostream& o, const Scenario& sc, const Combination& c) {
  o << "{\"total_sub_segments\": " << c.total_sub_segments
    << ", \"total_length_mm\": " << Num(c.total_sub_segments * sc.cable.pitch * 1e3) << ", \"segments\": [";
  for (size_t n = 0; n < sc.segments.size(); ++n) {
    const int s = sc.segments[n].sub_segments[c.s_index[n]];
    o << (n ? ", " : "") << "{\"name\": " << Quote(sc.segments[n].name) << ", \"sub_segments\": " << s
      << ", \"length_mm\": " << Num(s * sc.cable.pitch * 1e3) << "}";
  }
  o << "], \"guides\": [";
  for (size_t g = 0; g < sc.guides.size(); ++g) {
    const GuideConfig& gc = sc.guides[g].candidates[c.config[g]];
    o << (g ? ", " : "") << "{\"name\": " << Quote(sc.guides[g].name) << ", \"link\": " << Quote(sc.guides[g].link)
      << ", \"candidate\": " << c.config[g] << ", \"xyz_mm\": " << Vec(gc.xyz, 1e3)
      << ", \"rpy_deg\": " << Vec(gc.rpy, kRad) << "}";
  }
  o << "], \"margins\": {\"impulse_ns\": " << Num(c.margins.impulse)
    << ", \"stretch_percent\": " << Num(c.margins.stretch * 100)
    << ", \"curvature_mm\": " << Num(c.margins.curvature * 1e3) << "}}";
}

// Per motion of a program: the conditions of the PVs it was the first (as listed) to reject.
std::vector<std::map<std::string, long long>> RejectionReasons(const ProgramResult& p) {
  std::vector<std::map<std::string, long long>> why(p.motions.size());
  for (size_t n = 0; n < p.pvs.size(); ++n)
    for (size_t i = 0; i < p.pvs[n].size(); ++i)
      if (p.pvs[n][i].rejected_in >= 0) ++why[p.pvs[n][i].rejected_in][p.combined.segments[n].pvs[i].violated];
  return why;
}

void WriteProgram(std::ostream& o, const Scenario& sc, const ProgramResult& p) {
  const MotionResult& c = p.combined;
  const long long nm = static_cast<long long>(p.motions.size());
  o << "\n  {\"name\": " << Quote(p.name) << ", \"motions\": [";
  for (size_t m = 0; m < p.motions.size(); ++m) o << (m ? ", " : "") << Quote(p.motions[m]);
  o << "], \"segments\": [";
  for (size_t n = 0; n < c.segments.size(); ++n) {
    const SegmentResult& s = c.segments[n];
    long long runs = 0;
    for (const ProgramPv& pp : p.pvs[n]) runs += pp.runs;
    o << (n ? ", " : "") << "{\"name\": " << Quote(s.name) << ", \"D0\": " << s.d0 << ", \"D1\": " << s.d1
      << ", \"D2\": " << s.d2 << ", \"runs\": " << runs << ", \"runs_not_needed\": " << s.d0 * nm - runs << "}";
  }
  o << "], \"D3\": " << c.d3 << ", \"best\": ";
  if (c.best)
    WriteBest(o, sc, *c.best);
  else
    o << "null";
  const auto why = RejectionReasons(p);
  o << ", \"per_motion\": [";
  for (size_t m = 0; m < p.motions.size(); ++m) {
    o << (m ? ", " : "") << "{\"name\": " << Quote(p.motions[m]) << ", \"runs\": " << p.runs[m]
      << ", \"rejected\": " << p.rejected[m] << ", \"rejected_by\": {";
    bool first = true;
    for (const auto& [reason, count] : why[m]) {
      o << (first ? "" : ", ") << Quote(reason) << ": " << count;
      first = false;
    }
    o << "}}";
  }
  o << "], \"optima\": [";
  for (size_t k = 0; k < p.optima.size(); ++k) {
    const OptimumCheck& oc = p.optima[k];
    o << (k ? ", " : "") << "{\"motion\": " << Quote(p.motions[oc.motion])
      << ", \"holds\": " << (oc.fails.empty() ? "true" : "false") << ", \"fails\": [";
    for (size_t f = 0; f < oc.fails.size(); ++f) {
      const OptimumCheck::Failure& x = oc.fails[f];
      o << (f ? ", " : "") << "{\"motion\": " << Quote(p.motions[x.motion])
        << ", \"segment\": " << Quote(sc.segments[x.segment].name) << ", \"s_offset\": " << x.s_offset
        << ", \"violated\": " << Quote(x.violated) << ", \"time_s\": " << Num(x.time) << "}";
    }
    o << "]}";
  }
  o << "]}";
}

}  // namespace

std::string ResultJson(const Scenario& sc, const std::vector<MotionResult>& results,
                       const std::vector<ProgramResult>& programs) {
  std::ostringstream o;
  o << "{\"scenario\": " << Quote(sc.file) << ", \"motions\": [";
  for (size_t m = 0; m < results.size(); ++m) {
    const MotionResult& r = results[m];
    o << (m ? ", " : "") << "\n  {\"name\": " << Quote(r.name)
      << ", \"mode\": " << Quote(r.whole_cable ? "whole_cable" : "segments") << ", \"segments\": [";
    if (r.whole_cable) {
      o << "], \"D0\": " << r.whole_d0 << ", \"D1\": " << r.whole_d1 << ", \"D2\": " << r.whole_d2;
    } else {
      for (size_t n = 0; n < r.segments.size(); ++n) {
        const SegmentResult& s = r.segments[n];
        o << (n ? ", " : "") << "{\"name\": " << Quote(s.name) << ", \"D0\": " << s.d0 << ", \"D1\": " << s.d1
          << ", \"D2\": " << s.d2 << ", \"simulated\": " << s.simulated + s.restored
          << ", \"not_simulated\": " << s.d0 - s.simulated - s.restored << "}";
      }
      o << "]";
    }
    o << ", \"D3\": " << r.d3 << ", \"best\": ";
    if (!r.best) {
      o << "null}";
      continue;
    }
    WriteBest(o, sc, *r.best);
    o << "}";
  }
  o << "\n], \"programs\": [";
  for (size_t p = 0; p < programs.size(); ++p) {
    if (p) o << ",";
    WriteProgram(o, sc, programs[p]);
  }
  o << (programs.empty() ? "" : "\n") << "]}\n";
  return o.str();
}

void WriteResultJson(const std::string& path, const Scenario& sc, const std::vector<MotionResult>& results) {
  WriteFileAtomically(path, ResultJson(sc, results));
}

void WritePvsCsv(const std::string& path, const Scenario& sc, const std::vector<MotionResult>& results) {
  WriteFileAtomically(path, PvsCsv(sc, results));
}

ResultTexts ResultFiles(const Scenario& sc, const std::vector<MotionResult>& results,
                        const std::vector<ProgramResult>& programs) {
  return {ResultJson(sc, results, programs), PvsCsv(sc, results), ProgramsCsv(sc, programs)};
}

std::string ProgramsCsv(const Scenario& sc, const std::vector<ProgramResult>& programs) {
  // String appends, as pvs.csv's (AppendPvRows).
  std::string o =
      "program,segment,index,sub_segments,length_mm,guide_a,config_a,guide_b,config_b,status,violated,rejected_in,"
      "violation_time_s,runs,max_impulse_ns,impulse_motion,max_stretch_percent,stretch_motion,min_curvature_mm,"
      "curvature_motion,in_D1,in_D2\n";
  auto add = [&o](auto integer) {
    char b[24];
    o.append(b, std::to_chars(b, b + sizeof b, integer).ptr);
  };
  for (const ProgramResult& p : programs)
    for (size_t n = 0; n < p.combined.segments.size(); ++n) {
      const SegmentResult& s = p.combined.segments[n];
      const SegmentSpec& spec = sc.segments[n];
      for (size_t i = 0; i < s.pvs.size(); ++i) {
        const PvRecord& pv = s.pvs[i];
        const ProgramPv& pp = p.pvs[n][i];
        const int sub = spec.sub_segments[pv.s_index];
        for (const std::string* t : {&p.name, &s.name}) (o += *t) += ',';
        add(i);
        o += ',';
        add(sub);
        o += ',';
        (o += Num(sub * sc.cable.pitch * 1e3)) += ',';
        (o += sc.guides[spec.from].name) += ',';
        add(pv.config_a);
        o += ',';
        (o += sc.guides[spec.to].name) += ',';
        add(pv.config_b);
        o += ',';
        if (!pv.done) {  // decided without a record in every motion
          o += "not_simulated,none,,,";
          add(pp.runs);
          o += ",,,,,,,0,0\n";
          continue;
        }
        auto motion = [&](int m) -> const std::string& {
          static const std::string none;
          return m >= 0 ? p.motions[m] : none;
        };
        const bool rejected = pp.rejected_in >= 0;
        const RunRecord& r = pv.run;
        (o += RunStatusName(r.status)) += ',';
        (o += pv.violated.empty() ? std::string_view("none") : std::string_view(pv.violated)) += ',';
        (o += motion(pp.rejected_in)) += ',';
        if (rejected) o += Num(ViolationTime(r, pv.violated));
        o += ',';
        add(pp.runs);
        o += ',';
        (o += Num(r.max_impulse.value)) += ',';
        (o += motion(rejected ? pp.rejected_in : pp.impulse_in)) += ',';
        (o += Num(r.max_stretch.value * 100)) += ',';
        (o += motion(rejected ? pp.rejected_in : pp.stretch_in)) += ',';
        (o += Num(r.min_curvature.value * 1e3)) += ',';
        (o += motion(rejected ? pp.rejected_in : pp.curvature_in)) += ',';
        o += pv.in_d1 ? '1' : '0';
        o += ',';
        o += pv.in_d2 ? '1' : '0';
        o += '\n';
      }
    }
  return o;
}

namespace {

// pvs.csv's rows of one motion, appended to `o` (std::string appends and std::to_chars: the
// stream's formatting of the default study's 57 k rows took 57 ms of its serial end, this 15).
void AppendPvRows(std::string& o, const Scenario& sc, const MotionResult& r) {
  auto add = [&o](auto integer) {
    char b[24];
    o.append(b, std::to_chars(b, b + sizeof b, integer).ptr);
  };
  auto extreme = [&](const Extreme& e, double scale) {
    o += Num(e.value * scale);  // scale 1: the value itself, bit for bit
    o += ',';
    o += Num(e.time);
    o += ',';
    add(e.index);
    o += ',';
  };
  auto record = [&](const RunRecord& rr, const std::string& violated, bool d1, bool d2) {
    o += RunStatusName(rr.status);
    o += ',';
    o += violated.empty() ? "none" : violated.c_str();
    o += rr.stopped_early ? ",1," : ",0,";
    extreme(rr.max_impulse, 1.0);
    extreme(rr.max_stretch, 100.0);
    extreme(rr.min_curvature, 1e3);
    add(rr.settle_iterations);
    o += ',';
    o += Num(rr.settle_residual);
    o += d1 ? ",1," : ",0,";
    o += d2 ? "1," : "0,";
    for (char c : rr.message) o += c == ',' || c == '\n' || c == '"' ? ' ' : c;
    o += '\n';
  };
  // Whole-cable mode: segment "whole"; sub_segments and configurations joined with '+'.
  const int nseg = static_cast<int>(sc.segments.size());
  for (size_t i = 0; i < r.whole_pvs.size(); ++i) {
    const auto& pv = r.whole_pvs[i];
    std::string subs, configs;
    int total = 0;
    for (int n = 0; n < nseg; ++n) {
      const int s = sc.segments[n].sub_segments[pv.digits[n]];
      total += s;
      subs += (n ? "+" : "") + std::to_string(s);
    }
    for (size_t g = 0; g < sc.guides.size(); ++g) configs += (g ? "+" : "") + std::to_string(pv.digits[nseg + g]);
    o += r.name + ",whole,";
    add(i);
    o += "," + subs + "," + Num(total * sc.cable.pitch * 1e3) + ",all," + configs + ",all," + configs + ",";
    record(pv.run, pv.violated, pv.in_d1, pv.in_d2);
  }
  for (size_t n = 0; n < r.segments.size(); ++n) {
    const SegmentResult& s = r.segments[n];
    const SegmentSpec& spec = sc.segments[n];
    // Per length of the segment: "sub_segments,length_mm," (the same few for every PV).
    std::vector<std::string> length_of;
    for (const int sub : spec.sub_segments)
      length_of.push_back(std::to_string(sub) + "," + Num(sub * sc.cable.pitch * 1e3) + ",");
    const std::string head = r.name + "," + s.name + ",";
    const std::string& guide_a = sc.guides[spec.from].name;
    const std::string& guide_b = sc.guides[spec.to].name;
    for (size_t i = 0; i < s.pvs.size(); ++i) {
      const PvRecord& pv = s.pvs[i];
      o += head;
      add(i);
      o += ',';
      o += length_of[pv.s_index];
      o += guide_a;
      o += ',';
      add(pv.config_a);
      o += ',';
      o += guide_b;
      o += ',';
      add(pv.config_b);
      o += ',';
      if (!pv.done) {  // pruned: its every D2 window holds a failure (OptimizeMotion)
        o += "not_simulated,none,,,,,,,,,,,,,0,0,\n";
        continue;
      }
      record(pv.run, pv.violated, pv.in_d1, pv.in_d2);
    }
  }
}

}  // namespace

std::string PvsCsv(const Scenario& sc, const std::vector<MotionResult>& results) {
  std::string o =
      "motion,segment,index,sub_segments,length_mm,guide_a,config_a,guide_b,config_b,status,violated,"
      "stopped_early,max_impulse_ns,impulse_time_s,impulse_sub_segment,max_stretch_percent,stretch_time_s,"
      "stretch_joint,min_curvature_mm,curvature_time_s,curvature_joint,settle_iterations,settle_residual_n,in_D1,in_D2,"
      "message\n";
  for (const MotionResult& r : results) AppendPvRows(o, sc, r);
  return o;
}

namespace {

void PrintBest(std::ostream& out, const Scenario& sc, const Combination& c) {
  char line[256];
  std::snprintf(line, sizeof line, "  d*: %d sub-segments, %.0f mm:", c.total_sub_segments,
                c.total_sub_segments * sc.cable.pitch * 1e3);
  out << line;
  for (size_t n = 0; n < sc.segments.size(); ++n)
    out << " " << sc.segments[n].name << "=" << sc.segments[n].sub_segments[c.s_index[n]];
  for (size_t g = 0; g < sc.guides.size(); ++g) {
    const GuideConfig& gc = sc.guides[g].candidates[c.config[g]];
    std::snprintf(line, sizeof line, " %s=(%.0f,%.0f,%.0f mm; %.0f,%.0f,%.0f deg)", sc.guides[g].name.c_str(),
                  gc.xyz.x() * 1e3, gc.xyz.y() * 1e3, gc.xyz.z() * 1e3, gc.rpy.x() * kRad, gc.rpy.y() * kRad,
                  gc.rpy.z() * kRad);
    out << line;
  }
  out << "\n";
}

void PrintProgram(std::ostream& out, const Scenario& sc, const ProgramResult& p) {
  const MotionResult& c = p.combined;
  out << "program " << p.name << " (" << p.motions.size() << " motions:";
  for (const std::string& m : p.motions) out << " " << m;
  out << ")\n";
  for (size_t n = 0; n < c.segments.size(); ++n) {
    const SegmentResult& s = c.segments[n];
    long long runs = 0;
    for (const ProgramPv& pp : p.pvs[n]) runs += pp.runs;
    out << "  " << s.name << ": |D0| " << s.d0 << "  |D1| " << s.d1 << "  |D2| " << s.d2 << "  (PV runs " << runs
        << " of " << static_cast<long long>(s.d0) * static_cast<long long>(p.motions.size()) << ": restored "
        << s.restored << ", simulated " << s.simulated << ")\n";
  }
  out << "  |D3| " << c.d3 << "\n";
  if (c.best)
    PrintBest(out, sc, *c.best);
  else
    out << "  d*: none (no cable path meets the conditions, robustly, in every motion of the program)\n";
  // Which motions ruled the PVs out: the first (as listed) whose record fails each.
  const auto why = RejectionReasons(p);
  std::vector<std::pair<long long, size_t>> ranked;
  for (size_t m = 0; m < p.motions.size(); ++m) ranked.emplace_back(-p.rejected[m], m);
  std::sort(ranked.begin(), ranked.end());
  out << "  rejected first by:";
  size_t none = 0;
  for (size_t k = 0; k < ranked.size(); ++k) {
    const size_t m = ranked[k].second;
    if (p.rejected[m] == 0) {
      ++none;
      continue;
    }
    out << (k ? "," : "") << " " << p.motions[m] << " " << p.rejected[m];
    std::vector<std::pair<long long, std::string>> reasons;
    for (const auto& [reason, count] : why[m]) reasons.emplace_back(-count, reason);
    std::sort(reasons.begin(), reasons.end());
    for (size_t r = 0; r < reasons.size() && r < 2; ++r)
      out << (r ? "; " : " (") << reasons[r].second << " " << -reasons[r].first;
    if (!reasons.empty()) out << ")";
  }
  if (none == ranked.size()) out << " none";
  if (none > 0 && none < ranked.size()) out << "; no other motion rejected a PV first (" << none << ")";
  out << "\n";
  // The motions that rule out the per-motion optima.
  for (const OptimumCheck& oc : p.optima) {
    out << "  " << p.motions[oc.motion] << "'s d* ";
    if (oc.fails.empty()) {
      out << "holds in every motion of the program\n";
      continue;
    }
    out << "fails in";
    for (size_t f = 0; f < oc.fails.size(); ++f) {
      const OptimumCheck::Failure& x = oc.fails[f];
      char t[64] = "";
      if (x.time >= 0) std::snprintf(t, sizeof t, " at %.2f s", x.time);
      char off[48] = "";
      if (x.s_offset != 0) std::snprintf(off, sizeof off, ", its length %+d step(s)", x.s_offset);
      out << (f ? "," : "") << " " << p.motions[x.motion] << " (" << sc.segments[x.segment].name << off << ": "
          << x.violated << t << ")";
    }
    out << "\n";
  }
}

}  // namespace

void PrintSummary(std::ostream& out, const Scenario& sc, const std::vector<MotionResult>& results,
                  const std::vector<ProgramResult>& programs) {
  for (const MotionResult& r : results) {
    out << "motion " << r.name << (r.whole_cable ? " (whole cable)" : "") << "\n";
    if (r.whole_cable) {
      out << "  |D0| " << r.whole_d0 << "  |D1| " << r.whole_d1 << "  |D2| " << r.whole_d2 << "\n";
    } else {
      for (const SegmentResult& s : r.segments) {
        out << "  " << s.name << ": |D0| " << s.d0 << "  |D1| " << s.d1 << "  |D2| " << s.d2 << "  (restored "
            << s.restored << ", simulated " << s.simulated << ", not simulated " << s.d0 - s.restored - s.simulated
            << ")";
        // Why candidates left D1: the most frequent violated conditions.
        std::map<std::string, int> why;
        for (const PvRecord& pv : s.pvs)
          if (!pv.in_d1 && pv.violated != "not_simulated") ++why[pv.violated];
        std::vector<std::pair<int, std::string>> ranked;
        for (const auto& [reason, n] : why) ranked.emplace_back(-n, reason);
        std::sort(ranked.begin(), ranked.end());
        if (!ranked.empty()) out << "   not in D1:";
        for (size_t i = 0; i < ranked.size() && i < 3; ++i)
          out << (i ? "," : "") << " " << ranked[i].second << " " << -ranked[i].first;
        out << "\n";
      }
      out << "  |D3| " << r.d3 << "\n";
    }
    if (!r.best) {
      out << "  d*: none (no applicable PV)\n";
      continue;
    }
    PrintBest(out, sc, *r.best);
  }
  if (results.size() > 1) {
    out << "\ndifficulty (applicable PVs |D3| per motion, Fig. 6):\n";
    for (const MotionResult& r : results) {
      char line[128];
      std::snprintf(line, sizeof line, "  %-12s %10lld\n", r.name.c_str(), r.d3);
      out << line;
    }
  }
  for (const ProgramResult& p : programs) {
    if (!results.empty()) out << "\n";
    PrintProgram(out, sc, p);
  }
}

}  // namespace cablepath
