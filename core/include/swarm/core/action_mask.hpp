// Sets of actions as 64-bit masks (bit a: action a), shared by the learners
// (XCS, the strength LCS, tabular Q-learning) for the action mask of the
// safety shield.
#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>

#include "swarm/core/random.hpp"

namespace swarm::core {

// Bit count without relying on a hardware instruction the baseline target
// may lack (std::popcount becomes a library call on plain x86-64).
constexpr int popcount64(std::uint64_t x) noexcept {
  x = x - ((x >> 1U) & 0x5555555555555555ULL);
  x = (x & 0x3333333333333333ULL) + ((x >> 2U) & 0x3333333333333333ULL);
  x = (x + (x >> 4U)) & 0x0f0f0f0f0f0f0f0fULL;
  return static_cast<int>((x * 0x0101010101010101ULL) >> 56U);
}

// The index of the n-th set bit (from 0) of a mask with more than n bits set.
constexpr std::uint32_t nth_set_bit(std::uint64_t mask, std::uint64_t n) noexcept {
  for (std::uint64_t k = 0; k < n; ++k)
    mask &= mask - 1;
  return static_cast<std::uint32_t>(std::countr_zero(mask));
}

// Actions 0 .. number_of_actions - 1.
constexpr std::uint64_t all_actions(std::size_t number_of_actions) noexcept {
  return number_of_actions >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << number_of_actions) - 1;
}

// The actions of a learner with `number_of_actions` that `allowed` permits;
// all of them when it permits none (a mask never leaves a learner mute).
constexpr std::uint64_t usable_actions(std::uint64_t allowed,
                                       std::size_t number_of_actions) noexcept {
  const std::uint64_t all = all_actions(number_of_actions);
  return (allowed & all) != 0 ? (allowed & all) : all;
}

// One action of a non-empty mask, uniformly.
inline std::uint32_t random_action_in(std::uint64_t mask, Random& rng) noexcept {
  return nth_set_bit(mask, rng.below(static_cast<std::uint64_t>(popcount64(mask))));
}

}  // namespace swarm::core
