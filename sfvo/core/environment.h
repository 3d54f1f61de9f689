#pragma once

namespace sfvo {

/// Whether environment variable `name` is set to something other than "" or "0" (the switches
/// that let one benchmark run time the project's CUDA kernels against LibTorch's layers).
bool environment_flag(const char* name);

/// Environment variable `name` as a positive integer, or `fallback` where it is unset or not one.
int environment_positive_int(const char* name, int fallback);

}  // namespace sfvo
