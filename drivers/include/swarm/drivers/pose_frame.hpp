// Robot pose CAN frame codec (localisation or the simulator -> controller): a
// pure function pair over Linux `struct can_frame`, no I/O. Layout (classic
// CAN, 11-bit id; see drivers/README.md):
//   id       0x180
//   dlc      8
//   byte 0-2 x in millimetres, int24 two's complement, little-endian
//   byte 3-5 y in millimetres, int24 two's complement, little-endian
//   byte 6-7 heading in 1e-4 rad, int16 little-endian, -31416..31416
// No sequence number: a pose is as fresh as the time it was received, and the
// receiver keeps that time (RangeSensorArray does).
//
// Episode goal frame (HIL plant or mission planner -> controller), the same
// position layout:
//   id       0x190
//   dlc      8
//   byte 0-2 goal x in millimetres, int24 two's complement, little-endian
//   byte 3-5 goal y in millimetres, int24 two's complement, little-endian
//   byte 6-7 episode number, u16 little-endian, wraps at 65536
// A frame with an episode number other than the one running starts that
// episode with that goal; the same number again changes nothing (a plant may
// repeat the frame).
#pragma once

#include <linux/can.h>

#include <cstdint>

#include "swarm/drivers/decode_error.hpp"

namespace swarm::drivers {

inline constexpr canid_t kPoseFrameId = 0x180;
inline constexpr std::uint8_t kPoseFrameLength = 8;
// Positions are int24 millimetres: -8388.608 m .. 8388.607 m.
inline constexpr std::int32_t kMinPoseMm = -8388608;
inline constexpr std::int32_t kMaxPoseMm = 8388607;
inline constexpr double kPoseMmPerMetre = 1000.0;
// Heading is int16 in 1e-4 rad, within +-round(pi * 1e4).
inline constexpr std::int16_t kMaxHeadingTenthMilliRad = 31416;
inline constexpr double kHeadingUnitsPerRad = 10000.0;

struct PoseReading {
  double x_m = 0.0;
  double y_m = 0.0;
  double heading_rad = 0.0;
  friend bool operator==(const PoseReading&, const PoseReading&) = default;
};

// Result of a decode: `error == kNone` means `pose` is valid.
struct PoseDecodeResult {
  PoseReading pose;
  DecodeError error = DecodeError::kNone;
  explicit operator bool() const noexcept { return error == DecodeError::kNone; }
};

// Encodes a pose, rounding to the nearest millimetre and 1e-4 rad. Positions
// outside the int24 range are clamped to it (never wrapped); a heading outside
// [-3.1416, 3.1416] rad is first normalised to [-pi, pi] (it is an angle).
// NaN, and an infinite heading, encode as 0.
can_frame encode_pose(const PoseReading& pose) noexcept;

// Decodes a frame; any malformed frame gives an error and a zero pose.
PoseDecodeResult decode_pose(const can_frame& frame) noexcept;

inline constexpr canid_t kGoalFrameId = 0x190;
inline constexpr std::uint8_t kGoalFrameLength = 8;

struct EpisodeGoal {
  double x_m = 0.0;
  double y_m = 0.0;
  std::uint16_t episode = 0;
  friend bool operator==(const EpisodeGoal&, const EpisodeGoal&) = default;
};

struct GoalDecodeResult {
  EpisodeGoal goal;
  DecodeError error = DecodeError::kNone;
  explicit operator bool() const noexcept { return error == DecodeError::kNone; }
};

// Encodes a goal, rounding to the nearest millimetre; positions outside the
// int24 range are clamped to it, NaN encodes as 0.
can_frame encode_goal(const EpisodeGoal& goal) noexcept;
// Decodes a frame; any malformed frame gives an error and a zero goal.
GoalDecodeResult decode_goal(const can_frame& frame) noexcept;

}  // namespace swarm::drivers
