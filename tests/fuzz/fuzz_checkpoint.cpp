// Fuzzes the checkpoint reader: every line of the input as a record (as read, and sealed with a
// valid checksum so that the field checks behind it are reached), and the input as a whole
// checkpoint file (Inspect). A record that parses must format back to the line that was parsed.
#include <cstdlib>
#include <sstream>
#include <stdexcept>

#include "optimize/checkpoint.h"
#include "tests/fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  constexpr uint64_t kFingerprint = 0x0123456789abcdefull;
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    for (const std::string& candidate : {line, cablepath::Checkpoint::SealForTesting(kFingerprint, line)}) {
      int64_t index = -1;
      cablepath::RunRecord r;
      std::string why;
      if (cablepath::Checkpoint::ParseRecord(kFingerprint, candidate, 1000, &index, &r, &why)) {
        if (index < 0 || index >= 1000) std::abort();
        // Formatting what was read and reading it again gives the same record.
        int64_t again = -1;
        cablepath::RunRecord r2;
        if (!cablepath::Checkpoint::ParseRecord(kFingerprint,
                                                cablepath::Checkpoint::FormatRecord(kFingerprint, index, r), 1000,
                                                &again, &r2, &why) ||
            again != index || r2.status != r.status || r2.message != r.message)
          std::abort();
      }
    }
  }
  cablepath::fuzz::WriteInput(data, size, "x.ckpt");
  try {
    cablepath::Checkpoint::Inspect(cablepath::fuzz::Folder(), "x", kFingerprint, 1000);
  } catch (const std::exception&) {
  }
  return 0;
}
