#include <catch2/catch.hpp>

#include <csignal>
#include <ctime>

#include <sys/wait.h>
#include <unistd.h>

#include "sfvo/training/stop_signal.h"

using namespace sfvo;

TEST_CASE("a stop signal repeated at once is one stop request, not the second that gives up the checkpoint", "[training]") {
  // What `timeout -s INT` does: the signal to the command, then the same to its process group.
  training::ScopedStopSignals signals;
  training::clear_stop_request();
  std::raise(SIGINT);
  std::raise(SIGINT);
  CHECK(training::stop_requested());
  training::clear_stop_request();
  CHECK_FALSE(training::stop_requested());
}

TEST_CASE("a second stop signal after a second takes the default action", "[training]") {
  // The handlers are installed before fork: the child then needs nothing but async-signal-safe calls.
  training::ScopedStopSignals signals;
  training::clear_stop_request();
  const pid_t child = fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    std::raise(SIGINT);
    const timespec pause{1, 200000000};
    nanosleep(&pause, nullptr);
    std::raise(SIGINT);
    _exit(training::stop_requested() ? 3 : 4);  // reached only if the second signal was ignored
  }
  int status = 0;
  REQUIRE(waitpid(child, &status, 0) == child);
  CHECK((WIFSIGNALED(status) && WTERMSIG(status) == SIGINT));
  CHECK_FALSE(training::stop_requested());
}
