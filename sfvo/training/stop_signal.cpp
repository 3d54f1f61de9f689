#include "sfvo/training/stop_signal.h"

#include <atomic>
#include <csignal>
#include <cstdint>
#include <ctime>

#include <unistd.h>

namespace sfvo::training {
namespace {

// Lock-free atomics, clock_gettime and write(2) are async-signal-safe; the handler uses nothing else.
std::atomic<bool> g_stop{false};
std::atomic<int64_t> g_first_signal_ns{0};

// `timeout -s INT` signals the command and then its whole process group, so one timeout can
// arrive twice; so can a scheduler's signal to a job's process group. A second signal this soon
// after the first is taken for the same request, not for a second Ctrl-C that gives up the checkpoint.
constexpr int64_t kRepeatWindowNs = 1000000000;

int64_t monotonic_ns() {
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);
  return static_cast<int64_t>(now.tv_sec) * 1000000000 + now.tv_nsec;
}

extern "C" void on_stop_signal(int signal) {
  const int64_t now = monotonic_ns();
  if (g_stop.load()) {
    const int64_t first = g_first_signal_ns.load();
    if (first != 0 && now - first < kRepeatWindowNs) return;
    std::signal(signal, SIG_DFL);
    std::raise(signal);
    return;
  }
  g_first_signal_ns.store(now);
  g_stop.store(true);
  // A user who pressed Ctrl-C learns that the run is not stuck, and what a second press costs.
  static const char kNotice[] =
      "\nstop requested: the checkpoint is written after this step; a second signal stops at once, "
      "without it\n";
  const ssize_t ignored = ::write(STDERR_FILENO, kNotice, sizeof(kNotice) - 1);
  (void)ignored;
}

}  // namespace

bool stop_requested() { return g_stop.load(); }
void request_stop() { g_stop.store(true); }
void clear_stop_request() {
  g_stop.store(false);
  g_first_signal_ns.store(0);
}

struct ScopedStopSignals::Saved {
  struct sigaction int_action;
  struct sigaction term_action;
};

ScopedStopSignals::ScopedStopSignals() : saved_(new Saved) {
  struct sigaction action {};
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  // SA_RESTART: data loading must not see EINTR; the loop checks the flag after the step anyway.
  action.sa_flags = SA_RESTART;
  sigaction(SIGINT, &action, &saved_->int_action);
  sigaction(SIGTERM, &action, &saved_->term_action);
}

ScopedStopSignals::~ScopedStopSignals() {
  sigaction(SIGINT, &saved_->int_action, nullptr);
  sigaction(SIGTERM, &saved_->term_action, nullptr);
  delete saved_;
}

}  // namespace sfvo::training
