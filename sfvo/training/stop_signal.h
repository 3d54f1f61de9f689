#pragma once

namespace sfvo::training {

/// True once SIGINT or SIGTERM arrived while a ScopedStopSignals was alive, or request_stop() ran.
bool stop_requested();
/// Asks the running training loop to save a checkpoint and return (what the signal handler does).
void request_stop();
void clear_stop_request();

/// Installs SIGINT/SIGTERM handlers that only set the stop flag (the loop checks it after each
/// step), restoring the previous handlers on destruction. A second signal while the flag is set
/// takes the default action, so a stuck run still dies on the second Ctrl-C; one within a second
/// of the first is taken for the same request (`timeout -s INT` sends its signal twice).
class ScopedStopSignals {
 public:
  ScopedStopSignals();
  ~ScopedStopSignals();
  ScopedStopSignals(const ScopedStopSignals&) = delete;
  ScopedStopSignals& operator=(const ScopedStopSignals&) = delete;

 private:
  struct Saved;
  Saved* saved_;
};

}  // namespace sfvo::training
