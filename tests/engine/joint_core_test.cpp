// The dynamic joint solve's core (engine/joint_core.h) for one chain against the same core on a
// lane of four: one chain assembles its inner joints four at a time (JointRuns) and forms its
// Schur updates and forward solves four and two entries at a time, and each must give the bits of
// the joint-by-joint, entry-by-entry loops. The references are the core with its runs switched off
// (the joint-by-joint assembly) and lane 0 of a four-lane batch (scalar entries in each lane), on
// chains whose masses, compliances and damping differ from joint to joint; compared by memcmp.
#include "engine/joint_core.h"

#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "engine/chain.h"

#pragma GCC diagnostic ignored "-Wpsabi"  // Packs by value in the test's own helpers

namespace cablepath {
namespace {

using internal::CoreArrays;
using lanes::Pack;

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// A cable of n sub-segments along x, each joint and body with its own constants: the first body a
// guide (kinematic) or, `free_start`, free; the last a guide too (`clamped_end`, as between two
// guides) or free; `curved`: every joint with a rest rotation of its own.
ChainModel Cable(int n, bool clamped_end, std::mt19937_64& rng, bool curved = false, bool free_start = false) {
  std::uniform_real_distribution<double> u(0.5, 1.5);
  std::vector<BodySpec> bodies(n + 1);
  bodies[0].kinematic = !free_start;
  bodies[n].kinematic = clamped_end;
  for (int i = 0; i <= n; ++i) {
    bodies[i].mass = 4e-4 * u(rng);
    bodies[i].inertia = Vec3(3e-9, 1e-8, 1e-8) * u(rng);
  }
  std::vector<JointSpec> joints(n);
  for (auto& j : joints) {
    const double k = 1e7 * u(rng), c = 5e2 * u(rng);  // equal x, y, z springs: world rows
    j.anchor_a = Vec3(0.0025 * u(rng), 1e-4 * (u(rng) - 1.0), 0);
    j.anchor_b = Vec3(-0.0025 * u(rng), 0, 1e-4 * (u(rng) - 1.0));
    if (curved) j.rest_rotation = Quat(1.0, 0.01 * (u(rng) - 1.0), 0.02 * (u(rng) - 1.0), 0.0).normalized();
    j.stiffness << k, k, k, 1.5 * u(rng), 7.1e-2 * u(rng), 7.1e-2 * u(rng);
    j.damping << c, c, c, 5e-2 * u(rng), 5e-2 * u(rng), 5e-2 * u(rng);
  }
  return ChainModel(bodies, joints, Vec3(0, 0, -9.8));
}

// One chain's inputs to the core: poses near the straight cable, moved a little this substep,
// multipliers so far.
struct Inputs {
  std::vector<std::array<double, 3>> p, p_prev;
  std::vector<std::array<double, 4>> q, q_prev;
  std::vector<std::array<double, 6>> lambda;
};

Inputs RandomInputs(int nb, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Inputs in;
  in.p.resize(nb), in.p_prev.resize(nb), in.q.resize(nb), in.q_prev.resize(nb), in.lambda.resize(nb - 1);
  for (int i = 0; i < nb; ++i) {
    for (int k = 0; k < 3; ++k) {
      // Stretched 5 % on average (most joints pull, the joints' tension) but for the anchors'
      // spread (some push).
      in.p_prev[i][k] = (k == 0 ? 0.00525 * i : 0.0) + 2e-4 * u(rng);
      in.p[i][k] = in.p_prev[i][k] + 1e-5 * u(rng);
    }
    Quat a(1.0, 0.05 * u(rng), 0.05 * u(rng), 0.05 * u(rng));
    a.normalize();
    Quat b = a * Quat(1.0, 1e-3 * u(rng), 1e-3 * u(rng), 1e-3 * u(rng));
    b.normalize();
    in.q_prev[i] = {a.x(), a.y(), a.z(), a.w()};
    in.q[i] = {b.x(), b.y(), b.z(), b.w()};
  }
  for (auto& l : in.lambda)
    for (double& x : l) x = 1e-4 * u(rng);
  return in;
}

template <class V>
void Fill(CoreArrays<V>& ca, int lane, const Inputs& in) {
  for (size_t i = 0; i < in.p.size(); ++i) {
    for (int k = 0; k < 3; ++k)
      lanes::Put(ca.p[i][k], lane, in.p[i][k]), lanes::Put(ca.p_prev[i][k], lane, in.p_prev[i][k]);
    for (int k = 0; k < 4; ++k)
      lanes::Put(ca.q[i][k], lane, in.q[i][k]), lanes::Put(ca.q_prev[i][k], lane, in.q_prev[i][k]);
  }
  for (size_t j = 0; j < in.lambda.size(); ++j)
    for (int k = 0; k < 6; ++k) lanes::Put(ca.lambda[j][k], lane, in.lambda[j][k]);
}

// Every output of the core (and the factorisation it forms on the way), lane `lane` of `b`
// against `a`: the first entry that differs, or "" where none does.
template <class V>
std::string FirstDifference(const CoreArrays<double>& a, const CoreArrays<V>& b, int lane) {
  std::string diff;
  const auto same = [&](double x, const auto& y, const std::string& name, size_t at) {
    if (!diff.empty() || SameBits(x, lanes::Get(y, lane))) return;
    diff = name + "[" + std::to_string(at) + "] " + std::to_string(x) + " vs " + std::to_string(lanes::Get(y, lane));
  };
  for (size_t i = 0; i < a.p.size(); ++i) {
    for (int k = 0; k < 3; ++k) same(a.p[i][k], b.p[i][k], "p", i);
    for (int k = 0; k < 4; ++k) same(a.q[i][k], b.q[i][k], "q", i);
    for (int k = 0; k < 6; ++k) same(a.dx[i][k], b.dx[i][k], "dx", i);
    for (int k = 0; k < 9; ++k) same(a.inv_inertia[i][k], b.inv_inertia[i][k], "inv_inertia", i);
  }
  for (size_t j = 0; j < a.lambda.size(); ++j) {
    for (int k = 0; k < 6; ++k) {
      same(a.lambda[j][k], b.lambda[j][k], "lambda", j);
      same(a.dlambda[j][k], b.dlambda[j][k], "dlambda", j);
      same(a.y[j][k], b.y[j][k], "z", j);
      same(a.inv_diag[j][k], b.inv_diag[j][k], "inv_diag", j);
    }
    for (int k = 0; k < 21; ++k) same(a.l[j][k], b.l[j][k], "L", j);
    for (int k = 0; k < 36; ++k) same(a.y_mat[j][k], b.y_mat[j][k], "Y", j);
  }
  return diff;
}

TEST(JointCore, OneChainInRunsGivesTheJointByJointAndTheBatchLanesBits) {
  std::mt19937_64 rng(20261215);
  int with_runs = 0;
  // Short chains (no runs), runs of exactly count joints (n = 10, 30) and a last run shorter
  // (spare elements); both ends clamped, a free end, rest rotations, or a free first body.
  for (int n : {6, 9, 10, 11, 12, 13, 30, 37, 60, 61}) {
    for (int variant = 0; variant < 4; ++variant) {
      const bool clamped_end = variant != 1, curved = variant == 2, free_start = variant == 3;
      const ChainModel m = Cable(n, clamped_end, rng, curved, free_start);
      const int nb = m.num_bodies();
      CoreArrays<double> one(nb, n), alone(nb, n);
      alone.runs.reset();  // joint by joint
      CoreArrays<Pack> batch(nb, n);
      const bool runs = internal::core::RunsApply(m, one.runs.get());
      EXPECT_EQ(runs, n - 2 >= 8) << n;  // every inner joint has world rows and two free bodies
      with_runs += runs;
      for (int trial = 0; trial < 6; ++trial) {
        const Inputs in = RandomInputs(nb, rng);
        Fill(one, 0, in), Fill(alone, 0, in), Fill(batch, 0, in);
        for (int l = 1; l < 4; ++l) Fill(batch, l, RandomInputs(nb, rng));
        const bool damped = trial % 2 == 0;
        // Two solves of one substep: the second reuses the tension the first formed.
        one.tension_ready = alone.tension_ready = batch.tension_ready = false;
        for (int solve = 0; solve < 2; ++solve) {
          int f1 = -1, f2 = -1, fb[4] = {-1, -1, -1, -1};
          internal::core::SolveCore(m, one, 1e-3, damped, &f1);
          internal::core::SolveCore(m, alone, 1e-3, damped, &f2);
          internal::core::SolveCore(m, batch, 1e-3, damped, fb);
          const std::string what = "n " + std::to_string(n) + (clamped_end ? " clamped" : " free end") +
                                   (curved ? " curved" : "") + (free_start ? " free start" : "") + ", trial " +
                                   std::to_string(trial) + ", solve " + std::to_string(solve);
          EXPECT_EQ(f1, -1) << what;
          EXPECT_EQ(f1, f2) << what;
          EXPECT_EQ(f1, fb[0]) << what;
          ASSERT_EQ(FirstDifference(one, alone, 0), "") << what << ": runs against joint by joint";
          ASSERT_EQ(FirstDifference(one, batch, 0), "") << what << ": one chain against lane 0 of four";
        }
      }
    }
  }
  EXPECT_EQ(with_runs, 32);  // n = 10, 11, 12, 13, 30, 37, 60, 61, each in four variants
}

// A guide inside the chain (a whole cable's) or springs that differ by axis: joint by joint.
TEST(JointCore, RunsNeedWorldRowsAndFreeBodies) {
  std::mt19937_64 rng(7);
  ChainModel plain = Cable(40, true, rng);
  CoreArrays<double> ca(plain.num_bodies(), 40);
  const internal::JointRuns* runs = ca.runs.get();
  EXPECT_TRUE(internal::core::RunsApply(plain, runs));
  EXPECT_EQ(CoreArrays<double>(10, 9).runs, nullptr);  // seven inner joints: fewer than two per run
  std::vector<BodySpec> bodies(41);
  std::vector<JointSpec> joints(40);
  for (int i = 0; i <= 40; ++i) {
    bodies[i].kinematic = i == 0 || i == 40 || i == 20;
    bodies[i].mass = 4e-4;
    bodies[i].inertia = Vec3(3e-9, 1e-8, 1e-8);
  }
  for (auto& j : joints) {
    j.anchor_a = Vec3(0.0025, 0, 0);
    j.anchor_b = Vec3(-0.0025, 0, 0);
    j.stiffness << 1e7, 1e7, 1e7, 1.5, 7.1e-2, 7.1e-2;
  }
  EXPECT_FALSE(internal::core::RunsApply(ChainModel(bodies, joints, Vec3::Zero()), runs));
  bodies[20].kinematic = false;
  EXPECT_TRUE(internal::core::RunsApply(ChainModel(bodies, joints, Vec3::Zero()), runs));
  joints[7].rest_rotation = Quat(1.0, 0.01, 0.0, 0.0).normalized();  // one curved joint among straight ones
  EXPECT_FALSE(internal::core::RunsApply(ChainModel(bodies, joints, Vec3::Zero()), runs));
  joints[7].rest_rotation = Quat::Identity();
  joints[40 - 1].stiffness[1] = 2e7;  // the last joint: the next of an inner joint
  EXPECT_FALSE(internal::core::RunsApply(ChainModel(bodies, joints, Vec3::Zero()), runs));
}

}  // namespace
}  // namespace cablepath
