#include "optimize/supervisor.h"

#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <stdexcept>

#include "optimize/checkpoint.h"

namespace cablepath {
namespace {

bool IsStopSignal(int sig) { return sig == SIGINT || sig == SIGTERM || sig == SIGHUP || sig == SIGKILL; }

// Runs the worker in a child; returns the wait status.
int ForkWorker(const std::function<int(const std::set<PvKey>&)>& worker, const std::set<PvKey>& isolate) {
  std::cout.flush();
  std::cerr.flush();
  std::fflush(nullptr);
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error(std::string("cannot start the worker process: ") + std::strerror(errno));
  if (pid == 0) {
    int rc = 2;
    try {
      rc = worker(isolate);
    } catch (const std::exception& e) {
      std::cerr << "cablepath optimize: error: " << e.what() << "\n";
    }
    std::cout.flush();
    std::cerr.flush();
    std::fflush(nullptr);
    ::_exit(rc);
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) throw std::runtime_error(std::string("cannot wait for the worker: ") + std::strerror(errno));
  return status;
}

}  // namespace

int RunSupervised(const std::function<int(const std::set<PvKey>& isolate)>& worker, const SuperviseOptions& options) {
  std::set<PvKey> isolate;
  for (int restart = 0;; ++restart) {
    const int status = ForkWorker(worker, isolate);
    if (WIFEXITED(status)) return WEXITSTATUS(status);
    if (!WIFSIGNALED(status)) return 3;
    const int sig = WTERMSIG(status);
    if (IsStopSignal(sig)) return 128 + sig;
    // A crash: which PVs were in flight?
    std::vector<std::pair<const CheckpointId*, int64_t>> in_flight;
    std::set<PvKey> finished;
    for (const CheckpointId& id : options.checkpoints) {
      const Checkpoint::Contents c = Checkpoint::Inspect(options.checkpoint_dir, id.name, id.fingerprint, id.num_pvs);
      for (int64_t i : c.in_flight) in_flight.push_back({&id, i});
      for (int64_t i : c.finished) finished.insert({id.name, i});
    }
    const std::string died = "the worker process died of signal " + std::to_string(sig) + " (" + strsignal(sig) + ")";
    if (in_flight.empty()) {
      std::cerr << "cablepath optimize: error: " << died << " outside any PV\n";
      return 3;
    }
    if (restart >= options.max_restarts) {
      std::cerr << "cablepath optimize: error: " << died << "; " << restart << " restarts already, giving up\n";
      return 3;
    }
    for (auto it = isolate.begin(); it != isolate.end();) it = finished.count(*it) ? isolate.erase(it) : std::next(it);
    if (in_flight.size() == 1) {
      const auto& [id, index] = in_flight.front();
      RunRecord r;
      r.status = RunStatus::kCrashed;
      r.min_curvature.value = INFINITY;  // nothing measured: only the status fails it
      r.message = died + " while simulating this PV";
      Checkpoint ckpt(options.checkpoint_dir, id->name, id->fingerprint, id->num_pvs);
      ckpt.Append(index, r);
      isolate.erase({id->name, index});
      std::cerr << "cablepath optimize: warning: " << died << " while simulating PV " << index << " of " << id->name
                << "; it is recorded as crashed and the study goes on\n";
    } else {
      for (const auto& [id, index] : in_flight) isolate.insert({id->name, index});
      std::cerr << "cablepath optimize: warning: " << died << " with " << in_flight.size()
                << " PVs in flight; they are simulated again one at a time\n";
    }
  }
}

}  // namespace cablepath
