// CRC-32 (IEEE 802.3, reflected polynomial 0xEDB88320), as used by zlib and
// PNG: the checksum of saved populations.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

namespace swarm::core {

namespace detail {
constexpr std::array<std::uint32_t, 256> make_crc32_table() noexcept {
  std::array<std::uint32_t, 256> table{};
  for (std::uint32_t n = 0; n < 256; ++n) {
    std::uint32_t c = n;
    for (int k = 0; k < 8; ++k)
      c = (c & 1U) != 0 ? 0xEDB88320U ^ (c >> 1U) : c >> 1U;
    table[n] = c;
  }
  return table;
}
inline constexpr std::array<std::uint32_t, 256> kCrc32Table = make_crc32_table();
}  // namespace detail

constexpr std::uint32_t crc32(std::span<const std::uint8_t> bytes, std::uint32_t crc = 0) noexcept {
  crc = ~crc;
  for (const std::uint8_t b : bytes)
    crc = detail::kCrc32Table[(crc ^ b) & 0xffU] ^ (crc >> 8U);
  return ~crc;
}

// Whether the last 4 bytes of `bytes` are the CRC-32, little-endian, of the
// bytes before them (the saved files' trailer); false for fewer than 4.
constexpr bool crc32_trailer_matches(std::span<const std::uint8_t> bytes) noexcept {
  const std::size_t n = bytes.size();
  if (n < 4)
    return false;
  const std::uint32_t stored = static_cast<std::uint32_t>(bytes[n - 4]) |
                               static_cast<std::uint32_t>(bytes[n - 3]) << 8U |
                               static_cast<std::uint32_t>(bytes[n - 2]) << 16U |
                               static_cast<std::uint32_t>(bytes[n - 1]) << 24U;
  return crc32(bytes.first(n - 4)) == stored;
}

}  // namespace swarm::core
