#pragma once

#include <c10/core/impl/LocalDispatchKeySet.h>

namespace sfvo::unimatch {

/// Runs ops in their inputs' dtype for the scope's lifetime, with autocast off. Used where an
/// expectation over pixel coordinates (softmax probabilities @ positions) is formed: under bf16
/// autocast the result would be rounded to bf16, whose spacing is 0.5 at coordinates of 128..256.
class FullPrecisionScope {
 private:
  c10::impl::ExcludeDispatchKeyGuard no_autocast_{c10::autocast_dispatch_keyset};
};

}  // namespace sfvo::unimatch
