// cablepath engine (internal): the contents of a ChainWorkspace, the scratch memory the step's
// stages (engine/stages.h) work in. Not installed: not part of the API.
#pragma once

#include <vector>

#include "engine/cholesky6.h"
#include "engine/contact_pass.h"
#include "engine/joint_core.h"
#include "engine/solver.h"

namespace cablepath::internal {

// Jacobian blocks of one joint: J_a = [[-rt, ba], [0, -g]], J_b = [[rt, bb], [0, g]] (rows: the
// constraint's translation then rotation; columns: dp then dtheta, world frame).
struct JointRows {
  Mat3 rt, ba, bb, g;
};

struct Scratch {
  explicit Scratch(const ChainModel& model);

  // Per body: the poses at the substep's start (the dynamic step keeps them in its arrays, and
  // here only while a lane waits for the other lanes' solves; the static solve, the Eigen
  // Predict and the stage form of SolveContacts here).
  std::vector<Vec3> p_prev;
  std::vector<Quat> q_prev;
  std::vector<Pose> kin_start;  // kinematic body pose at the start of the step
  // 1/(kg m^2), world, with the joints' tension: from the stage form of the dynamic joint solve
  // (stages::SolveJoints) where the chain has contacts, for the stage form of SolveContacts (the
  // step's contact pass reads the arrays' own, engine/contact_pass.h).
  std::vector<Mat3> inv_inertia_world;
  // The joints' tension about each body's centre (N m/rad, world; engine/stages.h), set by
  // TensionStiffness: at a substep's start where a constant load has a torque (Predict), and at
  // every implicit step of the static solve; `tensioned` where it is not zero.
  std::vector<Mat3> tension_stiffness;
  std::vector<char> tensioned;
  double substep_h = 0.0;  // s, the dynamic step's substep (the static solve's pseudo-step there)
  // Per joint.
  // Accumulated multipliers this substep: the static solve's; the dynamic step's are in its arrays
  // (here only while a lane waits for the other lanes' solves).
  std::vector<Vec6> lambda;
  // The static solve's joint solve (Eigen blocks; engine/solver.cpp):
  std::vector<Vec6> constraint;   // C(x)
  std::vector<JointRows> rows;    // Jacobian blocks
  std::vector<Mat6> schur_solve;  // Y_j = L_j^{-1} E_j (E_j: off-diagonal block)
  std::vector<Cholesky6> factor;
  std::vector<Vec6> y, dlambda;  // y: forward-solved right-hand side z_j
  int factor_failed = -1;        // first joint whose S_j had a non-positive pivot, or -1
  // The dynamic joint solve's arrays (engine/joint_core.h), one chain.
  CoreArrays<double> core;
  // Contacts of this substep (from the ContactSource), their multipliers, and the contact pass's
  // groups of them (engine/contact_pass.h; `contact_last` its scratch).
  std::vector<ContactPlane> contacts;
  std::vector<ContactLambda> contact_lambda;
  std::vector<contacts::Group> contact_groups;
  std::vector<int> contact_last;
};

}  // namespace cablepath::internal
