#pragma once

#include <random>

namespace sfvo::dataset::synthetic {

/// One draw from U(lo, hi): the scene and the trajectory are made from the same seeded generator,
/// so every sequence is reproducible from its seed.
inline double uniform(std::mt19937_64& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

}  // namespace sfvo::dataset::synthetic
