// cablepath optimize: the supervisor that keeps one candidate from ending a study
// (docs/RELIABILITY.md, "A crashing candidate"). The study runs in a worker process (fork); the
// worker journals every PV it starts in the checkpoints (synced to disk) before simulating it.
// When the worker dies of a signal (an FCL/libccd assertion's abort, a segmentation fault), the
// supervisor reads the journals: a single PV in flight gets a `crashed` record and the worker is
// restarted from the checkpoints; several PVs in flight (one per thread) are simulated first and
// one at a time by the next worker, so that a second crash names the PV at fault. The other PVs'
// records are those of an unfaulted run.
#pragma once

#include <cstdint>
#include <functional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "optimize/pipeline.h"

namespace cablepath {

using PvKey = std::pair<std::string, int64_t>;  // checkpoint name, PV index

struct SuperviseOptions {
  std::string checkpoint_dir;
  std::vector<CheckpointId> checkpoints;  // every checkpoint the worker writes (StudyCheckpoints)
  int max_restarts = 10000;
};

// Runs `worker(isolate)` in a child process until it exits, restarting it after crashes as above,
// and returns its exit code (128 + signal if it was stopped by SIGINT, SIGTERM, SIGHUP or SIGKILL,
// which are not crashes; 3 if it crashed outside any PV). The worker must not have started
// threads before the call (fork copies only the calling thread). Throws std::runtime_error if the
// checkpoints cannot be read or written.
int RunSupervised(const std::function<int(const std::set<PvKey>& isolate)>& worker, const SuperviseOptions& options);

}  // namespace cablepath
