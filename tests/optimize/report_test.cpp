// optimize/report.cpp: result.json (its exact text, valid JSON with the units its keys name),
// pvs.csv (one row per PV, every column, commas kept out of messages), the summary and the
// atomic write.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>

#include "optimize/report.h"

namespace cablepath {
namespace {

namespace fs = std::filesystem;

// Two guides (one candidate each), one segment with S in {10, 12}: two PVs.
Scenario Tiny() {
  Scenario sc;
  sc.file = "cells/\"tiny\"\\cell.yaml";
  sc.cable.pitch = 0.005;
  GuideSpec a, b;
  a.name = "GA";
  a.link = "link3";
  GuideConfig ca;
  ca.xyz = Vec3(0.01, -0.02, 0.125);
  ca.rpy = Vec3(0, M_PI / 2, -M_PI / 4);
  a.candidates = {ca};
  b.name = "GB";
  b.link = "tool";
  b.candidates = {GuideConfig{}};
  sc.guides = {a, b};
  SegmentSpec s;
  s.name = "C1";
  s.from = 0;
  s.to = 1;
  s.sub_segments = {10, 12};
  sc.segments = {s};
  return sc;
}

MotionResult TinyResult(bool with_best) {
  MotionResult r;
  r.name = "m1";
  SegmentResult s;
  s.name = "C1";
  s.num_s = 2;
  s.num_a = s.num_b = 1;
  s.pvs.resize(2);
  s.pvs[0].done = s.pvs[1].done = true;
  s.pvs[0].s_index = 0;
  s.pvs[0].run.status = RunStatus::kTooShort;
  s.pvs[0].run.message = "too short, really\n\"yes\"";
  s.pvs[0].run.max_stretch = {1.25, 0.0, -1};
  s.pvs[0].run.min_curvature = {INFINITY, -1.0, -1};
  s.pvs[0].run.stopped_early = true;
  s.pvs[0].violated = "too_short+stretch";
  s.pvs[1].s_index = 1;
  s.pvs[1].run.max_impulse = {2.5e-5, 0.125, 7};
  s.pvs[1].run.max_stretch = {1.0001234567891, 0.5, 3};
  s.pvs[1].run.min_curvature = {0.0625, 0.75, 4};
  s.pvs[1].run.settle_iterations = 42;
  s.pvs[1].run.settle_residual = 1.5e-9;
  s.pvs[1].in_d1 = s.pvs[1].in_d2 = true;
  s.d0 = 2;
  s.d1 = s.d2 = 1;
  s.restored = 1;
  s.simulated = 1;
  r.segments = {s};
  r.d3 = 1;
  if (with_best) {
    Combination c;
    c.s_index = {1};
    c.config = {0, 0};
    c.total_sub_segments = 12;
    c.margins = {-2.5e-5, 0.0198765432109, 0.0145};
    r.best = c;
  }
  return r;
}

std::string Read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(Report, ResultJsonText) {
  const Scenario sc = Tiny();
  const std::string json = ResultJson(sc, {TinyResult(true), TinyResult(false)});
  const std::string expected =
      "{\"scenario\": \"cells/\\\"tiny\\\"\\\\cell.yaml\", \"motions\": [\n"
      "  {\"name\": \"m1\", \"mode\": \"segments\", \"segments\": [{\"name\": \"C1\", \"D0\": 2, \"D1\": 1, "
      "\"D2\": 1, \"simulated\": 2, \"not_simulated\": 0}], \"D3\": 1, \"best\": {\"total_sub_segments\": 12, "
      "\"total_length_mm\": 60, \"segments\": [{\"name\": \"C1\", \"sub_segments\": 12, \"length_mm\": 60}], "
      "\"guides\": [{\"name\": \"GA\", \"link\": \"link3\", \"candidate\": 0, \"xyz_mm\": [10, -20, 125], "
      "\"rpy_deg\": [0, 90, -45]}, {\"name\": \"GB\", \"link\": \"tool\", \"candidate\": 0, \"xyz_mm\": [0, 0, 0], "
      "\"rpy_deg\": [0, 0, 0]}], \"margins\": {\"impulse_ns\": -2.5e-05, \"stretch_percent\": 1.987654321, "
      "\"curvature_mm\": 14.5}}}, \n"
      "  {\"name\": \"m1\", \"mode\": \"segments\", \"segments\": [{\"name\": \"C1\", \"D0\": 2, \"D1\": 1, "
      "\"D2\": 1, \"simulated\": 2, \"not_simulated\": 0}], \"D3\": 1, \"best\": null}\n"
      "], \"programs\": []}\n";
  EXPECT_EQ(json, expected);
  // Valid JSON, read back with the values the keys' units say.
  const nlohmann::json j = nlohmann::json::parse(json);
  EXPECT_EQ(j["scenario"], sc.file);
  EXPECT_EQ(j["motions"][0]["best"]["guides"][0]["rpy_deg"][1], 90);
  EXPECT_EQ(j["motions"][0]["segments"][0]["simulated"], 2);  // restored + simulated
  EXPECT_EQ(j["motions"][0]["segments"][0]["not_simulated"], 0);
  EXPECT_TRUE(j["motions"][1]["best"].is_null());
}

TEST(Report, ResultJsonNonFiniteMarginsAndWholeCable) {
  const Scenario sc = Tiny();
  MotionResult r = TinyResult(true);
  r.best->margins = {INFINITY, -INFINITY, NAN};
  MotionResult whole;
  whole.name = "w";
  whole.whole_cable = true;
  whole.whole_d0 = 2;
  whole.whole_d1 = 1;
  whole.whole_d2 = 0;
  const std::string json = ResultJson(sc, {r, whole});
  // JSON has no infinity: +-1e999 (out of any double's range); NaN is null.
  EXPECT_NE(json.find("\"margins\": {\"impulse_ns\": 1e999, \"stretch_percent\": -1e999, \"curvature_mm\": null}"),
            std::string::npos)
      << json;
  EXPECT_NE(json.find("{\"name\": \"w\", \"mode\": \"whole_cable\", \"segments\": [], \"D0\": 2, \"D1\": 1, "
                      "\"D2\": 0, \"D3\": 0, \"best\": null}"),
            std::string::npos)
      << json;
}

TEST(Report, PvsCsvRowPerPvWithEveryColumn) {
  const Scenario sc = Tiny();
  const fs::path path = fs::temp_directory_path() / ("cablepath_report_" + std::to_string(::getpid()) + ".csv");
  WritePvsCsv(path.string(), sc, {TinyResult(true)});
  const std::string text = Read(path);
  EXPECT_FALSE(fs::exists(path.string() + ".tmp"));
  fs::remove(path);
  std::vector<std::string> lines;
  std::stringstream ss(text);
  for (std::string l; std::getline(ss, l);) lines.push_back(l);
  ASSERT_EQ(lines.size(), 3u) << text;
  EXPECT_EQ(lines[0],
            "motion,segment,index,sub_segments,length_mm,guide_a,config_a,guide_b,config_b,status,violated,"
            "stopped_early,max_impulse_ns,impulse_time_s,impulse_sub_segment,max_stretch_percent,stretch_time_s,"
            "stretch_joint,min_curvature_mm,curvature_time_s,curvature_joint,settle_iterations,settle_residual_n,"
            "in_D1,in_D2,message");
  // The message's comma, newline and quotes become spaces: one line, 26 cells.
  EXPECT_EQ(lines[1],
            "m1,C1,0,10,50,GA,0,GB,0,too_short,too_short+stretch,1,0,-1,-1,125,0,-1,1e999,-1,-1,0,0,0,0,"
            "too short  really  yes ");
  EXPECT_EQ(lines[2],
            "m1,C1,1,12,60,GA,0,GB,0,ok,none,0,2.5e-05,0.125,7,100.0123457,0.5,3,62.5,0.75,4,42,1.5e-09,1,1,");
  for (const std::string& l : lines) EXPECT_EQ(std::count(l.begin(), l.end(), ','), 25) << l;
  // A PV that pruning decided without simulating: its status says so, its metrics are empty.
  MotionResult pruned = TinyResult(true);
  pruned.segments[0].pvs[0].done = false;
  WritePvsCsv(path.string(), sc, {pruned});
  const std::string text2 = Read(path);
  fs::remove(path);
  EXPECT_NE(text2.find("\nm1,C1,0,10,50,GA,0,GB,0,not_simulated,none,,,,,,,,,,,,,0,0,\n"), std::string::npos) << text2;
  // Values at the edges: NaN (JSON's null, as everywhere), -0, -inf, a negative index, and a
  // message of commas, quotes, newlines and a carriage return.
  MotionResult edges = TinyResult(false);
  RunRecord& e = edges.segments[0].pvs[1].run;
  e.max_impulse = {NAN, -0.0, -7};
  e.max_stretch = {-INFINITY, 1e-300, 2147483647};
  e.min_curvature = {-0.0, NAN, 0};
  e.settle_iterations = -3;
  e.settle_residual = -0.0;
  e.message = ",\"a\"\n\rb,";
  const std::string edge_text = PvsCsv(sc, {edges});
  EXPECT_NE(edge_text.find("\nm1,C1,1,12,60,GA,0,GB,0,ok,none,0,null,-0,-7,-1e999,1e-300,2147483647,-0,null,0,-3,-0,1,"
                           "1,  a  \rb \n"),
            std::string::npos)
      << edge_text;
}

TEST(Report, PvsCsvMotionsJoinInOrder) {
  // Five motions (one pruned, names told apart): each motion's rows those it has alone, in the
  // order given, under one header.
  const Scenario sc = Tiny();
  std::vector<MotionResult> motions;
  for (int m = 0; m < 5; ++m) {
    MotionResult r = TinyResult(m % 2 == 0);
    r.name = "m" + std::to_string(m);
    if (m == 1) r.segments[0].pvs[0].done = false;
    motions.push_back(r);
  }
  const std::string all = PvsCsv(sc, motions);
  const std::string header = all.substr(0, all.find('\n') + 1);
  std::string joined = header;
  for (const MotionResult& r : motions) {
    const std::string alone = PvsCsv(sc, {r});
    ASSERT_EQ(alone.compare(0, header.size(), header), 0);
    joined += alone.substr(header.size());
  }
  EXPECT_EQ(joined, all);
}

TEST(Report, NumbersAreWrittenAsPrintfsTenDigits) {
  // Every number of the outputs is printf's "%.10g" (ten significant digits): here 4000
  // doubles, random bit patterns (every magnitude, subnormals, -0) and decimals of the kind a
  // study writes, each as a PV's impulse in pvs.csv against snprintf's text.
  const Scenario sc = Tiny();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> decimal(-1e3, 1e3);
  std::vector<double> values = {0.0, -0.0, 5e-324, 1.7976931348623157e308, 9999999999.5, 0.1, 1.0 / 3.0};
  while (values.size() < 4000) {
    const uint64_t bits = rng();
    double v;
    std::memcpy(&v, &bits, sizeof v);
    if (std::isfinite(v)) values.push_back(v);
    values.push_back(std::round(decimal(rng) * 1e6) / 1e6);
  }
  MotionResult r = TinyResult(false);
  SegmentResult& seg = r.segments[0];
  const PvRecord simulated = seg.pvs[1];
  seg.pvs.assign(values.size(), simulated);
  for (size_t i = 0; i < values.size(); ++i) seg.pvs[i].run.max_impulse.value = values[i];
  std::stringstream csv(PvsCsv(sc, {r}));
  std::string line;
  std::getline(csv, line);  // the header
  for (size_t i = 0; i < values.size(); ++i) {
    ASSERT_TRUE(std::getline(csv, line));
    std::vector<std::string> cells;
    std::stringstream row(line);
    for (std::string c; std::getline(row, c, ',');) cells.push_back(c);
    ASSERT_GT(cells.size(), 12u) << line;
    char expected[40];
    std::snprintf(expected, sizeof expected, "%.10g", values[i]);
    EXPECT_EQ(cells[12], expected) << "value " << i;
  }
}

TEST(Report, PvsCsvWholeCableRowsJoinSegmentsAndConfigurations) {
  Scenario sc = Tiny();
  sc.segments.push_back(sc.segments[0]);
  sc.segments[1].name = "C2";
  sc.guides.push_back(sc.guides[1]);
  MotionResult whole;
  whole.name = "w";
  whole.whole_cable = true;
  MotionResult::WholePv pv;
  pv.digits = {1, 0, 0, 0, 0};  // S index per segment, then configuration per guide
  pv.violated = "impulse";
  whole.whole_pvs = {pv};
  const fs::path path = fs::temp_directory_path() / ("cablepath_whole_" + std::to_string(::getpid()) + ".csv");
  WritePvsCsv(path.string(), sc, {whole});
  const std::string text = Read(path);
  fs::remove(path);
  EXPECT_NE(text.find("\nw,whole,0,12+10,110,all,0+0+0,all,0+0+0,ok,impulse,0,"), std::string::npos) << text;
}

TEST(Report, SummaryCountsReasonsAndDifficulty) {
  const Scenario sc = Tiny();
  MotionResult a = TinyResult(true), b = TinyResult(false);
  b.name = "m2";
  b.d3 = 0;
  // Four PVs out of D1 for two reasons: the more frequent first.
  b.segments[0].pvs.assign(4, PvRecord{});
  for (int i = 0; i < 4; ++i) b.segments[0].pvs[i].violated = i == 2 ? "curvature" : "impulse";
  std::ostringstream out;
  PrintSummary(out, sc, {a, b});
  const std::string s = out.str();
  EXPECT_NE(
      s.find(
          "motion m1\n  C1: |D0| 2  |D1| 1  |D2| 1  (restored 1, simulated 1, not simulated 0)   not in D1: too_short+stretch 1\n"
          "  |D3| 1\n  d*: 12 sub-segments, 60 mm: C1=12 GA=(10,-20,125 mm; 0,90,-45 deg) "
          "GB=(0,0,0 mm; 0,0,0 deg)\n"),
      std::string::npos)
      << s;
  EXPECT_NE(
      s.find(
          "motion m2\n  C1: |D0| 2  |D1| 1  |D2| 1  (restored 1, simulated 1, not simulated 0)   not in D1: impulse 3, "
          "curvature 1\n  |D3| 0\n  d*: none (no applicable PV)\n"),
      std::string::npos)
      << s;
  EXPECT_NE(s.find("\ndifficulty (applicable PVs |D3| per motion, Fig. 6):\n  m1                    1\n"
                   "  m2                    0\n"),
            std::string::npos)
      << s;
}

TEST(Report, FileWrittenAtomicallyOrErrorNamesIt) {
  const fs::path dir = fs::temp_directory_path() / ("cablepath_atomic_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string path = (dir / "out.json").string();
  WriteFileAtomically(path, "first");
  WriteFileAtomically(path, "second\n");
  EXPECT_EQ(Read(path), "second\n");
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  const std::string missing = (dir / "no" / "such" / "out.json").string();
  try {
    WriteFileAtomically(missing, "x");
    FAIL() << "no error for a missing folder";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(missing + ".tmp"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace cablepath
