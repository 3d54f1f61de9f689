#pragma once

#include <cstdio>
#include <string>

namespace sfvo {

/// `value` as validation messages quote a config value: six significant digits without trailing
/// zeros (0.15, -1, 1e-05), as printf's "%g" and an ostream's default write it; std::to_string
/// would write 0.150000 and 0.000010.
inline std::string number_text(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%g", value);
  return buffer;
}

}  // namespace sfvo
