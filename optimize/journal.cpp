#include "optimize/journal.h"

#include <cstdio>
#include <exception>
#include <stdexcept>

namespace cablepath {

PvJournal::PvJournal(const std::vector<CheckpointId>& ids, const std::string& dir) {
  if (dir.empty() || ids.empty()) return;
  for (const CheckpointId& id : ids) {
    files_.push_back(std::make_unique<Checkpoint>(dir, id.name, id.fingerprint, id.num_pvs));
    for (const std::string& w : files_.back()->warnings()) std::fprintf(stderr, "cablepath: warning: %s\n", w.c_str());
    names_.push_back(id.name);
  }
  syncer_ = std::thread([this] {
    std::unique_lock<std::mutex> lock(sync_mu_);
    while (!stop_) {
      sync_cv_.wait_for(lock, kSyncDelay, [this] { return stop_; });
      SyncAll();
    }
  });
}

PvJournal::~PvJournal() {
  if (!syncer_.joinable()) return;
  {
    std::lock_guard<std::mutex> lock(sync_mu_);
    stop_ = true;
  }
  sync_cv_.notify_all();
  syncer_.join();  // its last round synced what was left
}

template <typename F>
void PvJournal::Guard(F&& f) {
  if (!on() || failed()) return;
  try {
    f();
  } catch (const std::exception& e) {
    Fail(e.what());
  }
}

void PvJournal::Begin(int part, int64_t index) {
  Guard([&] { files_[part]->Begin(index); });
}

void PvJournal::Finish(int part, int64_t index, const RunRecord& r) {
  Guard([&] { files_[part]->Append(index, r, false); });
}

void PvJournal::Flush() {
  if (!on()) return;
  std::lock_guard<std::mutex> lock(sync_mu_);
  SyncAll();
}

void PvJournal::Rethrow() const {
  if (!failed()) return;
  std::lock_guard<std::mutex> lock(error_mu_);
  throw std::runtime_error(error_ + " (the study stopped; the PVs written so far are kept)");
}

void PvJournal::Fail(const std::string& why) {
  std::lock_guard<std::mutex> lock(error_mu_);
  if (failed_) return;
  error_ = why;
  failed_ = true;
}

void PvJournal::SyncAll() {
  for (const auto& f : files_) try {
      f->Sync();
    } catch (const std::exception& e) {
      Fail(e.what());
    }
}

}  // namespace cablepath
