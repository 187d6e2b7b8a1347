#include "cable/properties.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace cablepath {

void CableProperties::Validate() const {
  auto positive = [](const char* name, double v) {
    if (std::isfinite(v) && v > 0.0) return;
    std::ostringstream os;
    os << "invalid cable property " << name << " = " << v << " (must be finite and > 0)";
    throw std::invalid_argument(os.str());
  };
  positive("pitch [m]", pitch);
  positive("cylinder_length [m]", cylinder_length);
  positive("diameter [m]", diameter);
  positive("mass_per_length [kg/m]", mass_per_length);
  positive("stiffness_xyz [N/m]", stiffness_xyz);
  positive("stiffness_twist [N m/rad]", stiffness_twist);
  positive("stiffness_bend [N m/rad]", stiffness_bend);
  if (!(std::isfinite(damping_xyz) && damping_xyz >= 0.0) || !(std::isfinite(damping_rot) && damping_rot >= 0.0) ||
      !(std::isfinite(friction) && friction >= 0.0)) {
    std::ostringstream os;
    os << "invalid cable property damping_xyz/damping_rot/friction = " << damping_xyz << "/" << damping_rot << "/"
       << friction << " (must be finite and >= 0)";
    throw std::invalid_argument(os.str());
  }
  if (cylinder_length > pitch) {
    std::ostringstream os;
    os << "invalid cable property cylinder_length [m] = " << cylinder_length << " (longer than pitch " << pitch << ")";
    throw std::invalid_argument(os.str());
  }
}

}  // namespace cablepath
