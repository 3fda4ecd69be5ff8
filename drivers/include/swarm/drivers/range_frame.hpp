// Range sensor CAN frame codec: a pure function pair over Linux
// `struct can_frame`, no I/O (the PX4 split: protocol here, driver shell
// elsewhere). Layout (classic CAN, 11-bit ids; see drivers/README.md):
//   id      0x100 + sensor index (0..31, ids 0x100..0x11F)
//   dlc     4
//   byte 0-1 distance in millimetres, unsigned little-endian, 0..kMaxRangeMm
//   byte 2   status (RangeStatus)
//   byte 3   sequence number, increments by one per reading, wraps at 255
#pragma once

#include <linux/can.h>

#include <cstdint>

#include "swarm/drivers/decode_error.hpp"

namespace swarm::drivers {

inline constexpr canid_t kRangeFrameBaseId = 0x100;
// Sensors one robot can carry (the simulator's robots have 24 rays).
inline constexpr std::uint8_t kMaxRangeSensors = 32;
inline constexpr std::uint16_t kMaxRangeMm = 60000;
inline constexpr std::uint8_t kRangeFrameLength = 4;

enum class RangeStatus : std::uint8_t { kOk = 0, kNoEcho = 1, kSensorFault = 2 };

struct RangeReading {
  std::uint8_t sensor = 0;
  std::uint16_t distance_mm = 0;
  RangeStatus status = RangeStatus::kOk;
  std::uint8_t sequence = 0;
  friend bool operator==(const RangeReading&, const RangeReading&) = default;
};

// Result of a decode: `error == kNone` means `reading` is valid.
struct RangeDecodeResult {
  RangeReading reading;
  DecodeError error = DecodeError::kNone;
  explicit operator bool() const noexcept { return error == DecodeError::kNone; }
};

// Encodes a reading. The caller keeps sensor < kMaxRangeSensors and
// distance_mm <= kMaxRangeMm; out-of-range values are clamped, never wrapped.
can_frame encode_range(const RangeReading& reading) noexcept;

// Decodes a frame; any malformed frame gives an error and a zero reading.
RangeDecodeResult decode_range(const can_frame& frame) noexcept;

}  // namespace swarm::drivers
