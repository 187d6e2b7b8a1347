// The study's view of one cable (docs/VIEW.md): the scenario's fixed cable recorded over the
// default study's motion yaw0 (RecordCable: the whole motion, no stop, a sample per 1/30 s), and
// that recording made a .glb (BuildGlb: the cell's geometry, the animation, the extras).
#include <benchmark/benchmark.h>

#include "view/gltf.h"
#include "view/recording.h"

namespace cablepath {
namespace {

struct View {
  Scenario sc = LoadScenario(std::string(CABLEPATH_SOURCE_DIR) + "/data/scenarios/viper850-pick-place.yaml");
  const MotionSpec& spec = sc.motions[sc.MotionIndex("yaw0")];
  Motion motion = sc.BuildMotion(spec);
  CableChoice choice = SimulateChoice(sc);
  Recording rec = RecordCable(sc, motion, choice);
};

View& TheView() {
  static View v;
  return v;
}

void BM_RecordCable(benchmark::State& st) {
  View& v = TheView();
  for (auto _ : st) benchmark::DoNotOptimize(RecordCable(v.sc, v.motion, v.choice));
}
BENCHMARK(BM_RecordCable)->Unit(benchmark::kMillisecond);

void BM_BuildGlb(benchmark::State& st) {
  View& v = TheView();
  size_t bytes = 0;
  for (auto _ : st) {
    const std::vector<unsigned char> glb = BuildGlb(v.sc, v.spec, v.motion, v.rec);
    bytes = glb.size();
    benchmark::DoNotOptimize(glb.data());
  }
  st.counters["KiB"] = static_cast<double>(bytes) / 1024.0;
}
BENCHMARK(BM_BuildGlb)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace cablepath
