// Fuzzes LoadScenario: any text must load or throw a std::exception naming what is wrong; it
// must never crash, hang or allocate without bound. The input is written as s.yaml beside a copy
// of the Viper 850 URDF (robot.urdf), which the seeds name.
#include <filesystem>
#include <stdexcept>

#include "optimize/scenario.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const bool copied = [] {
    std::filesystem::copy_file(std::string(CABLEPATH_SOURCE_DIR) + "/data/robots/viper850/viper850.urdf",
                               cablepath::fuzz::Folder() + "/robot.urdf",
                               std::filesystem::copy_options::overwrite_existing);
    return true;
  }();
  (void)copied;
  const std::string path = cablepath::fuzz::WriteInput(data, size, "s.yaml");
  try {
    cablepath::LoadScenario(path);
  } catch (const std::exception&) {
  }
  return 0;
}
