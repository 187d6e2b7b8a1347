// cablepath optimize: checkpoints of finished PVs. One append-only text file per motion and
// segment; each line holds one PV's record with every number as a C99 hex float (exact), and
// ends with a marker so that a line cut short by an interruption is recognised and ignored.
#pragma once

#include <cstdint>
#include <cstdio>
#include <map>
#include <string>

#include "sim/cable_run.h"

namespace cablepath {

class Checkpoint {
 public:
  // Opens (creating folders) `dir/<name>.ckpt`. If the file exists it must carry the same
  // `fingerprint` (else std::runtime_error naming the file); its complete lines are read back.
  Checkpoint(const std::string& dir, const std::string& name, uint64_t fingerprint);
  ~Checkpoint();
  Checkpoint(const Checkpoint&) = delete;
  Checkpoint& operator=(const Checkpoint&) = delete;

  const std::map<int, RunRecord>& finished() const { return finished_; }
  // Appends one PV and flushes it to the file. Not thread-safe: call from one thread at a time.
  void Append(int index, const RunRecord& record);

  static uint64_t Fingerprint(const std::string& text);

 private:
  std::string path_;
  std::FILE* file_ = nullptr;
  std::map<int, RunRecord> finished_;
};

}  // namespace cablepath
