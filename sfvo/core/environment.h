#pragma once

#include <optional>

namespace sfvo {

/// Whether environment variable `name` is set to something other than "" or "0" (the switches
/// that let one benchmark run time the project's CUDA kernels against LibTorch's layers).
bool environment_flag(const char* name);

/// Environment variable `name` as an integer in [min, max]; nullopt where it is unset or empty.
/// Any other value is an InputError naming the variable, the range and the value: a mistyped
/// setting must not silently run with the default.
std::optional<long> environment_integer(const char* name, long min, long max);

}  // namespace sfvo
