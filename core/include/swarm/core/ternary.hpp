// Bit-parallel ternary conditions over {0, 1, #} and the binary inputs they
// match. A condition is two bit masks: `care` (1 = the position is 0 or 1,
// 0 = don't care '#') and `value` (the required bit where care is set, and
// always 0 where it is not, so that equal conditions have equal words).
// Capacity is fixed at compile time (Words x 64 bits); the length actually
// used is a run-time value <= capacity, the unused tail is '#' / 0.
#pragma once

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "swarm/core/ternary_format.hpp"

namespace swarm::core {

enum class TernarySymbol : char { kZero = '0', kOne = '1', kDontCare = '#' };

// A binary input (environment state) of up to Words * 64 bits.
template <std::size_t Words>
struct BitString {
  static constexpr std::size_t kCapacityBits = Words * 64;
  std::array<std::uint64_t, Words> words{};

  constexpr bool bit(std::size_t index) const noexcept {
    return ((words[index / 64] >> (index % 64)) & 1U) != 0;
  }
  constexpr void set_bit(std::size_t index, bool on) noexcept {
    const std::uint64_t mask = std::uint64_t{1} << (index % 64);
    if (on) {
      words[index / 64] |= mask;
    } else {
      words[index / 64] &= ~mask;
    }
  }
  friend constexpr bool operator==(const BitString&, const BitString&) = default;

  // Parses "0110..."; nullopt on any other character or when too long.
  static std::optional<BitString> parse(std::string_view text) {
    if (text.size() > kCapacityBits)
      return std::nullopt;
    BitString result;
    for (std::size_t i = 0; i < text.size(); ++i) {
      if (text[i] != '0' && text[i] != '1')
        return std::nullopt;
      result.set_bit(i, text[i] == '1');
    }
    return result;
  }
  std::string to_string(std::size_t length) const {
    std::string text(length, '0');
    for (std::size_t i = 0; i < length; ++i)
      text[i] = bit(i) ? '1' : '0';
    return text;
  }
};

// Mask with the low `length` bits of a Words-word string set.
template <std::size_t Words>
constexpr std::array<std::uint64_t, Words> low_bits_mask(std::size_t length) noexcept {
  std::array<std::uint64_t, Words> mask{};
  for (std::size_t w = 0; w < Words; ++w) {
    const std::size_t first = w * 64;
    if (length >= first + 64) {
      mask[w] = ~std::uint64_t{0};
    } else if (length > first) {
      mask[w] = (std::uint64_t{1} << (length - first)) - 1U;
    }
  }
  return mask;
}

template <std::size_t Words>
struct TernaryCondition {
  static constexpr std::size_t kCapacityBits = Words * 64;
  std::array<std::uint64_t, Words> value{};
  std::array<std::uint64_t, Words> care{};

  // All '#': matches every input.
  static constexpr TernaryCondition all_dont_care() noexcept { return {}; }

  // The fully specific condition equal to `input` on the first `length` bits.
  static constexpr TernaryCondition exactly(const BitString<Words>& input,
                                            std::size_t length) noexcept {
    TernaryCondition c;
    const auto mask = low_bits_mask<Words>(length);
    for (std::size_t w = 0; w < Words; ++w) {
      c.care[w] = mask[w];
      c.value[w] = input.words[w] & mask[w];
    }
    return c;
  }

  // Parses "01#1..."; nullopt on any other character or when too long.
  static std::optional<TernaryCondition> parse(std::string_view text) {
    if (text.size() > kCapacityBits)
      return std::nullopt;
    TernaryCondition c;
    for (std::size_t i = 0; i < text.size(); ++i) {
      switch (text[i]) {
        case '0':
          c.set(i, TernarySymbol::kZero);
          break;
        case '1':
          c.set(i, TernarySymbol::kOne);
          break;
        case '#':
          c.set(i, TernarySymbol::kDontCare);
          break;
        default:
          return std::nullopt;
      }
    }
    return c;
  }

  constexpr TernarySymbol at(std::size_t index) const noexcept {
    const std::uint64_t mask = std::uint64_t{1} << (index % 64);
    const std::size_t w = index / 64;
    if ((care[w] & mask) == 0)
      return TernarySymbol::kDontCare;
    return (value[w] & mask) != 0 ? TernarySymbol::kOne : TernarySymbol::kZero;
  }

  constexpr void set(std::size_t index, TernarySymbol symbol) noexcept {
    const std::uint64_t mask = std::uint64_t{1} << (index % 64);
    const std::size_t w = index / 64;
    care[w] &= ~mask;
    value[w] &= ~mask;
    if (symbol == TernarySymbol::kDontCare)
      return;
    care[w] |= mask;
    if (symbol == TernarySymbol::kOne)
      value[w] |= mask;
  }

  // True when every cared-for position equals the input's bit.
  constexpr bool matches(const BitString<Words>& input) const noexcept {
    std::uint64_t mismatch = 0;
    for (std::size_t w = 0; w < Words; ++w)
      mismatch |= (input.words[w] ^ value[w]) & care[w];
    return mismatch == 0;
  }

  // Number of specified (non-'#') positions.
  constexpr std::size_t specificity() const noexcept {
    std::size_t count = 0;
    for (std::size_t w = 0; w < Words; ++w)
      count += static_cast<std::size_t>(std::popcount(care[w]));
    return count;
  }

  // True when this condition matches every input `other` matches and at
  // least one more: its specified positions are a strict subset of other's,
  // with equal values there (Butz and Wilson's is-more-general).
  constexpr bool is_more_general_than(const TernaryCondition& other) const noexcept {
    bool strictly_fewer = false;
    for (std::size_t w = 0; w < Words; ++w) {
      if ((care[w] & ~other.care[w]) != 0)
        return false;
      if ((other.value[w] & care[w]) != value[w])
        return false;
      if (care[w] != other.care[w])
        strictly_fewer = true;
    }
    return strictly_fewer;
  }

  // True when value has no bit outside care and no position >= length is
  // specified: the invariant every operator keeps.
  constexpr bool is_canonical(std::size_t length) const noexcept {
    const auto inside = low_bits_mask<Words>(length);
    for (std::size_t w = 0; w < Words; ++w) {
      if ((value[w] & ~care[w]) != 0 || (care[w] & ~inside[w]) != 0)
        return false;
    }
    return true;
  }

  friend constexpr bool operator==(const TernaryCondition&, const TernaryCondition&) = default;

  std::string to_string(std::size_t length) const { return format_ternary(value, care, length); }
};

}  // namespace swarm::core
