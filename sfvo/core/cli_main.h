#pragma once

#include <cstdio>
#include <exception>
#include <stdexcept>

#include "sfvo/core/error.h"
#include "sfvo/core/heap_reuse.h"

namespace sfvo {

/// The one place where a program maps exceptions to exit codes and one line on stderr
/// ("<program>: <message>"): bad input, usage and invalid options (InputError, std::invalid_argument,
/// and the command-line parser's `UsageError`, e.g. cxxopts::exceptions::exception) exit 2,
/// anything else 1. `body` returns the exit code of a normal run. Large freed blocks stay in the
/// heap for reuse (keep_freed_memory_for_reuse) before `body` runs.
template <class UsageError, class Body>
int run_main(const char* program, Body&& body) {
  keep_freed_memory_for_reuse();
  try {
    return body();
  } catch (const UsageError& error) {
    std::fprintf(stderr, "%s: %s\n", program, error.what());
    return 2;
  } catch (const InputError& error) {
    std::fprintf(stderr, "%s: %s\n", program, error.what());
    return 2;
  } catch (const std::invalid_argument& error) {
    std::fprintf(stderr, "%s: %s\n", program, error.what());
    return 2;
  } catch (const std::exception& error) {
    std::fprintf(stderr, "%s: %s\n", program, error.what());
    return 1;
  }
}

}  // namespace sfvo
