// `cablepath view SCENARIO.yaml [--motion NAME] [--pv SEGMENT:INDEX | --best RESULT.json]
//  [--out FILE.glb] [--html FILE.html]`: one cable simulated over one motion, written as glTF
// (docs/VIEW.md) and, with --html, as a self-contained viewer page.
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "cli/commands.h"
#include "cli/parse.h"
#include "optimize/report.h"
#include "optimize/scenario.h"
#include "view/choice.h"
#include "view/gltf.h"
#include "view/page.h"
#include "view/recording.h"

namespace cablepath::cli {

int View(const std::vector<std::string>& argv) {
  const std::string usage =
      "usage: cablepath view SCENARIO.yaml [--motion NAME] [--pv SEGMENT:INDEX | --best RESULT.json] "
      "[--out FILE.glb] [--html FILE.html] [--rate-hz 50] [--stop-at-violation]";
  CLI::App app(
      "One cable simulated over one motion, written as glTF 2.0 (the cell, the arm and the cable animated) and as a "
      "self-contained viewer page.\n"
      "The cable: --pv SEGMENT:INDEX is that PV of pvs.csv, its segment alone between its two guides; --best "
      "RESULT.json is the motion's d* (or, with none, the closest candidate from the pvs.csv beside it); with "
      "neither, the scenario's simulate section (its motion by default).\n" +
          usage,
      "cablepath view");
  std::vector<std::string> positional;
  std::string motion_name, pv, best, out, html, rate;
  bool stop = false;
  app.add_option("scenario", positional, "the scenario (YAML)");
  app.add_option("--motion", motion_name, "the motion (default: the simulate section's, or the scenario's only one)");
  app.add_option("--pv", pv, "SEGMENT:INDEX, the PV's index as in pvs.csv");
  app.add_option("--best", best, "an optimize run's result.json: its d* for the motion, or the closest candidate");
  app.add_option("--out", out, "the .glb file to write");
  app.add_option("--html", html, "a self-contained page (viewer and glb inlined) to write");
  app.add_option("--rate-hz", rate, "animation samples per second (default 50; plus the extremes' steps)");
  app.add_flag("--stop-at-violation", stop,
               "stop at the first violation as the optimizer does (default: whole motion)");
  if (const int rc = Parse(app, argv, usage); rc >= 0) return rc;
  if (positional.size() != 1 || (out.empty() && html.empty())) throw std::invalid_argument(usage);
  if (!pv.empty() && !best.empty()) throw std::invalid_argument("give one of --pv and --best, not both\n" + usage);
  if (!html.empty() && !HaveViewer()) throw std::runtime_error("--html: " + NoViewerMessage());
  for (const auto& [option, value] : {std::pair<const char*, std::string>{"--out", out},
                                      {"--html", html},
                                      {"--motion", motion_name},
                                      {"--best", best},
                                      {"--pv", pv}})
    CheckValue(option, value);
  const Scenario sc = LoadScenario(positional[0]);
  {
    std::vector<std::string> inputs = sc.Inputs();
    if (!best.empty()) inputs.push_back(best);
    if (!out.empty()) CheckOutputPath("--out", out, inputs);
    if (!html.empty()) CheckOutputPath("--html", html, inputs);
    // Where the files go is checked before the cable is simulated: a folder that is not there, or
    // a path that is a folder, once failed only after the run, with the .glb already written.
    for (const auto& [option, path] : {std::pair<const char*, std::string>{"--out", out}, {"--html", html}}) {
      if (path.empty()) continue;
      const std::filesystem::path p(path), parent = p.parent_path().empty() ? "." : p.parent_path();
      CheckOutputFile(option, path);
      if (!std::filesystem::is_directory(parent))
        throw std::invalid_argument(std::string("option ") + option + ": no folder '" + parent.string() + "'");
    }
    if (!out.empty() && !html.empty() &&
        std::filesystem::weakly_canonical(out) == std::filesystem::weakly_canonical(html))
      throw std::invalid_argument("options --out and --html: the same file '" + out + "'");
  }
  if (motion_name.empty()) {
    if (sc.simulate.present && pv.empty() && best.empty()) {
      motion_name = sc.simulate.motion;
    } else if (sc.motions.size() == 1) {
      motion_name = sc.motions.front().name;  // the only one
    } else {
      std::string list;
      for (const MotionSpec& m : sc.motions) list += (list.empty() ? "" : ", ") + m.name;
      throw std::invalid_argument("--motion: missing; scenario '" + sc.file + "' has " +
                                  std::to_string(sc.motions.size()) + " motions (" + list + "): give one by name\n" +
                                  usage);
    }
  }
  const MotionSpec& spec = sc.motions[sc.MotionIndex(motion_name)];
  const Motion motion = sc.BuildMotion(spec);
  const CableChoice choice = !pv.empty()     ? PvChoice(sc, pv)
                             : !best.empty() ? ChoiceFromResult(sc, best, motion_name, motion.duration())
                                             : SimulateChoice(sc);
  RecordOptions ro;
  ro.sample_rate = NumberOr("--rate-hz", rate, 50.0);
  if (!(ro.sample_rate > 0)) throw std::invalid_argument("option --rate-hz: must be > 0, got " + rate);
  ro.stop_at_first_violation = stop;
  const Recording rec = RecordCable(sc, motion, choice, ro);
  const std::vector<unsigned char> glb = BuildGlb(sc, spec, motion, rec);
  std::printf("view %s, motion %s: %s (%s)\n", sc.file.c_str(), motion.name.c_str(), choice.label.c_str(),
              choice.detail.c_str());
  std::printf(
      "  %zu samples over %.3f s; max impulse %.6g N s at %.3f s, max stretch %.4f %% at %.3f s, "
      "min curvature %.2f mm at %.3f s\n",
      rec.samples.size(), motion.duration(), rec.record.max_impulse.value, rec.record.max_impulse.time,
      rec.record.max_stretch.value * 100, rec.record.max_stretch.time, rec.record.min_curvature.value * 1e3,
      rec.record.min_curvature.time);
  if (rec.record.status != RunStatus::kOk) std::printf("  status: %s\n", rec.record.message.c_str());
  // Both files staged and renamed together: one that cannot be written leaves neither.
  std::vector<std::pair<std::string, std::string>> files;
  if (!out.empty()) files.emplace_back(out, std::string(glb.begin(), glb.end()));
  if (!html.empty()) {
    PageMotion pm;
    pm.name = motion.name;
    pm.cable = choice.label;
    pm.glb = glb;
    files.emplace_back(html, ViewerHtml("cablepath view: " + motion.name + ", " + choice.label,
                                        sc.file + " — " + choice.detail, {pm}, nullptr));
  }
  WriteFilesAtomically(files);
  for (const auto& [path, text] : files) std::printf("  wrote %s (%zu bytes)\n", path.c_str(), text.size());
  return 0;
}

}  // namespace cablepath::cli
