// cablepath cable: physical properties of a cable and its discretisation (paper, Appendix and
// Section 3.3). Defaults are the paper's values for the AWG28x5P cable; mass per metre is not in
// the paper and is a documented assumption (docs/MODEL.md).
#pragma once

#include "engine/math.h"

namespace cablepath {

// The most sub-segments one segment of a cable may have (50 m at the 5 mm pitch): the scenario's
// bound (optimize/scenario.h, ScenarioLimits::kMaxSubSegments), and the cantilever's, the
// calibration's sag and twist cables' and Python's.
inline constexpr int kMaxSubSegmentsPerSegment = 10000;

struct CableProperties {
  double pitch = 0.005;             // m, sub-segment pitch l_ss (Sec. 3.3: 3.5 mm cylinder + 1.5 mm joint)
  double cylinder_length = 0.0035;  // m, rigid cylinder of a sub-segment (collision geometry)
  double diameter = 0.008;          // m, cable diameter (Sec. 3.3)
  double mass_per_length = 0.08;    // kg/m, assumption: not given in the paper
  double stiffness_xyz = 1.0e7;     // N/m, kappa_x,y,z (Appendix)
  double stiffness_twist = 1.5;     // N m/rad, kappa_phi (Appendix, from kappa'_phi = kappa_phi / N)
  double stiffness_bend = 7.1e-2;   // N m/rad, kappa_theta = kappa_psi (Appendix)
  double damping_xyz = 5.0e2;       // N s/m, zeta_x,y,z (Appendix)
  double damping_rot = 5.0e-2;      // N m s/rad, zeta_phi,theta,psi (Appendix)
  double friction = 0.3;            // Coulomb coefficient against the arm and fixtures (assumption)

  // Throws std::invalid_argument naming the field and its value.
  void Validate() const;

  // Continuum equivalents of one joint's springs (docs/MODEL.md): EI = kappa_theta l_ss,
  // GJ = kappa_phi l_ss, EA = kappa_x l_ss.
  double BendingRigidity() const { return stiffness_bend * pitch; }     // N m^2
  double TorsionalRigidity() const { return stiffness_twist * pitch; }  // N m^2
  double AxialRigidity() const { return stiffness_xyz * pitch; }        // N
};

}  // namespace cablepath
