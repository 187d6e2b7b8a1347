// cablepath optimize (internal): the checkpoints of one motion's PVs as the optimizer writes them
// (optimize/pipeline.cpp), each file an optimize/checkpoint.h Checkpoint.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "optimize/checkpoint.h"
#include "optimize/pipeline.h"

namespace cablepath {

// The checkpoints of one motion's PVs, one per part (a segment, or the whole cable): Begin before
// a PV is simulated, Finish after. The first write that fails stops the study (no PV is started
// after it) and is thrown by Rethrow, naming the file and errno. Calls are serialised by the
// caller. A record is written before Finish returns (a crashed or killed worker leaves it in the
// page cache, where the supervisor and the rerun read it) and synced to the disk by a thread of
// the journal's own every kSyncDelay, one fdatasync for every record that came in meanwhile: a
// sync per record in the caller's critical section took 2.0 s (10 164 syncs) of a 9.4 s pruned
// default study on one thread, and stalled the other thread's journal. Flush syncs at once.
class PvJournal {
 public:
  static constexpr std::chrono::milliseconds kSyncDelay{50};

  // The checkpoints `ids` (StudyCheckpoints) in `dir`, opened (their warnings printed on stderr);
  // none, and no thread, with `dir` empty or no ids: then every call does nothing.
  PvJournal(const std::vector<CheckpointId>& ids, const std::string& dir);
  ~PvJournal();  // the syncing thread's last round syncs what is left
  PvJournal(const PvJournal&) = delete;
  PvJournal& operator=(const PvJournal&) = delete;

  bool on() const { return !files_.empty(); }
  const std::map<int64_t, RunRecord>& Finished(int part) const { return files_[part]->finished(); }
  const std::string& Name(int part) const { return names_[part]; }
  // Syncs made of part's file so far (for tests).
  int64_t Syncs(int part) const { return files_[part]->syncs(); }
  bool failed() const { return failed_.load(); }
  void Begin(int part, int64_t index);
  void Finish(int part, int64_t index, const RunRecord& r);
  // Every record written so far synced (a failed sync stops the study, as a failed write).
  void Flush();
  // Throws the first failure (std::runtime_error) if there was one.
  void Rethrow() const;

 private:
  template <typename F>
  void Guard(F&& f);
  void Fail(const std::string& why);
  void SyncAll();  // under sync_mu_
  std::vector<std::unique_ptr<Checkpoint>> files_;
  std::vector<std::string> names_;
  mutable std::mutex error_mu_;
  std::string error_;  // the first failure; set once, before failed_
  std::atomic<bool> failed_{false};
  mutable std::mutex sync_mu_;
  std::condition_variable sync_cv_;
  bool stop_ = false;
  std::thread syncer_;
};

}  // namespace cablepath
