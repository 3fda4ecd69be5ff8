// A seeded pseudo-random generator owned by each learning component
// (xoshiro256** seeded through SplitMix64), with the few draws XCS needs.
// Same seed, same sequence on every platform: only integer arithmetic and an
// exact 53-bit integer-to-double conversion are involved.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>

namespace swarm::core {

// SplitMix64 (Steele, Lea and Flood 2014) as a pure function: one step from
// `x`. Random seeds its state with it; callers use it to derive
// decorrelated seeds (per robot, per episode) from one run seed.
constexpr std::uint64_t splitmix64_mix(std::uint64_t x) noexcept {
  std::uint64_t z = x + 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30U)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27U)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31U);
}

class Random {
 public:
  using result_type = std::uint64_t;

  explicit constexpr Random(std::uint64_t seed) noexcept { reseed(seed); }

  constexpr void reseed(std::uint64_t seed) noexcept {
    std::uint64_t x = seed;
    for (auto& word : state_)
      word = splitmix64(x);
  }

  static constexpr result_type min() noexcept { return 0; }
  static constexpr result_type max() noexcept { return std::numeric_limits<result_type>::max(); }

  // Next 64 random bits (xoshiro256**, Blackman and Vigna 2018).
  constexpr result_type operator()() noexcept {
    const std::uint64_t result = rotl(state_[1] * 5U, 7) * 9U;
    const std::uint64_t t = state_[1] << 17U;
    state_[2] ^= state_[0];
    state_[3] ^= state_[1];
    state_[1] ^= state_[2];
    state_[0] ^= state_[3];
    state_[2] ^= t;
    state_[3] = rotl(state_[3], 45);
    return result;
  }

  // Uniform double in [0, 1) with 53 random bits.
  constexpr double uniform01() noexcept {
    return static_cast<double>((*this)() >> 11U) * 0x1.0p-53;
  }

  // Uniform double in [low, high).
  constexpr double uniform(double low, double high) noexcept {
    return low + (high - low) * uniform01();
  }

  // Uniform integer in [0, bound) without modulo bias (Lemire 2019).
  // bound == 0 returns 0.
  constexpr std::uint64_t below(std::uint64_t bound) noexcept {
    if (bound == 0)
      return 0;
    WideProduct product = multiply(((*this)()), bound);
    if (product.low < bound) {
      const std::uint64_t threshold = (0 - bound) % bound;
      while (product.low < threshold)
        product = multiply((*this)(), bound);
    }
    return product.high;
  }

  // below() for indexing a container of `size` elements: a std::size_t on
  // every target (32-bit on armhf).
  constexpr std::size_t index(std::size_t size) noexcept {
    return static_cast<std::size_t>(below(static_cast<std::uint64_t>(size)));
  }

  // True with probability p (p <= 0 never, p >= 1 always).
  constexpr bool chance(double p) noexcept { return uniform01() < p; }

  // A word whose bits are each set with probability p, drawn bit by bit only
  // when needed: p = 0.5 costs one draw.
  constexpr std::uint64_t bits_with_probability(double p) noexcept {
    if (p == 0.5)
      return (*this)();
    std::uint64_t word = 0;
    for (unsigned i = 0; i < 64; ++i) {
      if (chance(p))
        word |= std::uint64_t{1} << i;
    }
    return word;
  }

 private:
  static constexpr std::uint64_t rotl(std::uint64_t x, unsigned k) noexcept {
    return (x << k) | (x >> (64U - k));
  }
  struct WideProduct {
    std::uint64_t high;
    std::uint64_t low;
  };
  // Full 128-bit product from 32-bit halves: portable to 32-bit targets
  // (armhf) that have no 128-bit integer type.
  static constexpr WideProduct multiply(std::uint64_t a, std::uint64_t b) noexcept {
    const std::uint64_t a_lo = a & 0xffffffffU;
    const std::uint64_t a_hi = a >> 32U;
    const std::uint64_t b_lo = b & 0xffffffffU;
    const std::uint64_t b_hi = b >> 32U;
    const std::uint64_t lo_lo = a_lo * b_lo;
    const std::uint64_t hi_lo = a_hi * b_lo;
    const std::uint64_t lo_hi = a_lo * b_hi;
    const std::uint64_t hi_hi = a_hi * b_hi;
    const std::uint64_t cross = (lo_lo >> 32U) + (hi_lo & 0xffffffffU) + lo_hi;
    return {hi_hi + (hi_lo >> 32U) + (cross >> 32U), (cross << 32U) | (lo_lo & 0xffffffffU)};
  }
  static constexpr std::uint64_t splitmix64(std::uint64_t& x) noexcept {
    const std::uint64_t result = splitmix64_mix(x);
    x += 0x9e3779b97f4a7c15ULL;
    return result;
  }

  std::array<std::uint64_t, 4> state_{};
};

}  // namespace swarm::core
