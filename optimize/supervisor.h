// cablepath optimize: the supervisor that keeps one candidate from ending a study
// (docs/RELIABILITY.md, "A crashing candidate"). The study runs in a worker process (fork); the
// worker journals every PV it starts in the checkpoints (synced to disk) before simulating it.
// When the worker dies of a signal (an FCL/libccd assertion's abort, a segmentation fault, the
// kernel's out-of-memory killer), the supervisor reads the journals: a single PV in flight gets a
// `crashed` record and the worker is restarted from the checkpoints; several PVs in flight (one per
// thread) are simulated first and one at a time by the next worker, so that a second crash names
// the PV at fault. A PV still running after SuperviseOptions::pv_timeout seconds (a hang) is
// named by the worker's watch table (memory shared with the supervisor): the worker is killed, that
// PV gets a `crashed` record and the others are simulated again. The other PVs' records are those
// of an unfaulted run.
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
  // s of wall-clock time one PV may run before it is taken as hung (0: never). The default is
  // about a thousand times what a PV of the paper's study takes (docs/RELIABILITY.md, "Limits").
  double pv_timeout = 600.0;
  static constexpr double kMaxPvTimeout = 1e6;  // s: the largest `--pv-timeout` accepted
};

// Runs `worker(isolate)` in a child process until it exits, restarting it after crashes and hangs
// as above, and returns its exit code: 128 + signal if the run was stopped (SIGINT, SIGTERM or
// SIGHUP, to the supervisor, which passes it on, or to the worker); 3 if the worker crashed outside
// any PV. A worker killed by SIGKILL that the supervisor did not send (the out-of-memory killer)
// is a crash. The worker dies with the supervisor. The worker must not have started threads
// before the call (fork copies only the calling thread). Throws std::runtime_error if the
// checkpoints cannot be read or written.
int RunSupervised(const std::function<int(const std::set<PvKey>& isolate)>& worker, const SuperviseOptions& options);

// The worker's side of the hang watch: the PVs this thread (OpenMP thread number) simulates from
// now on, by checkpoint name and the first one's index, `count` of them stepped together (their
// time-out is count times one PV's), and their end. No-ops outside a supervised worker.
void WatchPvBegin(const std::string& checkpoint, int64_t index, int count = 1);
void WatchPvEnd();

}  // namespace cablepath
