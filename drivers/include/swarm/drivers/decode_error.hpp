// Why a device codec rejected a CAN frame, and a counter per reason. Every
// decoder in drivers/ returns one of these; drivers count each kind so that a
// noisy or misconfigured bus shows up in the robot's statistics.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

namespace swarm::drivers {

enum class DecodeError : std::uint8_t {
  kNone = 0,
  kUnknownId,
  kWrongLength,
  kNotClassicDataFrame,  // extended id, remote or error frame, or id bits above bit 10
  kValueOutOfRange,
  kUnknownStatus,
  kRepeatedSequence,  // the same sequence number as the last accepted frame
  kStaleSequence,     // a sequence number older than the last accepted frame
};
inline constexpr std::size_t kDecodeErrorKinds = 8;

std::string_view describe(DecodeError error) noexcept;

// One counter per DecodeError (index 0, kNone, counts accepted frames).
struct DecodeCounters {
  std::array<std::uint64_t, kDecodeErrorKinds> by_error{};

  void count(DecodeError error) noexcept { ++by_error[static_cast<std::size_t>(error)]; }
  [[nodiscard]] std::uint64_t accepted() const noexcept { return by_error[0]; }
  [[nodiscard]] std::uint64_t rejected(DecodeError error) const noexcept {
    return by_error[static_cast<std::size_t>(error)];
  }
  [[nodiscard]] std::uint64_t rejected_total() const noexcept {
    std::uint64_t total = 0;
    for (std::size_t i = 1; i < kDecodeErrorKinds; ++i)
      total += by_error[i];
    return total;
  }
};

}  // namespace swarm::drivers
