// The Boolean multiplexer, the classic single-step benchmark for XCS: k
// address bits select one of 2^k data bits; the correct action is that bit.
// Lengths 3, 6, 11, 20, 37, 70 (k = 1..6). Reward 1000 for the correct
// action, 0 otherwise.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>

#include "swarm/core/random.hpp"
#include "swarm/core/ternary.hpp"

namespace swarm::sim {

class Multiplexer {
 public:
  static constexpr std::size_t kMaxBits = 70;
  static constexpr std::size_t kWords = 2;
  using Input = core::BitString<kWords>;
  static constexpr double kCorrectReward = 1000.0;
  static constexpr double kWrongReward = 0.0;

  // nullopt unless bits == k + 2^k for some k in 1..6.
  static std::optional<Multiplexer> with_bits(std::size_t bits, std::uint64_t seed);

  std::size_t bits() const noexcept { return address_bits_ + (std::size_t{1} << address_bits_); }
  std::size_t address_bits() const noexcept { return address_bits_; }
  static constexpr std::size_t actions() noexcept { return 2; }

  // Draws a new uniformly random input and makes it current.
  const Input& next_problem() noexcept;
  const Input& current() const noexcept { return current_; }

  // The correct action for an input: the data bit the address selects.
  // Address bits come first, most significant first (Wilson 1995).
  int correct_action(const Input& input) const noexcept;
  double reward(int action) const noexcept {
    return action == correct_action(current_) ? kCorrectReward : kWrongReward;
  }

 private:
  Multiplexer(std::size_t address_bits, std::uint64_t seed) noexcept
      : address_bits_(address_bits), rng_(seed) {}

  std::size_t address_bits_;
  core::Random rng_;
  Input current_{};
};

}  // namespace swarm::sim
