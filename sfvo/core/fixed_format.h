#pragma once

#include <cstdio>
#include <string>

namespace sfvo {

/// `value` in fixed notation with `decimals` digits after the point, as printf's "%.*f" writes it.
inline std::string fixed(double value, int decimals) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.*f", decimals, value);
  return buffer;
}

}  // namespace sfvo
