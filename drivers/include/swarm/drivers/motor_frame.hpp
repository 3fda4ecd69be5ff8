// Motor command CAN frame codec (controller -> motor controller or plant): a
// pure function pair over Linux `struct can_frame`, no I/O. Layout (classic
// CAN, 11-bit id; see drivers/README.md):
//   id       0x200
//   dlc      6
//   byte 0-1 forward speed v in mm/s, int16 little-endian, -5000..5000
//   byte 2-3 turn rate omega in mrad/s, int16 little-endian, -10000..10000
//   byte 4   mode (MotorMode); in kSafeStop both speeds must be 0
//   byte 5   sequence number, +1 per command, wraps at 255
#pragma once

#include <linux/can.h>

#include <cstdint>

#include "swarm/drivers/decode_error.hpp"

namespace swarm::drivers {

inline constexpr canid_t kMotorFrameId = 0x200;
inline constexpr std::uint8_t kMotorFrameLength = 6;
// Frame bounds, well above any robot of the swarm (5 m/s, 10 rad/s); a
// MotorDriver's limits are tighter.
inline constexpr std::int16_t kMaxMotorSpeedMmPerS = 5000;
inline constexpr std::int16_t kMaxMotorOmegaMilliRadPerS = 10000;
inline constexpr double kMotorUnitsPerSiUnit = 1000.0;  // mm per m, mrad per rad

enum class MotorMode : std::uint8_t {
  kDrive = 0,     // follow v and omega
  kSafeStop = 1,  // stop now (braking as hard as the motor controller may), speeds 0
};

struct MotorCommand {
  double v_mps = 0.0;        // forward speed, m/s
  double omega_radps = 0.0;  // turn rate, rad/s, counter-clockwise positive
  MotorMode mode = MotorMode::kDrive;
  std::uint8_t sequence = 0;
  friend bool operator==(const MotorCommand&, const MotorCommand&) = default;
};

// Result of a decode: `error == kNone` means `command` is valid.
struct MotorDecodeResult {
  MotorCommand command;
  DecodeError error = DecodeError::kNone;
  explicit operator bool() const noexcept { return error == DecodeError::kNone; }
};

// Encodes a command, rounding to the nearest mm/s and mrad/s. Speeds beyond
// the frame bounds are clamped to them (never wrapped); NaN encodes as 0; in
// kSafeStop both speeds encode as 0 whatever the command says. A mode other
// than the two known ones encodes as kSafeStop.
can_frame encode_motor(const MotorCommand& command) noexcept;

// Decodes a frame; any malformed frame gives an error and a zero command.
// Unknown mode -> kUnknownStatus; speeds beyond the bounds, or non-zero
// speeds in kSafeStop -> kValueOutOfRange.
MotorDecodeResult decode_motor(const can_frame& frame) noexcept;

}  // namespace swarm::drivers
