#include "sfvo/core/error.h"

namespace sfvo {

std::string located(const std::string& path, long line, const std::string& message) {
  if (line > 0) return path + ":" + std::to_string(line) + ": " + message;
  return path + ": " + message;
}

void throw_input_error(const std::string& path, long line, const std::string& expected,
                       const std::string& got) {
  throw InputError(located(path, line, "expected " + expected + ", got " + got));
}

void throw_input_error(const std::string& path, const std::string& message) {
  throw InputError(located(path, 0, message));
}

}  // namespace sfvo
