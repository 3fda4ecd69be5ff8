// Structure-of-arrays storage of the ternary conditions of a population, and
// the condition operators of XCS (covering, crossover, niche mutation). The
// ConditionStore concept is what the XCS engine needs from a condition
// representation, so that real-valued interval conditions can be added later.
#pragma once

#include <array>
#include <bit>
#include <concepts>
#include <cstddef>
#include <cstdint>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define SWARM_TERNARY_AVX2_DISPATCH 1
#endif

#include "swarm/core/random.hpp"
#include "swarm/core/ternary.hpp"
#include "swarm/core/xcs_parameters.hpp"

namespace swarm::core {

#if defined(SWARM_TERNARY_AVX2_DISPATCH)
namespace detail {
// Whether this x86-64 CPU (and OS) runs AVX2: hot loops are compiled for the
// baseline target and, with target("avx2"), for AVX2, chosen at run time.
inline bool cpu_has_avx2() noexcept {
  static const bool has = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") != 0;
  }();
  return has;
}
}  // namespace detail
#endif

// What the XCS engine needs from the conditions of a fixed-capacity
// population: slot access, whole-population matching into an index list,
// and the GA and covering operators on condition values.
template <class S>
concept ConditionStore = requires(S& store, const S& const_store, const typename S::Input& input,
                                  typename S::Condition& condition,
                                  const typename S::Condition& const_condition, std::uint32_t slot,
                                  std::uint32_t* out, Random& rng, std::size_t length, double p,
                                  CrossoverKind kind) {
  typename S::Condition;
  typename S::Input;
  { S::kCapacity } -> std::convertible_to<std::size_t>;
  { S::kConditionCapacityBits } -> std::convertible_to<std::size_t>;
  { const_store.match_all(input, slot, out) } -> std::same_as<std::uint32_t>;
  { const_store.get(slot) } -> std::same_as<typename S::Condition>;
  { const_store.equals(slot, const_condition) } -> std::same_as<bool>;
  { const_store.generality(slot) } -> std::convertible_to<std::size_t>;
  store.set(slot, const_condition);
  store.move(slot, slot);
  { S::matches(const_condition, input) } -> std::same_as<bool>;
  { S::is_more_general(const_condition, const_condition) } -> std::same_as<bool>;
  { S::cover(input, length, p, rng) } -> std::same_as<typename S::Condition>;
  S::crossover(condition, condition, kind, length, rng);
  S::mutate_niche(condition, input, length, p, rng);
};

// Ternary conditions of Words x 64 bits for Capacity classifiers; word w of
// every slot is contiguous, so matching is one tight loop per word.
template <std::size_t Words, std::size_t Capacity>
class TernaryConditionStore {
 public:
  static_assert(Words >= 1);
  static_assert(Capacity >= 1 && Capacity < (std::size_t{1} << 31));
  using Condition = TernaryCondition<Words>;
  using Input = BitString<Words>;
  static constexpr std::size_t kCapacity = Capacity;
  static constexpr std::size_t kConditionCapacityBits = Words * 64;

  // Writes the indices of the slots in [0, count) whose condition matches
  // `input` to out[0..n) and returns n. Branch-free on the match outcome.
  std::uint32_t match_all(const Input& input, std::uint32_t count,
                          std::uint32_t* out) const noexcept {
    std::uint32_t n = 0;
    if constexpr (Words == 1) {
      const std::uint64_t x = input.words[0];
      const std::uint64_t* value = value_[0].data();
      const std::uint64_t* care = care_[0].data();
      std::uint32_t i = 0;
#if defined(SWARM_TERNARY_AVX2_DISPATCH)
      if (avx2_) {
        // Whole blocks of 64 slots only (the tail is the loop below).
        const std::uint32_t blocks_end =
            count / 64 * 64 + (count % 64 != 0 && count / 64 * 64 + 64 <= Capacity ? 64 : 0);
        n = match_blocks_avx2(value, care, x, blocks_end, count, out);
        i = blocks_end;
      }
#endif
#if defined(__SSE2__)
      // Blocks of 64 slots: a match bit per slot, two slots per SSE2
      // compare, then the indices of the set bits in ascending order.
      const __m128i xv = _mm_set1_epi64x(static_cast<long long>(x));
      const __m128i zero = _mm_setzero_si128();
      // The last, partial block reads stale slots up to the next multiple
      // of 64 (within the arrays) and masks them off.
      for (; i < count && i + 64 <= Capacity; i += 64) {
        std::uint64_t mask = 0;
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC unroll 32
#endif
        for (std::uint32_t j = 0; j < 64; j += 2) {
          const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(value + i + j));
          const __m128i c = _mm_loadu_si128(reinterpret_cast<const __m128i*>(care + i + j));
          const __m128i z = _mm_cmpeq_epi32(_mm_and_si128(_mm_xor_si128(v, xv), c), zero);
          // A 64-bit lane matches when both of its 32-bit halves are zero.
          const __m128i both = _mm_and_si128(z, _mm_shuffle_epi32(z, 0xB1));
          mask |= static_cast<std::uint64_t>(_mm_movemask_pd(_mm_castsi128_pd(both))) << j;
        }
        if (count - i < 64)
          mask &= (std::uint64_t{1} << (count - i)) - 1U;
        while (mask != 0) {
          out[n++] = i + static_cast<std::uint32_t>(std::countr_zero(mask));
          mask &= mask - 1;
        }
      }
#endif
      for (; i < count; ++i) {
        out[n] = i;
        n += static_cast<std::uint32_t>(((x ^ value[i]) & care[i]) == 0);
      }
    } else {
      for (std::uint32_t i = 0; i < count; ++i) {
        std::uint64_t mismatch = 0;
        for (std::size_t w = 0; w < Words; ++w)
          mismatch |= (input.words[w] ^ value_[w][i]) & care_[w][i];
        out[n] = i;
        n += static_cast<std::uint32_t>(mismatch == 0);
      }
    }
    return n;
  }

#if defined(SWARM_TERNARY_AVX2_DISPATCH)
  // match_all's blocks of 64 slots with four slots per AVX2 compare; slots
  // [count, end) are read (they lie inside the arrays) and masked off.
  __attribute__((target("avx2"))) static std::uint32_t match_blocks_avx2(
      const std::uint64_t* value, const std::uint64_t* care, std::uint64_t x, std::uint32_t end,
      std::uint32_t count, std::uint32_t* out) noexcept {
    const __m256i xv = _mm256_set1_epi64x(static_cast<long long>(x));
    const __m256i zero = _mm256_setzero_si256();
    std::uint32_t n = 0;
    for (std::uint32_t i = 0; i < end; i += 64) {
      std::uint64_t mask = 0;
#if !defined(__clang__)
#pragma GCC unroll 16
#endif
      for (std::uint32_t j = 0; j < 64; j += 4) {
        const __m256i v = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(value + i + j));
        const __m256i c = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(care + i + j));
        const __m256i z = _mm256_cmpeq_epi64(_mm256_and_si256(_mm256_xor_si256(v, xv), c), zero);
        mask |= static_cast<std::uint64_t>(_mm256_movemask_pd(_mm256_castsi256_pd(z))) << j;
      }
      if (count - i < 64)
        mask &= (std::uint64_t{1} << (count - i)) - 1U;
      while (mask != 0) {
        out[n++] = i + static_cast<std::uint32_t>(std::countr_zero(mask));
        mask &= mask - 1;
      }
    }
    return n;
  }
#endif

  Condition get(std::uint32_t slot) const noexcept {
    Condition c;
    for (std::size_t w = 0; w < Words; ++w) {
      c.value[w] = value_[w][slot];
      c.care[w] = care_[w][slot];
    }
    return c;
  }
  void set(std::uint32_t slot, const Condition& c) noexcept {
    for (std::size_t w = 0; w < Words; ++w) {
      value_[w][slot] = c.value[w];
      care_[w][slot] = c.care[w];
    }
  }
  void move(std::uint32_t to, std::uint32_t from) noexcept {
    for (std::size_t w = 0; w < Words; ++w) {
      value_[w][to] = value_[w][from];
      care_[w][to] = care_[w][from];
    }
  }
  bool equals(std::uint32_t slot, const Condition& c) const noexcept {
    bool same = true;
    for (std::size_t w = 0; w < Words; ++w)
      same = same && care_[w][slot] == c.care[w] && value_[w][slot] == c.value[w];
    return same;
  }
  // Number of specified positions; fewer means more general.
  std::size_t generality(std::uint32_t slot) const noexcept {
    std::size_t specified = 0;
    for (std::size_t w = 0; w < Words; ++w)
      specified += static_cast<std::size_t>(bit_count(care_[w][slot]));
    return kConditionCapacityBits - specified;
  }

  static bool matches(const Condition& c, const Input& input) noexcept {
    return c.matches(input);
  }
  static bool is_more_general(const Condition& general, const Condition& specific) noexcept {
    return general.is_more_general_than(specific);
  }

  // Covering (Butz and Wilson, GENERATE COVERING CLASSIFIER): each of the
  // first `length` positions is '#' with probability p_hash, else the input bit.
  static Condition cover(const Input& input, std::size_t length, double p_hash,
                         Random& rng) noexcept {
    Condition c;
    for (std::size_t i = 0; i < length; ++i) {
      if (!rng.chance(p_hash)) {
        const std::uint64_t bit = std::uint64_t{1} << (i % 64);
        c.care[i / 64] |= bit;
        c.value[i / 64] |= input.words[i / 64] & bit;
      }
    }
    return c;
  }

  // The positions a crossover of `kind` exchanges, as a mask over the first
  // `length` positions. One-point: [x, length) with x in [1, length);
  // two-point: [x, y) with x, y uniform in [0, length] (Butz and Wilson's
  // APPLY CROSSOVER); uniform: each position with probability 1/2.
  static std::array<std::uint64_t, Words> crossover_mask(CrossoverKind kind, std::size_t length,
                                                         Random& rng) noexcept {
    std::array<std::uint64_t, Words> mask{};
    const auto inside = low_bits_mask<Words>(length);
    switch (kind) {
      case CrossoverKind::kUniform:
        for (std::size_t w = 0; w < Words; ++w)
          mask[w] = rng() & inside[w];
        break;
      case CrossoverKind::kOnePoint: {
        const std::size_t x = length < 2 ? length : 1 + rng.index(length - 1);
        const auto below_x = low_bits_mask<Words>(x);
        for (std::size_t w = 0; w < Words; ++w)
          mask[w] = inside[w] & ~below_x[w];
        break;
      }
      case CrossoverKind::kTwoPoint: {
        auto x = rng.index(length + 1);
        auto y = rng.index(length + 1);
        if (x > y) {
          const std::size_t t = x;
          x = y;
          y = t;
        }
        const auto below_x = low_bits_mask<Words>(x);
        const auto below_y = low_bits_mask<Words>(y);
        for (std::size_t w = 0; w < Words; ++w)
          mask[w] = below_y[w] & ~below_x[w];
        break;
      }
    }
    return mask;
  }

  // Exchanges the positions of `kind`'s mask between a and b. Both value and
  // care bits move together, so canonical conditions stay canonical, and two
  // conditions that match an input still match it afterwards.
  static void crossover(Condition& a, Condition& b, CrossoverKind kind, std::size_t length,
                        Random& rng) noexcept {
    const auto mask = crossover_mask(kind, length, rng);
    for (std::size_t w = 0; w < Words; ++w) {
      const std::uint64_t dv = (a.value[w] ^ b.value[w]) & mask[w];
      const std::uint64_t dc = (a.care[w] ^ b.care[w]) & mask[w];
      a.value[w] ^= dv;
      b.value[w] ^= dv;
      a.care[w] ^= dc;
      b.care[w] ^= dc;
    }
  }

  // Niche mutation (Butz and Wilson, APPLY MUTATION): each position flips
  // with probability mu between '#' and the input's bit, so a condition that
  // matched `input` still matches it.
  static void mutate_niche(Condition& c, const Input& input, std::size_t length, double mu,
                           Random& rng) noexcept {
    std::array<std::uint64_t, Words> flip{};
    for (std::size_t i = 0; i < length; ++i) {
      if (rng.chance(mu))
        flip[i / 64] |= std::uint64_t{1} << (i % 64);
    }
    for (std::size_t w = 0; w < Words; ++w) {
      c.care[w] ^= flip[w];
      c.value[w] = (c.value[w] & ~flip[w]) | (input.words[w] & flip[w] & c.care[w]);
    }
  }

 private:
  // Portable SWAR bit count (std::popcount is a library call on baseline x86-64).
  static constexpr int bit_count(std::uint64_t x) noexcept {
    x = x - ((x >> 1U) & 0x5555555555555555ULL);
    x = (x & 0x3333333333333333ULL) + ((x >> 2U) & 0x3333333333333333ULL);
    x = (x + (x >> 4U)) & 0x0f0f0f0f0f0f0f0fULL;
    return static_cast<int>((x * 0x0101010101010101ULL) >> 56U);
  }

#if defined(SWARM_TERNARY_AVX2_DISPATCH)
  bool avx2_ = detail::cpu_has_avx2();
#endif
  std::array<std::array<std::uint64_t, Capacity>, Words> value_{};
  std::array<std::array<std::uint64_t, Capacity>, Words> care_{};
};

}  // namespace swarm::core
