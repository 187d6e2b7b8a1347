// cablepath cable: the inextensible planar elastica of a horizontally clamped cantilever under
// its own weight and a tip load, solved by shooting (the reference the cantilever command reports).
#pragma once

namespace cablepath {

struct ElasticaSolution {
  double tip_drop = 0.0;      // m, positive downwards
  double tip_reach = 0.0;     // m, horizontal distance of the tip from the clamp
  double clamp_moment = 0.0;  // N m, bending moment at the clamp
};

// EI theta'' = -V(s) cos(theta) with V(s) = w (L - s) + P, theta(0) = 0, theta'(L) = 0.
// length L [m], ei [N m^2], weight_per_length w [N/m], tip_load P [N] (downwards).
// Throws std::invalid_argument for non-positive L or EI, negative w or P, and std::domain_error
// where the shooting resolves no solution (loads far beyond w L^3 / EI and P L^2 / EI of 20).
ElasticaSolution SolveCantileverElastica(double length, double ei, double weight_per_length, double tip_load);

}  // namespace cablepath
