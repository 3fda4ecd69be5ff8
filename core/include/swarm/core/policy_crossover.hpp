// BLX-alpha crossover of real-valued policy parameter vectors, the source
// paper's improved crossover (section 3.1, after Eshelman and Schaffer 1993).
#pragma once

#include <Eigen/Core>

#include "swarm/core/random.hpp"

namespace swarm::core {

// A child vector whose component j is uniform in
// [c_min - I * alpha, c_max + I * alpha], c_min/c_max the smaller/larger of
// the parents' component j and I = c_max - c_min (paper section 3.1, step 3).
template <int Size>
Eigen::Matrix<double, Size, 1> blx_alpha_crossover(const Eigen::Matrix<double, Size, 1>& parent1,
                                                   const Eigen::Matrix<double, Size, 1>& parent2,
                                                   double alpha, Random& rng) noexcept {
  Eigen::Matrix<double, Size, 1> child;
  for (int j = 0; j < Size; ++j) {
    const double c_min = parent1[j] < parent2[j] ? parent1[j] : parent2[j];
    const double c_max = parent1[j] < parent2[j] ? parent2[j] : parent1[j];
    const double extension = (c_max - c_min) * alpha;
    child[j] = rng.uniform(c_min - extension, c_max + extension);
  }
  return child;
}

}  // namespace swarm::core
