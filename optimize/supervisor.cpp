#include "optimize/supervisor.h"

#include <omp.h>
#include <poll.h>
#include <signal.h>
#include <sys/syscall.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <iterator>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <new>
#include <sstream>
#include <stdexcept>

#include "optimize/checkpoint.h"
#include "optimize/files.h"

namespace cablepath {
namespace {

// ---- The hang watch: one slot per worker thread, in memory shared by the supervisor and its worker.

struct WatchSlot {
  std::atomic<int64_t> started_ns{0};  // steady clock when the PV began; 0: no PV
  std::atomic<int64_t> index{-1};
  std::atomic<uint64_t> checkpoint{0};  // TextDigest of the checkpoint name
  std::atomic<int> count{1};            // PVs stepped together, from `index` on
};
static_assert(std::atomic<int64_t>::is_always_lock_free && std::atomic<uint64_t>::is_always_lock_free,
              "the watch table is shared between processes: its atomics must be lock-free");
constexpr int kWatchSlots = ScenarioLimits::kMaxThreads;
WatchSlot* g_watch = nullptr;  // mapped by RunSupervised before the first fork; null elsewhere

int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

WatchSlot* MapWatchTable() {
  void* p = ::mmap(nullptr, sizeof(WatchSlot) * kWatchSlots, PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
  if (p == MAP_FAILED)
    throw std::runtime_error(std::string("cannot map the worker's watch table: ") + std::strerror(errno));
  WatchSlot* slots = static_cast<WatchSlot*>(p);
  for (int i = 0; i < kWatchSlots; ++i) new (&slots[i]) WatchSlot();
  return slots;
}

void ClearWatchTable() {
  for (int i = 0; i < kWatchSlots; ++i) g_watch[i].started_ns.store(0, std::memory_order_release);
}

// PVs running for longer than `timeout_ns` each (a slot's `count` PVs stepped together: count
// times that): true with their checkpoint digest, the first one's index and their count.
bool FindHungPv(int64_t timeout_ns, uint64_t* checkpoint, int64_t* index, int* count, double* seconds) {
  const int64_t now = NowNs();
  for (int i = 0; i < kWatchSlots; ++i) {
    const int64_t started = g_watch[i].started_ns.load(std::memory_order_acquire);
    if (started == 0) continue;
    const int n = g_watch[i].count.load(std::memory_order_relaxed);
    if (now - started <= timeout_ns * n) continue;
    *count = n;
    *index = g_watch[i].index.load(std::memory_order_relaxed);
    *checkpoint = g_watch[i].checkpoint.load(std::memory_order_relaxed);
    if (g_watch[i].started_ns.load(std::memory_order_acquire) != started) continue;  // it moved on meanwhile
    *seconds = 1e-9 * static_cast<double>(now - started);
    return true;
  }
  return false;
}

// ---- Stop signals: the supervisor passes SIGINT, SIGTERM and SIGHUP on to its worker and stops.

volatile sig_atomic_t g_stop_signal = 0;
volatile sig_atomic_t g_worker_pid = 0;

extern "C" void PassStopSignalOn(int sig) {
  g_stop_signal = sig;
  if (g_worker_pid > 0) ::kill(static_cast<pid_t>(g_worker_pid), sig);
}

constexpr int kStopSignals[] = {SIGINT, SIGTERM, SIGHUP};

bool IsStopSignal(int sig) {
  return std::find(std::begin(kStopSignals), std::end(kStopSignals), sig) != std::end(kStopSignals);
}

// Installs PassStopSignalOn for the stop signals while it lives.
class StopSignalsPassedOn {
 public:
  StopSignalsPassedOn() {
    g_stop_signal = 0;
    struct sigaction sa {};
    sa.sa_handler = PassStopSignalOn;
    sigemptyset(&sa.sa_mask);
    for (size_t i = 0; i < std::size(kStopSignals); ++i) ::sigaction(kStopSignals[i], &sa, &old_[i]);
  }
  ~StopSignalsPassedOn() {
    for (size_t i = 0; i < std::size(kStopSignals); ++i) ::sigaction(kStopSignals[i], &old_[i], nullptr);
  }
  StopSignalsPassedOn(const StopSignalsPassedOn&) = delete;
  StopSignalsPassedOn& operator=(const StopSignalsPassedOn&) = delete;

 private:
  struct sigaction old_[std::size(kStopSignals)]{};
};

struct WorkerEnd {
  int status = 0;  // waitpid's
  bool hung = false;
  uint64_t hung_checkpoint = 0;
  int64_t hung_index = -1;
  int hung_count = 1;  // PVs stepped together in the hung slot
  double hung_seconds = 0.0;
};

// Runs the worker in a child and waits for it, killing it if a PV runs past `pv_timeout` s.
WorkerEnd ForkWorker(const std::function<int(const std::set<PvKey>&)>& worker, const std::set<PvKey>& isolate,
                     double pv_timeout) {
  std::cout.flush();
  std::cerr.flush();
  std::fflush(nullptr);
  ClearWatchTable();
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error(std::string("cannot start the worker process: ") + std::strerror(errno));
  if (pid == 0) {
    struct sigaction dfl {};
    dfl.sa_handler = SIG_DFL;
    sigemptyset(&dfl.sa_mask);
    for (int sig : kStopSignals) ::sigaction(sig, &dfl, nullptr);
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);  // never outlive the supervisor
    if (::getppid() != parent) ::_exit(128 + SIGKILL);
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
  g_worker_pid = pid;
  if (g_stop_signal != 0) ::kill(pid, g_stop_signal);  // a stop that came before the pid was known
  // The wait between looks at the watch table ends as the worker does: a pidfd turns readable
  // when its process exits (Linux 5.3; without one, the full 0.1 s sleep, which kept every study
  // 0.05 s longer on average than its worker).
  const int pidfd = static_cast<int>(::syscall(SYS_pidfd_open, pid, 0));
  WorkerEnd end;
  const int64_t timeout_ns = static_cast<int64_t>(pv_timeout * 1e9);
  for (;;) {
    const pid_t r = ::waitpid(pid, &end.status, WNOHANG);
    if (r == pid) break;
    if (r < 0 && errno != EINTR) {
      g_worker_pid = 0;
      if (pidfd >= 0) ::close(pidfd);
      throw std::runtime_error(std::string("cannot wait for the worker: ") + std::strerror(errno));
    }
    if (pv_timeout > 0 && !end.hung &&
        FindHungPv(timeout_ns, &end.hung_checkpoint, &end.hung_index, &end.hung_count, &end.hung_seconds)) {
      end.hung = true;
      ::kill(pid, SIGKILL);
    }
    constexpr int kLookMs = 100;  // between looks at the watch table
    if (pidfd >= 0) {
      struct pollfd exited {
        pidfd, POLLIN, 0
      };
      ::poll(&exited, 1, kLookMs);  // EINTR (a stop signal passed on) only ends the wait early
    } else {
      const struct timespec look { 0, kLookMs * 1'000'000L };
      ::nanosleep(&look, nullptr);
    }
  }
  if (pidfd >= 0) ::close(pidfd);
  g_worker_pid = 0;
  return end;
}

std::string SignalText(int sig) {
  if (sig == SIGKILL)
    return "the worker process was killed (SIGKILL, not sent by cablepath: the kernel's out-of-memory killer, or a "
           "kill -9 of the worker alone)";
  return "the worker process died of signal " + std::to_string(sig) + " (" + strsignal(sig) + ")";
}

void AppendCrashed(const SuperviseOptions& options, const CheckpointId& id, int64_t index, const std::string& why) {
  RunRecord r;
  r.status = RunStatus::kCrashed;
  r.min_curvature.value = INFINITY;  // nothing measured: only the status fails it
  r.message = why;
  Checkpoint ckpt(options.checkpoint_dir, id.name, id.fingerprint, id.num_pvs);
  ckpt.Append(index, r);
}

}  // namespace

void WatchPvBegin(const std::string& checkpoint, int64_t index, int count) {
  if (g_watch == nullptr) return;
  const int t = omp_get_thread_num();
  if (t < 0 || t >= kWatchSlots) return;
  WatchSlot& s = g_watch[t];
  s.index.store(index, std::memory_order_relaxed);
  s.count.store(std::max(count, 1), std::memory_order_relaxed);
  s.checkpoint.store(TextDigest(checkpoint), std::memory_order_relaxed);
  s.started_ns.store(NowNs(), std::memory_order_release);
}

void WatchPvEnd() {
  if (g_watch == nullptr) return;
  const int t = omp_get_thread_num();
  if (t >= 0 && t < kWatchSlots) g_watch[t].started_ns.store(0, std::memory_order_release);
}

int RunSupervised(const std::function<int(const std::set<PvKey>& isolate)>& worker, const SuperviseOptions& options) {
  if (!(options.pv_timeout >= 0 && options.pv_timeout <= SuperviseOptions::kMaxPvTimeout))
    throw std::invalid_argument("pv_timeout: expected 0 to " + std::to_string(SuperviseOptions::kMaxPvTimeout) +
                                " s, got " + std::to_string(options.pv_timeout));
  if (g_watch == nullptr) g_watch = MapWatchTable();  // kept for the process's life (it may supervise again)
  const StopSignalsPassedOn stops;
  std::set<PvKey> isolate;
  for (int restart = 0;; ++restart) {
    const WorkerEnd end = ForkWorker(worker, isolate, options.pv_timeout);
    const int status = end.status;
    if (WIFEXITED(status)) return WEXITSTATUS(status);
    if (g_stop_signal != 0) return 128 + g_stop_signal;
    if (!WIFSIGNALED(status)) return 3;
    const int sig = WTERMSIG(status);
    if (!end.hung && IsStopSignal(sig)) return 128 + sig;  // sent to the worker alone: a stop too
    // A crash or a hang: which PVs were in flight?
    std::vector<std::pair<const CheckpointId*, int64_t>> in_flight;
    std::set<PvKey> finished;
    for (const CheckpointId& id : options.checkpoints) {
      const Checkpoint::Contents c = Checkpoint::Inspect(options.checkpoint_dir, id.name, id.fingerprint, id.num_pvs);
      for (int64_t i : c.in_flight) in_flight.push_back({&id, i});
      for (int64_t i : c.finished) finished.insert({id.name, i});
    }
    for (auto it = isolate.begin(); it != isolate.end();) it = finished.count(*it) ? isolate.erase(it) : std::next(it);
    if (restart >= options.max_restarts) {
      std::cerr << "cablepath optimize: error: " << (end.hung ? "a PV hung" : SignalText(sig)) << "; " << restart
                << " restarts already, giving up\n";
      return 3;
    }
    if (end.hung) {
      // The PV the watch names (the first of a group stepped together), if still in flight.
      const std::pair<const CheckpointId*, int64_t>* hung = nullptr;
      for (const auto& f : in_flight)
        if (TextDigest(f.first->name) == end.hung_checkpoint && f.second == end.hung_index) hung = &f;
      if (hung == nullptr) continue;  // it finished as it was stopped: its record stands
      if (end.hung_count > 1) {
        // PVs stepped together: which of them hung is not known. As after a crash with several in
        // flight, they are simulated again one at a time, so that a hang names one.
        for (const auto& [id, index] : in_flight) isolate.insert({id->name, index});
        std::cerr << "cablepath optimize: warning: " << end.hung_count << " PVs stepped together from PV "
                  << end.hung_index << " gave no result after " << end.hung_seconds
                  << " s; the PVs in flight are simulated again one at a time\n";
        continue;
      }
      // One PV: it alone fails; the others in flight are simulated again.
      std::ostringstream why;
      why << "no result after " << end.hung_seconds << " s (the PV time-out, --pv-timeout, is " << options.pv_timeout
          << " s): the worker was stopped";
      AppendCrashed(options, *hung->first, hung->second, why.str());
      isolate.erase({hung->first->name, hung->second});
      std::cerr << "cablepath optimize: warning: PV " << hung->second << " of " << hung->first->name << " hung ("
                << why.str() << "); it is recorded as crashed and the study goes on\n";
      continue;
    }
    const std::string died = SignalText(sig);
    if (in_flight.empty()) {
      std::cerr << "cablepath optimize: error: " << died << " outside any PV\n";
      return 3;
    }
    if (in_flight.size() == 1) {
      const auto& [id, index] = in_flight.front();
      AppendCrashed(options, *id, index, died + " while simulating this PV");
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
