#include "swarm/drivers/pose_frame.hpp"

#include <cmath>
#include <numbers>

namespace swarm::drivers {
namespace {

// Rounds value * scale to the nearest integer within [low, high]. Clamps in
// floating point first, so huge or infinite values cannot overflow lround;
// NaN gives 0.
std::int32_t to_fixed(double value, double scale, std::int32_t low, std::int32_t high) noexcept {
  if (std::isnan(value))
    return 0;
  const double scaled = value * scale;
  if (scaled <= static_cast<double>(low))
    return low;
  if (scaled >= static_cast<double>(high))
    return high;
  return static_cast<std::int32_t>(std::lround(scaled));
}

void put_int24(std::uint8_t* bytes, std::int32_t value) noexcept {
  const auto bits = static_cast<std::uint32_t>(value);
  bytes[0] = static_cast<std::uint8_t>(bits & 0xffU);
  bytes[1] = static_cast<std::uint8_t>((bits >> 8U) & 0xffU);
  bytes[2] = static_cast<std::uint8_t>((bits >> 16U) & 0xffU);
}

std::int32_t get_int24(const std::uint8_t* bytes) noexcept {
  const std::uint32_t bits = static_cast<std::uint32_t>(bytes[0]) |
                             static_cast<std::uint32_t>(bytes[1]) << 8U |
                             static_cast<std::uint32_t>(bytes[2]) << 16U;
  // Sign-extend bit 23 without relying on implementation-defined shifts.
  return (bits & 0x800000U) != 0 ? static_cast<std::int32_t>(bits) - 0x1000000
                                 : static_cast<std::int32_t>(bits);
}

double normalised_heading(double heading_rad) noexcept {
  constexpr double kLimit = kMaxHeadingTenthMilliRad / kHeadingUnitsPerRad;
  if (heading_rad >= -kLimit && heading_rad <= kLimit)
    return heading_rad;
  // NaN for NaN or infinity; to_fixed turns that into 0.
  return std::remainder(heading_rad, 2.0 * std::numbers::pi);
}

}  // namespace

can_frame encode_pose(const PoseReading& pose) noexcept {
  can_frame frame{};
  frame.can_id = kPoseFrameId;
  frame.can_dlc = kPoseFrameLength;
  put_int24(&frame.data[0], to_fixed(pose.x_m, kPoseMmPerMetre, kMinPoseMm, kMaxPoseMm));
  put_int24(&frame.data[3], to_fixed(pose.y_m, kPoseMmPerMetre, kMinPoseMm, kMaxPoseMm));
  const auto heading =
      static_cast<std::uint16_t>(to_fixed(normalised_heading(pose.heading_rad), kHeadingUnitsPerRad,
                                          -kMaxHeadingTenthMilliRad, kMaxHeadingTenthMilliRad));
  frame.data[6] = static_cast<std::uint8_t>(heading & 0xffU);
  frame.data[7] = static_cast<std::uint8_t>(heading >> 8U);
  return frame;
}

PoseDecodeResult decode_pose(const can_frame& frame) noexcept {
  PoseDecodeResult result;
  if ((frame.can_id & ~static_cast<canid_t>(CAN_SFF_MASK)) != 0) {
    result.error = DecodeError::kNotClassicDataFrame;
    return result;
  }
  if (frame.can_id != kPoseFrameId) {
    result.error = DecodeError::kUnknownId;
    return result;
  }
  if (frame.can_dlc != kPoseFrameLength) {
    result.error = DecodeError::kWrongLength;
    return result;
  }
  const auto heading = static_cast<std::int16_t>(
      static_cast<std::uint16_t>(frame.data[6] | static_cast<unsigned>(frame.data[7]) << 8U));
  if (heading < -kMaxHeadingTenthMilliRad || heading > kMaxHeadingTenthMilliRad) {
    result.error = DecodeError::kValueOutOfRange;
    return result;
  }
  result.pose.x_m = static_cast<double>(get_int24(&frame.data[0])) / kPoseMmPerMetre;
  result.pose.y_m = static_cast<double>(get_int24(&frame.data[3])) / kPoseMmPerMetre;
  result.pose.heading_rad = static_cast<double>(heading) / kHeadingUnitsPerRad;
  return result;
}

can_frame encode_goal(const EpisodeGoal& goal) noexcept {
  can_frame frame{};
  frame.can_id = kGoalFrameId;
  frame.can_dlc = kGoalFrameLength;
  put_int24(&frame.data[0], to_fixed(goal.x_m, kPoseMmPerMetre, kMinPoseMm, kMaxPoseMm));
  put_int24(&frame.data[3], to_fixed(goal.y_m, kPoseMmPerMetre, kMinPoseMm, kMaxPoseMm));
  frame.data[6] = static_cast<std::uint8_t>(goal.episode & 0xffU);
  frame.data[7] = static_cast<std::uint8_t>(goal.episode >> 8U);
  return frame;
}

GoalDecodeResult decode_goal(const can_frame& frame) noexcept {
  GoalDecodeResult result;
  if ((frame.can_id & ~static_cast<canid_t>(CAN_SFF_MASK)) != 0) {
    result.error = DecodeError::kNotClassicDataFrame;
    return result;
  }
  if (frame.can_id != kGoalFrameId) {
    result.error = DecodeError::kUnknownId;
    return result;
  }
  if (frame.can_dlc != kGoalFrameLength) {
    result.error = DecodeError::kWrongLength;
    return result;
  }
  result.goal.x_m = static_cast<double>(get_int24(&frame.data[0])) / kPoseMmPerMetre;
  result.goal.y_m = static_cast<double>(get_int24(&frame.data[3])) / kPoseMmPerMetre;
  result.goal.episode =
      static_cast<std::uint16_t>(frame.data[6] | static_cast<unsigned>(frame.data[7]) << 8U);
  return result;
}

}  // namespace swarm::drivers
