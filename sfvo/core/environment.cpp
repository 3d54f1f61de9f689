#include "sfvo/core/environment.h"

#include <cstdlib>

namespace sfvo {

bool environment_flag(const char* name) {
  const char* value = std::getenv(name);
  return value != nullptr && value[0] != '\0' && !(value[0] == '0' && value[1] == '\0');
}

int environment_positive_int(const char* name, int fallback) {
  const char* value = std::getenv(name);
  if (value == nullptr) return fallback;
  char* end = nullptr;
  const long parsed = std::strtol(value, &end, 10);
  return end != value && *end == '\0' && parsed > 0 && parsed < 1000000 ? static_cast<int>(parsed) : fallback;
}

}  // namespace sfvo
