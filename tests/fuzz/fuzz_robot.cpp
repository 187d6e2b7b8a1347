// Fuzzes the robot loader: an input starting with '<' is a URDF (LoadUrdf, which also loads the
// meshes it names from its folder), anything else an STL mesh (LoadMesh). Errors must be
// std::exceptions; no crash, no hang.
#include <stdexcept>

#include "robot/mesh.h"
#include "robot/urdf_loader.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const bool urdf = size > 0 && data[0] == '<';
  const std::string path = cablepath::fuzz::WriteInput(data, size, urdf ? "r.urdf" : "m.stl");
  try {
    if (urdf) {
      cablepath::LoadUrdf(path);
    } else {
      cablepath::LoadMesh(path, cablepath::Vec3::Ones());
    }
  } catch (const std::exception&) {
  }
  return 0;
}
