// cablepath_peers: the same 60-sub-segment cable in cablepath, MuJoCo and Bullet, on a clamped
// cantilever (against the elastica) and on a cable hanging between two guides while one moves
// (against a converged run of the same model). For every engine the step settings are tried
// cheapest first; the first that reaches the accuracy is the engine's cost. See README.md.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>
#include <vector>

#include "bench/peers/scene.h"
#include "cable/cable.h"
#include "cable/elastica.h"
#include "engine/equilibrium.h"

namespace cablepath::peers {
namespace {

constexpr double kTolerance = 0.5;  // % of L, both scenes (the cantilever tests' tolerance)

struct Row {
  std::string engine, scene;
  Setting setting;
  bool ran = false;
  std::string failure;
  double error = std::numeric_limits<double>::infinity();  // % of L
  double ms_per_s = 0.0;                                   // wall ms per simulated s
};

struct Search {
  std::vector<Row> rows;
  int chosen = -1;  // first row within tolerance
  int best = -1;    // smallest error among the rows that ran
};

double HangingError(const HangingScene& sc, const Outcome& o, const Outcome& ref) {
  double e = 0.0;
  for (size_t t = 0; t < ref.samples.size(); ++t)
    for (int k = 0; k < kSubSegments; ++k) e = std::max(e, (o.samples[t][k] - ref.samples[t][k]).norm());
  return 100.0 * e / sc.length();
}

template <class Run, class Measure>
Search Try(const Engine& e, const std::string& scene, Run run, Measure measure, double cap) {
  Search s;
  for (const Setting& set : e.settings) {
    Row r;
    r.engine = e.name;
    r.scene = scene;
    r.setting = set;
    const Outcome o = run(set, cap);
    r.ran = o.ok;
    r.failure = o.failure;
    if (o.ok) {
      r.error = measure(o);
      r.ms_per_s = 1e3 * o.wall_s / o.sim_s;
    }
    s.rows.push_back(r);
    const int i = static_cast<int>(s.rows.size()) - 1;
    if (o.ok && (s.best < 0 || r.error < s.rows[s.best].error)) s.best = i;
    if (o.ok && r.error <= kTolerance) {
      s.chosen = i;
      break;
    }
    // Settings are in cost order: once one is too slow, every later one is too.
    if (o.failure == "too slow") break;
  }
  return s;
}

void PrintRows(const Search& s) {
  for (size_t i = 0; i < s.rows.size(); ++i) {
    const Row& r = s.rows[i];
    char err[64], ms[64];
    if (r.ran) {
      std::snprintf(err, sizeof err, "%.3f", r.error);
      std::snprintf(ms, sizeof ms, "%.1f", r.ms_per_s);
    } else {
      std::snprintf(err, sizeof err, "%s", r.failure.c_str());
      std::snprintf(ms, sizeof ms, "-");
    }
    std::printf("| %-14s | %-10s | %-20s | %8.0e | %5d | %12s | %10s |%s\n", r.engine.c_str(), r.scene.c_str(),
                r.setting.label.c_str(), r.setting.dt, r.setting.iterations, err, ms,
                static_cast<int>(i) == s.chosen ? " <- cheapest within 0.5 %" : "");
  }
}

// "cablepath is N.Nx faster than X at equal accuracy", or why there is no ratio.
void Ratio(const std::string& prefix, const Search& own, const Search& peer, const std::string& peer_name) {
  if (own.chosen < 0) {
    std::printf("%scablepath does not reach %.1f %% of L\n", prefix.c_str(), kTolerance);
    return;
  }
  if (peer.chosen < 0) {
    if (peer.best < 0) {
      std::printf("%s%s: no setting tried ran to the end (%s), does not reach %.1f %%\n", prefix.c_str(),
                  peer_name.c_str(), peer.rows.empty() ? "none" : peer.rows.back().failure.c_str(), kTolerance);
    } else {
      const Row& b = peer.rows[peer.best];
      std::printf(
          "%s%s: error %.2f %% of L at best (dt %.0e, %d iterations), does not reach %.1f %%"
          " at any setting tried\n",
          prefix.c_str(), peer_name.c_str(), b.error, b.setting.dt, b.setting.iterations, kTolerance);
    }
    return;
  }
  const double ratio = peer.rows[peer.chosen].ms_per_s / own.rows[own.chosen].ms_per_s;
  if (ratio >= 1.0)
    std::printf("%scablepath is %.1fx faster than %s at equal accuracy\n", prefix.c_str(), ratio, peer_name.c_str());
  else
    std::printf("%scablepath is %.1fx slower than %s at equal accuracy\n", prefix.c_str(), 1.0 / ratio,
                peer_name.c_str());
}

int Main(double cap, const std::string& only) {
  const CantileverScene cant = MakeCantilever();
  const HangingScene hang = MakeHanging();
  const CableProperties& p = cant.props;
  const double L = cant.length();

  // References.
  const ElasticaSolution el = SolveCantileverElastica(L, p.BendingRigidity(), p.mass_per_length * cant.gravity, 0.0);
  const Vec3 tip_ref(el.tip_reach, 0, -el.tip_drop);
  {
    // The discrete model's own static tip (its discretisation error against the elastica).
    const Cable c = Cable::Cantilever(p, kSubSegments, Vec3(0, 0, -cant.gravity));
    ChainState st = ChainState::AtRest(c.StraightPoses(Pose{}));
    ChainWorkspace ws(c.model());
    EquilibriumOptions eo;
    eo.max_iterations = 2000;
    const EquilibriumReport rep = Equilibrate(c.model(), st, eo, ws);
    const int last = c.BodyOf(kSubSegments - 1);
    const Vec3 tip = st.p[last] + st.q[last] * Vec3(0.5 * p.pitch, 0, 0);
    std::printf(
        "cantilever: L = %.0f mm, %d sub-segments, w L^3/EI = %.1f, %.0f s simulated from "
        "straight\n",
        1e3 * L, kSubSegments, p.mass_per_length * cant.gravity * L * L * L / p.BendingRigidity(), cant.duration);
    std::printf("  elastica tip: reach %.2f mm, drop %.2f mm\n", 1e3 * el.tip_reach, 1e3 * el.tip_drop);
    std::printf(
        "  the discrete model's static tip (cablepath Equilibrate%s): %.3f %% of L from "
        "the elastica\n",
        rep.converged ? "" : ", NOT converged", 100.0 * (tip - tip_ref).norm() / L);
    const Outcome fine = CablepathEngine().cantilever(cant, Setting{1e-4, 1, 0, ""}, 1e9);
    std::printf("  settled? cablepath at dt 1e-4 s ends %.4f %% of L from that static tip\n",
                100.0 * (fine.tip - tip).norm() / L);
  }
  std::printf(
      "hanging: L = %.0f mm between guides %.0f mm apart; guide B moves for %.1f s, "
      "holds %.1f s; centres sampled every %.1f s\n",
      1e3 * hang.length(), 1e3 * hang.b_start.p.x(), hang.motion_s, hang.hold_s, hang.sample_dt);
  const Engine own = CablepathEngine();
  Setting ref_set{1e-5, 1, 0, "reference"};
  const Outcome ref = own.hanging(hang, ref_set, 1e9);
  Setting check_set{2e-5, 1, 0, "check"};
  const Outcome check = own.hanging(hang, check_set, 1e9);
  if (!ref.ok || !check.ok) {
    std::printf("hanging reference failed: %s\n", (ref.ok ? check : ref).failure.c_str());
    return 1;
  }
  std::printf("  reference: cablepath at dt 1e-5 s; at 2e-5 s it differs by %.4f %% of L\n",
              HangingError(hang, check, ref));

  std::vector<Engine> engines{own};
#ifdef CABLEPATH_PEERS_MUJOCO
  engines.push_back(MujocoEngine());
#endif
#ifdef CABLEPATH_PEERS_BULLET
  engines.push_back(BulletEngine());
#endif

  if (!only.empty()) {
    std::vector<Engine> kept{engines[0]};
    for (size_t i = 1; i < engines.size(); ++i)
      if (engines[i].name.find(only) != std::string::npos) kept.push_back(engines[i]);
    engines = kept;
  }
  std::vector<Search> cant_s, hang_s;
  for (const Engine& e : engines) {
    cant_s.push_back(Try(
        e, "cantilever", [&](const Setting& s, double c) { return e.cantilever(cant, s, c); },
        [&](const Outcome& o) { return 100.0 * (o.tip - tip_ref).norm() / L; }, cap));
    hang_s.push_back(Try(
        e, "hanging", [&](const Setting& s, double c) { return e.hanging(hang, s, c); },
        [&](const Outcome& o) { return HangingError(hang, o, ref); }, cap));
  }

  std::printf(
      "\naccuracy: cantilever tip against the elastica; hanging: largest distance of any "
      "sub-segment centre from the reference at any sample; %% of L\n");
  std::printf(
      "| engine         | scene      | setting              |     step | iter. |"
      " error %% of L | ms per s   |\n");
  std::printf("| --- | --- | --- | --- | --- | --- | --- |\n");
  for (size_t i = 0; i < engines.size(); ++i) {
    PrintRows(cant_s[i]);
    PrintRows(hang_s[i]);
  }
  std::printf("\n");
  for (size_t i = 1; i < engines.size(); ++i) Ratio("hanging: ", hang_s[0], hang_s[i], engines[i].name);
  for (size_t i = 1; i < engines.size(); ++i) Ratio("", cant_s[0], cant_s[i], engines[i].name);
  return 0;
}

}  // namespace
}  // namespace cablepath::peers

int main(int argc, char** argv) {
  // Optional arguments: the wall-time cap per setting in seconds (default 20), and a peer's name
  // (or part of it) to run only that peer beside cablepath.
  const double cap = argc > 1 ? std::atof(argv[1]) : 20.0;
  const std::string only = argc > 2 ? argv[2] : "";
  try {
    return cablepath::peers::Main(cap, only);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cablepath_peers: %s\n", e.what());
    return 1;
  }
}
