#include "swarm/drivers/motor_frame.hpp"

#include <cmath>

namespace swarm::drivers {
namespace {

// Rounds value * scale to the nearest integer within [-bound, bound]. Clamps
// in floating point first, so huge or infinite values cannot overflow lround;
// NaN gives 0.
std::int16_t to_fixed(double value, std::int16_t bound) noexcept {
  if (std::isnan(value))
    return 0;
  const double scaled = value * kMotorUnitsPerSiUnit;
  if (scaled <= -static_cast<double>(bound))
    return static_cast<std::int16_t>(-bound);
  if (scaled >= static_cast<double>(bound))
    return bound;
  return static_cast<std::int16_t>(std::lround(scaled));
}

void put_int16(std::uint8_t* bytes, std::int16_t value) noexcept {
  const auto bits = static_cast<std::uint16_t>(value);
  bytes[0] = static_cast<std::uint8_t>(bits & 0xffU);
  bytes[1] = static_cast<std::uint8_t>(bits >> 8U);
}

std::int16_t get_int16(const std::uint8_t* bytes) noexcept {
  return static_cast<std::int16_t>(
      static_cast<std::uint16_t>(bytes[0] | static_cast<unsigned>(bytes[1]) << 8U));
}

}  // namespace

can_frame encode_motor(const MotorCommand& command) noexcept {
  can_frame frame{};
  frame.can_id = kMotorFrameId;
  frame.can_dlc = kMotorFrameLength;
  const bool drive = command.mode == MotorMode::kDrive;
  put_int16(&frame.data[0],
            drive ? to_fixed(command.v_mps, kMaxMotorSpeedMmPerS) : std::int16_t{0});
  put_int16(&frame.data[2],
            drive ? to_fixed(command.omega_radps, kMaxMotorOmegaMilliRadPerS) : std::int16_t{0});
  frame.data[4] = static_cast<std::uint8_t>(drive ? MotorMode::kDrive : MotorMode::kSafeStop);
  frame.data[5] = command.sequence;
  return frame;
}

MotorDecodeResult decode_motor(const can_frame& frame) noexcept {
  MotorDecodeResult result;
  if ((frame.can_id & ~static_cast<canid_t>(CAN_SFF_MASK)) != 0) {
    result.error = DecodeError::kNotClassicDataFrame;
    return result;
  }
  if (frame.can_id != kMotorFrameId) {
    result.error = DecodeError::kUnknownId;
    return result;
  }
  if (frame.can_dlc != kMotorFrameLength) {
    result.error = DecodeError::kWrongLength;
    return result;
  }
  const std::int16_t v = get_int16(&frame.data[0]);
  const std::int16_t omega = get_int16(&frame.data[2]);
  if (v < -kMaxMotorSpeedMmPerS || v > kMaxMotorSpeedMmPerS ||
      omega < -kMaxMotorOmegaMilliRadPerS || omega > kMaxMotorOmegaMilliRadPerS) {
    result.error = DecodeError::kValueOutOfRange;
    return result;
  }
  if (frame.data[4] > static_cast<std::uint8_t>(MotorMode::kSafeStop)) {
    result.error = DecodeError::kUnknownStatus;
    return result;
  }
  const auto mode = static_cast<MotorMode>(frame.data[4]);
  if (mode == MotorMode::kSafeStop && (v != 0 || omega != 0)) {
    result.error = DecodeError::kValueOutOfRange;
    return result;
  }
  result.command.v_mps = static_cast<double>(v) / kMotorUnitsPerSiUnit;
  result.command.omega_radps = static_cast<double>(omega) / kMotorUnitsPerSiUnit;
  result.command.mode = mode;
  result.command.sequence = frame.data[5];
  return result;
}

}  // namespace swarm::drivers
