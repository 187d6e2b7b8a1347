// cablepath optimize: checkpoints of finished PVs (docs/RELIABILITY.md). One append-only JSON
// Lines file per motion and segment: a header naming the format and the study's fingerprint,
// then one line per event: a PV's record when it finishes, and a `begin` line (written, not
// synced) before a PV is simulated, so that the optimize supervisor knows which PVs a crashed
// worker had in flight. Every line carries a CRC-32 of its fields and the fingerprint: a line cut short, a
// flipped byte or a line copied from another study's checkpoint fails the check, is dropped with
// a warning, and its PV is simulated again. Numbers are C99 hex floats (exact), statuses names.
#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "sim/cable_run.h"

namespace cablepath {

class Checkpoint {
 public:
  // Opens (creating folders) `dir/<name>.ckpt` for PV indices 0 .. num_pvs - 1. An existing file
  // whose header carries another fingerprint belongs to another study (other inputs or another
  // build): std::runtime_error naming the file. Otherwise its valid records are read back and the
  // file is rewritten atomically with only those (dropped lines are reported in warnings()).
  // Throws std::runtime_error naming the file and errno if it cannot be read or written.
  Checkpoint(const std::string& dir, const std::string& name, uint64_t fingerprint, int64_t num_pvs);
  ~Checkpoint();
  Checkpoint(const Checkpoint&) = delete;
  Checkpoint& operator=(const Checkpoint&) = delete;

  const std::map<int64_t, RunRecord>& finished() const { return finished_; }
  const std::vector<std::string>& warnings() const { return warnings_; }
  const std::string& path() const { return path_; }

  // Journals that PV `index` is about to be simulated (written before it returns; not synced:
  // the supervisor reads it on the same running system). Appends PV `index`'s record (written
  // before it returns, and synced to the disk before it returns unless `sync` is false: then
  // Sync syncs it). Both throw std::runtime_error naming the file and errno when the write fails.
  // Not thread-safe: call from one thread at a time.
  void Begin(int64_t index);
  void Append(int64_t index, const RunRecord& record, bool sync = true);
  // Syncs the records Append wrote unsynced (one fdatasync for all; none if there are none). May
  // run beside Begin and Append on another thread (what they write after it began is left to the
  // next Sync). Throws std::runtime_error naming the file and errno.
  void Sync();
  // Whether records are written and not yet synced, and the syncs made (for tests).
  bool unsynced() const { return unsynced_.load(); }
  int64_t syncs() const { return syncs_.load(); }

  // What a checkpoint file holds, read without changing it: finished PVs, and PVs begun since
  // the file was last opened by a Checkpoint and not finished. Missing file: both empty.
  struct Contents {
    std::set<int64_t> finished, in_flight;
  };
  static Contents Inspect(const std::string& dir, const std::string& name, uint64_t fingerprint, int64_t num_pvs);

  // A checkpoint written for other inputs or another build (its intact header names another
  // fingerprint than `fingerprint`) renamed to `dir/<name>.ckpt.<its fingerprint>.stale` (or
  // `.stale.N` after an earlier one), so that a new study starts afresh without losing it: the
  // new path, or "" if there is no such file (a damaged header is the constructor's to report).
  // Throws std::runtime_error naming the file if it cannot be read or renamed.
  static std::string SetAsideStale(const std::string& dir, const std::string& name, uint64_t fingerprint);

  // The record line and its parse, for tests and the fuzzer: Parse returns false (with the
  // reason) for anything but a line Format wrote with the same fingerprint.
  static std::string FormatRecord(uint64_t fingerprint, int64_t index, const RunRecord& r);
  static bool ParseRecord(uint64_t fingerprint, const std::string& line, int64_t num_pvs, int64_t* index, RunRecord* r,
                          std::string* why);
  static std::string PathOf(const std::string& dir, const std::string& name);
  // `json_object` (text) with a valid checksum for `fingerprint`, or "" if it is not a JSON
  // object: lets the fuzzer reach the field checks behind the checksum.
  static std::string SealForTesting(uint64_t fingerprint, const std::string& json_object);

 private:
  // Appends the line; `sync`: and waits for it to reach the disk (fdatasync).
  void WriteLine(const std::string& line, bool sync);
  std::string path_;
  uint64_t fingerprint_ = 0;
  int fd_ = -1;
  std::atomic<bool> unsynced_{false};
  std::atomic<int64_t> syncs_{0};
  std::map<int64_t, RunRecord> finished_;
  std::vector<std::string> warnings_;
};

}  // namespace cablepath
