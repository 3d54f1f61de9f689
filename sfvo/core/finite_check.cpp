#include "sfvo/core/finite_check.h"

#include "sfvo/core/error.h"

namespace sfvo {

void require_finite(const std::string& path, const std::string& name, const torch::Tensor& value,
                    const std::string& cause) {
  if (!value.defined() || !value.is_floating_point()) return;
  const int64_t bad = (~torch::isfinite(value)).sum().item<int64_t>();
  if (bad == 0) return;
  throw_input_error(path, name + ": expected finite values, got " + std::to_string(bad) + " of " +
                              std::to_string(value.numel()) + " NaN or inf" +
                              (cause.empty() ? "" : " (" + cause + ")"));
}

}  // namespace sfvo
