// SYNC CAN frame codec (simulated plant -> robots, once per simulated step in
// HIL lock-step): a pure function pair over Linux `struct can_frame`, no I/O.
// Layout (classic CAN, 11-bit id; see drivers/README.md):
//   id       0x080 (the CANopen SYNC id, but not its payload: dlc 8 here)
//   dlc      8
//   byte 0-3 tick, u32 little-endian, +1 per plant step, wraps at 2^32
//   byte 4-7 step period in microseconds, u32 little-endian, 1..1,000,000
#pragma once

#include <linux/can.h>

#include <cstdint>

#include "swarm/drivers/decode_error.hpp"

namespace swarm::drivers {

inline constexpr canid_t kSyncFrameId = 0x080;
inline constexpr std::uint8_t kSyncFrameLength = 8;
inline constexpr std::uint32_t kMinSyncPeriodUs = 1;
inline constexpr std::uint32_t kMaxSyncPeriodUs = 1'000'000;  // one step per second at most

struct SyncTick {
  std::uint32_t tick = 0;       // plant step counter (check with SequenceCheck<std::uint32_t>)
  std::uint32_t period_us = 1;  // simulated time one step advances, microseconds
  [[nodiscard]] std::int64_t period_ns() const noexcept {
    return static_cast<std::int64_t>(period_us) * 1000;
  }
  friend bool operator==(const SyncTick&, const SyncTick&) = default;
};

// Result of a decode: `error == kNone` means `sync` is valid.
struct SyncDecodeResult {
  SyncTick sync;
  DecodeError error = DecodeError::kNone;
  explicit operator bool() const noexcept { return error == DecodeError::kNone; }
};

// Encodes a tick. A period outside [kMinSyncPeriodUs, kMaxSyncPeriodUs] is
// clamped to that range.
can_frame encode_sync(const SyncTick& sync) noexcept;

// Decodes a frame; any malformed frame gives an error and a default tick.
// A period of 0 or above kMaxSyncPeriodUs -> kValueOutOfRange.
SyncDecodeResult decode_sync(const can_frame& frame) noexcept;

}  // namespace swarm::drivers
