// Fuzzes LoadMotionCsv against the Viper 850 (J1..J6): errors must be std::exceptions naming the
// line; no crash, no unbounded allocation (the sample limit).
#include <stdexcept>

#include "robot/motion.h"
#include "robot/urdf_loader.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const cablepath::RobotModel robot = cablepath::LoadUrdf(std::string(CABLEPATH_SOURCE_DIR) +
                                                                 "/data/robots/viper850/viper850.urdf");
  const std::string path = cablepath::fuzz::WriteInput(data, size, "m.csv");
  try {
    cablepath::LoadMotionCsv(path, robot, 0.01);
  } catch (const std::exception&) {
  }
  return 0;
}
