#include "sfvo/core/environment.h"

#include <cerrno>
#include <cstdlib>
#include <string>

#include "sfvo/core/error.h"

namespace sfvo {

bool environment_flag(const char* name) {
  const char* value = std::getenv(name);
  return value != nullptr && value[0] != '\0' && !(value[0] == '0' && value[1] == '\0');
}

std::optional<long> environment_integer(const char* name, long min, long max) {
  const char* text = std::getenv(name);
  if (text == nullptr || *text == '\0') return std::nullopt;
  errno = 0;
  char* end = nullptr;
  const long value = std::strtol(text, &end, 10);
  if (errno != 0 || end == text || *end != '\0' || value < min || value > max) {
    throw_input_error(std::string("environment variable ") + name, 0,
                      "an integer in [" + std::to_string(min) + ", " + std::to_string(max) + "]",
                      "\"" + std::string(text) + "\"");
  }
  return value;
}

}  // namespace sfvo
