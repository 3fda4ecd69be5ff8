// Pose, motor command, SYNC and heartbeat frame codecs, and the sequence check.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>

#include "swarm/drivers/heartbeat_frame.hpp"
#include "swarm/drivers/motor_frame.hpp"
#include "swarm/drivers/pose_frame.hpp"
#include "swarm/drivers/sequence_check.hpp"
#include "swarm/drivers/sync_frame.hpp"

namespace swarm::drivers {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The rejections every decoder shares: flags (extended, remote, error, id bits
// above bit 10 without a flag) and every data length but the right one.
template <typename Decode>
void expect_rejects_framing(const can_frame& good, Decode decode) {
  ASSERT_TRUE(decode(good)) << describe(decode(good).error);
  for (const canid_t flag : {static_cast<canid_t>(CAN_EFF_FLAG), static_cast<canid_t>(CAN_RTR_FLAG),
                             static_cast<canid_t>(CAN_ERR_FLAG), canid_t{0x06000000U}}) {
    can_frame frame = good;
    frame.can_id |= flag;
    EXPECT_EQ(decode(frame).error, DecodeError::kNotClassicDataFrame) << std::hex << flag;
  }
  for (std::uint8_t dlc = 0; dlc <= 15; ++dlc) {
    if (dlc == good.can_dlc)
      continue;
    can_frame frame = good;
    frame.can_dlc = dlc;
    const auto decoded = decode(frame);
    EXPECT_EQ(decoded.error, DecodeError::kWrongLength) << "dlc " << int{dlc};
    EXPECT_FALSE(decoded);
  }
}

// ---------------------------------------------------------------- pose 0x180

TEST(PoseFrame, RoundTripsEveryField) {
  const PoseReading pose{1.234, -5.678, 1.5};
  const can_frame frame = encode_pose(pose);
  EXPECT_EQ(frame.can_id, 0x180U);
  EXPECT_EQ(frame.can_dlc, 8);
  const auto decoded = decode_pose(frame);
  ASSERT_TRUE(decoded) << describe(decoded.error);
  EXPECT_DOUBLE_EQ(decoded.pose.x_m, 1.234);
  EXPECT_DOUBLE_EQ(decoded.pose.y_m, -5.678);
  EXPECT_DOUBLE_EQ(decoded.pose.heading_rad, 1.5);
}

TEST(PoseFrame, LittleEndianTwosComplementBytePositions) {
  // x = 0x123456 mm, y = -2 mm, heading = -31416 (0x8548) in 1e-4 rad.
  const can_frame frame = encode_pose({1193.046, -0.002, -3.1416});
  const std::uint8_t expected[8] = {0x56, 0x34, 0x12, 0xfe, 0xff, 0xff, 0x48, 0x85};
  for (int i = 0; i < 8; ++i)
    EXPECT_EQ(frame.data[i], expected[i]) << "byte " << i;
  const auto decoded = decode_pose(frame);
  ASSERT_TRUE(decoded);
  EXPECT_DOUBLE_EQ(decoded.pose.x_m, 1193.046);
  EXPECT_DOUBLE_EQ(decoded.pose.y_m, -0.002);
  EXPECT_DOUBLE_EQ(decoded.pose.heading_rad, -3.1416);
}

TEST(PoseFrame, RoundTripsExtremeValues) {
  const PoseReading extreme{8388.607, -8388.608, 3.1416};
  const can_frame frame = encode_pose(extreme);
  EXPECT_EQ(frame.data[0], 0xff);
  EXPECT_EQ(frame.data[1], 0xff);
  EXPECT_EQ(frame.data[2], 0x7f);
  EXPECT_EQ(frame.data[3], 0x00);
  EXPECT_EQ(frame.data[4], 0x00);
  EXPECT_EQ(frame.data[5], 0x80);
  EXPECT_EQ(frame.data[6], 0xb8);  // 31416 = 0x7ab8
  EXPECT_EQ(frame.data[7], 0x7a);
  const auto decoded = decode_pose(frame);
  ASSERT_TRUE(decoded);
  EXPECT_DOUBLE_EQ(decoded.pose.x_m, 8388.607);
  EXPECT_DOUBLE_EQ(decoded.pose.y_m, -8388.608);
  EXPECT_DOUBLE_EQ(decoded.pose.heading_rad, 3.1416);
  // pi and -pi themselves round to the ends of the heading range.
  EXPECT_DOUBLE_EQ(decode_pose(encode_pose({0, 0, std::numbers::pi})).pose.heading_rad, 3.1416);
  EXPECT_DOUBLE_EQ(decode_pose(encode_pose({0, 0, -std::numbers::pi})).pose.heading_rad, -3.1416);
}

TEST(PoseFrame, EncodeRoundsToNearestMillimetre) {
  const auto decoded = decode_pose(encode_pose({0.0016, -0.0016, 0.00004}));
  ASSERT_TRUE(decoded);
  EXPECT_DOUBLE_EQ(decoded.pose.x_m, 0.002);
  EXPECT_DOUBLE_EQ(decoded.pose.y_m, -0.002);
  EXPECT_DOUBLE_EQ(decoded.pose.heading_rad, 0.0);
  EXPECT_DOUBLE_EQ(decode_pose(encode_pose({0.0014, 0, 0.00006})).pose.x_m, 0.001);
  EXPECT_DOUBLE_EQ(decode_pose(encode_pose({0, 0, 0.00006})).pose.heading_rad, 0.0001);
}

TEST(PoseFrame, EncodeClampsPositionsAndNormalisesHeading) {
  auto round_trip = [](const PoseReading& pose) {
    const auto decoded = decode_pose(encode_pose(pose));
    EXPECT_TRUE(decoded) << describe(decoded.error);
    return decoded.pose;
  };
  EXPECT_DOUBLE_EQ(round_trip({1e300, -1e300, 0}).x_m, 8388.607);
  EXPECT_DOUBLE_EQ(round_trip({1e300, -1e300, 0}).y_m, -8388.608);
  EXPECT_DOUBLE_EQ(round_trip({kInf, -kInf, 0}).x_m, 8388.607);
  EXPECT_DOUBLE_EQ(round_trip({kInf, -kInf, 0}).y_m, -8388.608);
  EXPECT_DOUBLE_EQ(round_trip({9000.0, 0, 0}).x_m, 8388.607);  // clamped, not wrapped
  const PoseReading nan = round_trip({kNaN, kNaN, kNaN});
  EXPECT_EQ(nan.x_m, 0.0);
  EXPECT_EQ(nan.y_m, 0.0);
  EXPECT_EQ(nan.heading_rad, 0.0);
  EXPECT_EQ(round_trip({0, 0, kInf}).heading_rad, 0.0);
  EXPECT_EQ(round_trip({0, 0, -kInf}).heading_rad, 0.0);
  // An angle beyond +-pi is the same direction within +-pi.
  EXPECT_DOUBLE_EQ(round_trip({0, 0, 1.5 * std::numbers::pi}).heading_rad, -1.5708);
  EXPECT_DOUBLE_EQ(round_trip({0, 0, -2.5 * std::numbers::pi}).heading_rad, -1.5708);
  EXPECT_DOUBLE_EQ(round_trip({0, 0, 2.0 * std::numbers::pi + 0.25}).heading_rad, 0.25);
  const double huge = round_trip({0, 0, 1e300}).heading_rad;
  EXPECT_GE(huge, -3.1416);
  EXPECT_LE(huge, 3.1416);
}

TEST(PoseFrame, RejectsMalformedFrames) {
  const can_frame good = encode_pose({1.0, 2.0, 0.5});
  expect_rejects_framing(good, decode_pose);
  for (const canid_t id : {0x17fU, 0x181U, 0x100U, 0x000U, 0x7ffU}) {
    can_frame frame = good;
    frame.can_id = id;
    EXPECT_EQ(decode_pose(frame).error, DecodeError::kUnknownId) << std::hex << id;
  }
  for (const std::uint16_t heading : {std::uint16_t{31417}, std::uint16_t{0x8547} /* -31417 */,
                                      std::uint16_t{0x8000}, std::uint16_t{0x7fff}}) {
    can_frame frame = good;
    frame.data[6] = static_cast<std::uint8_t>(heading & 0xffU);
    frame.data[7] = static_cast<std::uint8_t>(heading >> 8U);
    const auto decoded = decode_pose(frame);
    EXPECT_EQ(decoded.error, DecodeError::kValueOutOfRange) << heading;
    EXPECT_EQ(decoded.pose, PoseReading{});  // no partial result leaks out
  }
}

// ---------------------------------------------------------- episode goal 0x190

TEST(GoalFrame, RoundTripsEveryFieldInItsBytePositions) {
  // x = 0x123456 mm, y = -2 mm, episode 0xbeef.
  const can_frame frame = encode_goal({1193.046, -0.002, 0xbeef});
  EXPECT_EQ(frame.can_id, 0x190U);
  EXPECT_EQ(frame.can_dlc, 8);
  const std::uint8_t expected[8] = {0x56, 0x34, 0x12, 0xfe, 0xff, 0xff, 0xef, 0xbe};
  for (int i = 0; i < 8; ++i)
    EXPECT_EQ(frame.data[i], expected[i]) << "byte " << i;
  const auto decoded = decode_goal(frame);
  ASSERT_TRUE(decoded) << describe(decoded.error);
  EXPECT_DOUBLE_EQ(decoded.goal.x_m, 1193.046);
  EXPECT_DOUBLE_EQ(decoded.goal.y_m, -0.002);
  EXPECT_EQ(decoded.goal.episode, 0xbeef);
}

TEST(GoalFrame, ClampsAndRejects) {
  const auto far = decode_goal(encode_goal({1e9, -std::numeric_limits<double>::infinity(), 1}));
  ASSERT_TRUE(far);
  EXPECT_DOUBLE_EQ(far.goal.x_m, 8388.607);
  EXPECT_DOUBLE_EQ(far.goal.y_m, -8388.608);
  EXPECT_DOUBLE_EQ(decode_goal(encode_goal({std::nan(""), 0, 0})).goal.x_m, 0.0);
  can_frame short_frame = encode_goal({1, 2, 3});
  short_frame.can_dlc = 7;
  EXPECT_EQ(decode_goal(short_frame).error, DecodeError::kWrongLength);
  EXPECT_EQ(decode_goal(encode_pose({1, 2, 0})).error, DecodeError::kUnknownId);
  can_frame extended = encode_goal({1, 2, 3});
  extended.can_id |= CAN_EFF_FLAG;
  EXPECT_EQ(decode_goal(extended).error, DecodeError::kNotClassicDataFrame);
  EXPECT_FALSE(decode_goal(extended));
}

// ------------------------------------------------------- motor command 0x200

TEST(MotorFrame, RoundTripsEveryField) {
  const MotorCommand command{0.25, -1.5, MotorMode::kDrive, 7};
  const can_frame frame = encode_motor(command);
  EXPECT_EQ(frame.can_id, 0x200U);
  EXPECT_EQ(frame.can_dlc, 6);
  // v = 250 mm/s = 0x00fa, omega = -1500 mrad/s = 0xfa24, little-endian.
  const std::uint8_t expected[6] = {0xfa, 0x00, 0x24, 0xfa, 0x00, 0x07};
  for (int i = 0; i < 6; ++i)
    EXPECT_EQ(frame.data[i], expected[i]) << "byte " << i;
  const auto decoded = decode_motor(frame);
  ASSERT_TRUE(decoded) << describe(decoded.error);
  EXPECT_EQ(decoded.command, command);
}

TEST(MotorFrame, RoundTripsExtremeValues) {
  for (const MotorCommand command : {MotorCommand{5.0, -10.0, MotorMode::kDrive, 255},
                                     MotorCommand{-5.0, 10.0, MotorMode::kDrive, 0},
                                     MotorCommand{0.0, 0.0, MotorMode::kSafeStop, 128},
                                     MotorCommand{0.001, -0.001, MotorMode::kDrive, 1}}) {
    const auto decoded = decode_motor(encode_motor(command));
    ASSERT_TRUE(decoded) << describe(decoded.error);
    EXPECT_EQ(decoded.command, command);
  }
  const can_frame frame = encode_motor({5.0, -10.0, MotorMode::kDrive, 255});
  EXPECT_EQ(frame.data[0], 0x88);  // 5000 = 0x1388
  EXPECT_EQ(frame.data[1], 0x13);
  EXPECT_EQ(frame.data[2], 0xf0);  // -10000 = 0xd8f0
  EXPECT_EQ(frame.data[3], 0xd8);
  EXPECT_EQ(frame.data[5], 0xff);
}

TEST(MotorFrame, EncodeClampsAndZeroesNaN) {
  auto round_trip = [](const MotorCommand& command) {
    const auto decoded = decode_motor(encode_motor(command));
    EXPECT_TRUE(decoded) << describe(decoded.error);
    return decoded.command;
  };
  EXPECT_EQ(round_trip({100.0, -100.0, MotorMode::kDrive, 0}).v_mps, 5.0);
  EXPECT_EQ(round_trip({100.0, -100.0, MotorMode::kDrive, 0}).omega_radps, -10.0);
  EXPECT_EQ(round_trip({-kInf, kInf, MotorMode::kDrive, 0}).v_mps, -5.0);
  EXPECT_EQ(round_trip({-kInf, kInf, MotorMode::kDrive, 0}).omega_radps, 10.0);
  EXPECT_EQ(round_trip({40.0, 0.0, MotorMode::kDrive, 0}).v_mps, 5.0);  // not wrapped to int16
  EXPECT_EQ(round_trip({kNaN, kNaN, MotorMode::kDrive, 0}).v_mps, 0.0);
  EXPECT_EQ(round_trip({kNaN, kNaN, MotorMode::kDrive, 0}).omega_radps, 0.0);
  EXPECT_DOUBLE_EQ(round_trip({0.0016, -0.0016, MotorMode::kDrive, 0}).v_mps, 0.002);
  EXPECT_DOUBLE_EQ(round_trip({0.0016, -0.0016, MotorMode::kDrive, 0}).omega_radps, -0.002);
  // Safe stop carries no speed, whatever the command said; an unknown mode is a safe stop.
  const can_frame stop = encode_motor({1.0, 1.0, MotorMode::kSafeStop, 3});
  EXPECT_EQ(stop.data[0] | stop.data[1] | stop.data[2] | stop.data[3], 0);
  EXPECT_EQ(stop.data[4], 1);
  EXPECT_EQ(stop.data[5], 3);
  const can_frame unknown = encode_motor({1.0, 1.0, static_cast<MotorMode>(7), 3});
  EXPECT_EQ(unknown.data[4], 1);
  EXPECT_EQ(unknown.data[0], 0);
}

TEST(MotorFrame, RejectsMalformedFrames) {
  const can_frame good = encode_motor({0.5, 0.5, MotorMode::kDrive, 9});
  expect_rejects_framing(good, decode_motor);
  for (const canid_t id : {0x1ffU, 0x201U, 0x180U}) {
    can_frame frame = good;
    frame.can_id = id;
    EXPECT_EQ(decode_motor(frame).error, DecodeError::kUnknownId) << std::hex << id;
  }
  can_frame frame = good;
  frame.data[0] = 0x89;  // v = 5001 mm/s
  frame.data[1] = 0x13;
  EXPECT_EQ(decode_motor(frame).error, DecodeError::kValueOutOfRange);
  frame = good;
  frame.data[0] = 0x77;  // v = -5001 mm/s = 0xec77
  frame.data[1] = 0xec;
  EXPECT_EQ(decode_motor(frame).error, DecodeError::kValueOutOfRange);
  frame = good;
  frame.data[2] = 0xef;  // omega = -10001 mrad/s = 0xd8ef
  frame.data[3] = 0xd8;
  EXPECT_EQ(decode_motor(frame).error, DecodeError::kValueOutOfRange);
  frame = good;
  frame.data[2] = 0x11;  // omega = 10001 mrad/s = 0x2711
  frame.data[3] = 0x27;
  EXPECT_EQ(decode_motor(frame).error, DecodeError::kValueOutOfRange);
  frame = good;
  frame.data[4] = 2;  // first unknown mode
  EXPECT_EQ(decode_motor(frame).error, DecodeError::kUnknownStatus);
  frame.data[4] = 0xff;
  EXPECT_EQ(decode_motor(frame).error, DecodeError::kUnknownStatus);
  frame = good;
  frame.data[4] = 1;  // safe stop with non-zero speeds
  const auto moving_stop = decode_motor(frame);
  EXPECT_EQ(moving_stop.error, DecodeError::kValueOutOfRange);
  EXPECT_EQ(moving_stop.command, MotorCommand{});
  frame.data[0] = frame.data[1] = 0;  // omega still non-zero
  EXPECT_EQ(decode_motor(frame).error, DecodeError::kValueOutOfRange);
  frame.data[2] = frame.data[3] = 0;
  EXPECT_TRUE(decode_motor(frame));
}

// ----------------------------------------------------------------- SYNC 0x080

TEST(SyncFrame, RoundTripsEveryFieldLittleEndian) {
  const SyncTick sync{0x12345678U, 50000};
  const can_frame frame = encode_sync(sync);
  EXPECT_EQ(frame.can_id, 0x080U);
  EXPECT_EQ(frame.can_dlc, 8);
  const std::uint8_t expected[8] = {0x78, 0x56, 0x34, 0x12, 0x50, 0xc3, 0x00, 0x00};
  for (int i = 0; i < 8; ++i)
    EXPECT_EQ(frame.data[i], expected[i]) << "byte " << i;
  const auto decoded = decode_sync(frame);
  ASSERT_TRUE(decoded) << describe(decoded.error);
  EXPECT_EQ(decoded.sync, sync);
  EXPECT_EQ(decoded.sync.period_ns(), 50'000'000);
}

TEST(SyncFrame, RoundTripsExtremeValuesAndClampsThePeriod) {
  for (const SyncTick sync : {SyncTick{0, 1}, SyncTick{0xffffffffU, 1'000'000}}) {
    const auto decoded = decode_sync(encode_sync(sync));
    ASSERT_TRUE(decoded) << describe(decoded.error);
    EXPECT_EQ(decoded.sync, sync);
  }
  EXPECT_EQ(SyncTick({0, 1'000'000}).period_ns(), 1'000'000'000);
  EXPECT_EQ(decode_sync(encode_sync({5, 0})).sync.period_us, 1U);
  EXPECT_EQ(decode_sync(encode_sync({5, 0xffffffffU})).sync.period_us, 1'000'000U);
  EXPECT_EQ(decode_sync(encode_sync({5, 0xffffffffU})).sync.tick, 5U);
}

TEST(SyncFrame, RejectsMalformedFrames) {
  const can_frame good = encode_sync({1, 10000});
  expect_rejects_framing(good, decode_sync);
  for (const canid_t id : {0x000U, 0x07fU, 0x081U, 0x700U}) {
    can_frame frame = good;
    frame.can_id = id;
    EXPECT_EQ(decode_sync(frame).error, DecodeError::kUnknownId) << std::hex << id;
  }
  can_frame frame = good;
  frame.data[4] = frame.data[5] = frame.data[6] = frame.data[7] = 0;  // period 0
  EXPECT_EQ(decode_sync(frame).error, DecodeError::kValueOutOfRange);
  frame.data[4] = 0x41;  // 1,000,001 = 0x000f4241
  frame.data[5] = 0x42;
  frame.data[6] = 0x0f;
  EXPECT_EQ(decode_sync(frame).error, DecodeError::kValueOutOfRange);
  frame.data[4] = 0x40;  // 1,000,000: the largest period
  EXPECT_TRUE(decode_sync(frame));
  frame.data[7] = 0x80;
  const auto high = decode_sync(frame);
  EXPECT_EQ(high.error, DecodeError::kValueOutOfRange);
  EXPECT_EQ(high.sync, SyncTick{});
}

// ------------------------------------------------------- heartbeat 0x700+node

TEST(HeartbeatFrame, RoundTripsEveryFieldLittleEndian) {
  const Heartbeat heartbeat{kMotorControllerNode, NodeState::kOperational, 42, 0xbeef};
  const can_frame frame = encode_heartbeat(heartbeat);
  EXPECT_EQ(frame.can_id, 0x703U);
  EXPECT_EQ(frame.can_dlc, 4);
  EXPECT_EQ(frame.data[0], 1);
  EXPECT_EQ(frame.data[1], 42);
  EXPECT_EQ(frame.data[2], 0xef);
  EXPECT_EQ(frame.data[3], 0xbe);
  const auto decoded = decode_heartbeat(frame);
  ASSERT_TRUE(decoded) << describe(decoded.error);
  EXPECT_EQ(decoded.heartbeat, heartbeat);
}

TEST(HeartbeatFrame, RoundTripsEveryNodeAndState) {
  EXPECT_EQ(kRobotControllerNode, 1);
  EXPECT_EQ(kPlantNode, 2);
  EXPECT_EQ(kMotorControllerNode, 3);
  EXPECT_EQ(kFirstSensorBoardNode, 16);
  for (unsigned node = kMinNodeId; node <= kMaxNodeId; ++node) {
    for (const NodeState state :
         {NodeState::kBooting, NodeState::kOperational, NodeState::kFault, NodeState::kSafeStop}) {
      const Heartbeat heartbeat{static_cast<std::uint8_t>(node), state,
                                static_cast<std::uint8_t>(node * 2U),
                                static_cast<std::uint16_t>(node << 9U)};
      const can_frame frame = encode_heartbeat(heartbeat);
      EXPECT_EQ(frame.can_id, 0x700U + node);
      const auto decoded = decode_heartbeat(frame);
      ASSERT_TRUE(decoded) << describe(decoded.error);
      EXPECT_EQ(decoded.heartbeat, heartbeat);
    }
  }
  const Heartbeat all_faults{127, NodeState::kFault, 255, 0xffff};
  EXPECT_EQ(decode_heartbeat(encode_heartbeat(all_faults)).heartbeat, all_faults);
}

TEST(HeartbeatFrame, EncodeClampsNodeAndUnknownState) {
  EXPECT_EQ(encode_heartbeat({0, NodeState::kOperational, 0, 0}).can_id, 0x701U);
  EXPECT_EQ(encode_heartbeat({200, NodeState::kOperational, 0, 0}).can_id, 0x77fU);
  EXPECT_EQ(encode_heartbeat({5, static_cast<NodeState>(9), 0, 0}).data[0],
            static_cast<std::uint8_t>(NodeState::kFault));
}

TEST(HeartbeatFrame, RejectsMalformedFrames) {
  const can_frame good = encode_heartbeat({kPlantNode, NodeState::kOperational, 1, 0});
  expect_rejects_framing(good, decode_heartbeat);
  for (const canid_t id : {0x700U, 0x780U, 0x6ffU, 0x7ffU, 0x080U}) {
    can_frame frame = good;
    frame.can_id = id;
    EXPECT_EQ(decode_heartbeat(frame).error, DecodeError::kUnknownId) << std::hex << id;
  }
  can_frame frame = good;
  frame.data[0] = 4;  // first unknown state
  const auto unknown = decode_heartbeat(frame);
  EXPECT_EQ(unknown.error, DecodeError::kUnknownStatus);
  EXPECT_EQ(unknown.heartbeat, Heartbeat{});
  frame.data[0] = 0xff;
  EXPECT_EQ(decode_heartbeat(frame).error, DecodeError::kUnknownStatus);
}

// -------------------------------------------------------------- sequence check

TEST(SequenceCheck, AcceptsTheFirstValueAndRejectsRepeats) {
  SequenceCheck<std::uint8_t> check;
  EXPECT_FALSE(check.has_last());
  EXPECT_EQ(check.check(200), DecodeError::kNone);
  EXPECT_TRUE(check.has_last());
  EXPECT_EQ(check.last(), 200);
  EXPECT_EQ(check.check(200), DecodeError::kRepeatedSequence);
  EXPECT_EQ(check.check(201), DecodeError::kNone);
  EXPECT_EQ(check.counters().accepted, 2U);
  EXPECT_EQ(check.counters().repeated, 1U);
  EXPECT_EQ(check.counters().missed, 0U);
}

TEST(SequenceCheck, RejectsOlderValuesByModularDistance) {
  SequenceCheck<std::uint8_t> check;
  ASSERT_EQ(check.check(10), DecodeError::kNone);
  EXPECT_EQ(check.check(9), DecodeError::kStaleSequence);
  EXPECT_EQ(check.check(138), DecodeError::kStaleSequence);  // forward 128: half the range
  EXPECT_EQ(check.counters().stale, 2U);
  EXPECT_EQ(check.check(137), DecodeError::kNone);  // forward 127: newer, 126 missed
  EXPECT_EQ(check.counters().missed, 126U);
  EXPECT_EQ(check.check(10), DecodeError::kStaleSequence);  // forward 129 from 137
}

TEST(SequenceCheck, WrapsAroundWithoutLosses) {
  SequenceCheck<std::uint8_t> check;
  for (const std::uint8_t s :
       {std::uint8_t{253}, std::uint8_t{254}, std::uint8_t{255}, std::uint8_t{0}, std::uint8_t{1}})
    EXPECT_EQ(check.check(s), DecodeError::kNone) << int{s};
  EXPECT_EQ(check.counters().accepted, 5U);
  EXPECT_EQ(check.counters().missed, 0U);
  EXPECT_EQ(check.check(255), DecodeError::kStaleSequence);  // older across the wrap
  EXPECT_EQ(check.check(4), DecodeError::kNone);             // 2 and 3 missed
  EXPECT_EQ(check.counters().missed, 2U);
  EXPECT_EQ(check.check(250), DecodeError::kStaleSequence);  // 4 -> 250 is forward 246: older
}

TEST(SequenceCheck, CountsGaps) {
  SequenceCheck<std::uint8_t> check;
  ASSERT_EQ(check.check(0), DecodeError::kNone);
  ASSERT_EQ(check.check(3), DecodeError::kNone);
  EXPECT_EQ(check.counters().missed, 2U);
  ASSERT_EQ(check.check(254), DecodeError::kStaleSequence);
  SequenceCheck<std::uint32_t> ticks;
  ASSERT_EQ(ticks.check(0xfffffffeU), DecodeError::kNone);
  ASSERT_EQ(ticks.check(1), DecodeError::kNone);  // forward 3 across the u32 wrap
  EXPECT_EQ(ticks.counters().missed, 2U);
}

TEST(SequenceCheck, Uint32UsesHalfOfTwoToThe32) {
  SequenceCheck<std::uint32_t> ticks;
  ASSERT_EQ(ticks.check(1000), DecodeError::kNone);
  EXPECT_EQ(ticks.check(999), DecodeError::kStaleSequence);
  EXPECT_EQ(ticks.check(1000U + 0x80000000U), DecodeError::kStaleSequence);
  EXPECT_EQ(ticks.check(1000U + 0x7fffffffU), DecodeError::kNone);
  EXPECT_EQ(ticks.counters().missed, 0x7ffffffeU);
}

TEST(SequenceCheck, ResyncsAfterASendersReboot) {
  SequenceCheck<std::uint8_t> check;
  ASSERT_EQ(check.check(100), DecodeError::kNone);
  // The sender reboots and counts from 0 again: older than 100.
  for (std::uint8_t s = 0; s < kResyncAfterRejections; ++s)
    EXPECT_EQ(check.check(s), DecodeError::kStaleSequence) << int{s};
  EXPECT_EQ(check.counters().consecutive_rejections, kResyncAfterRejections);
  EXPECT_EQ(check.check(3), DecodeError::kNone);
  EXPECT_EQ(check.counters().resyncs, 1U);
  EXPECT_EQ(check.counters().consecutive_rejections, 0U);
  EXPECT_EQ(check.counters().missed, 0U);  // a fresh start, not a gap
  EXPECT_EQ(check.last(), 3);
  EXPECT_EQ(check.check(4), DecodeError::kNone);
  EXPECT_EQ(check.check(2), DecodeError::kStaleSequence);
  EXPECT_EQ(check.counters().resyncs, 1U);
}

TEST(SequenceCheck, ResyncNeedsConsecutiveRejections) {
  SequenceCheck<std::uint8_t> check;
  ASSERT_EQ(check.check(100), DecodeError::kNone);
  EXPECT_EQ(check.check(50), DecodeError::kStaleSequence);
  EXPECT_EQ(check.check(51), DecodeError::kStaleSequence);
  EXPECT_EQ(check.check(101), DecodeError::kNone);  // the old stream goes on
  EXPECT_EQ(check.check(52), DecodeError::kStaleSequence);
  EXPECT_EQ(check.check(53), DecodeError::kStaleSequence);
  EXPECT_EQ(check.check(54), DecodeError::kStaleSequence);
  EXPECT_EQ(check.counters().resyncs, 0U);
  EXPECT_EQ(check.check(55), DecodeError::kNone);
  EXPECT_EQ(check.counters().resyncs, 1U);
}

TEST(SequenceCheck, AStuckSenderIsNeverAcceptedAgain) {
  SequenceCheck<std::uint8_t> check;
  ASSERT_EQ(check.check(7), DecodeError::kNone);
  for (int i = 0; i < 10; ++i)
    EXPECT_EQ(check.check(7), DecodeError::kRepeatedSequence) << i;
  EXPECT_EQ(check.counters().repeated, 10U);
  EXPECT_EQ(check.counters().resyncs, 0U);
  // Repeats count towards a resync: after them an older number starts afresh.
  EXPECT_EQ(check.check(2), DecodeError::kNone);
  EXPECT_EQ(check.counters().resyncs, 1U);
}

TEST(SequenceCheck, ARejectionChangesOnlyTheRejectionCounters) {
  SequenceCheck<std::uint8_t> check;
  ASSERT_EQ(check.check(40), DecodeError::kNone);
  ASSERT_EQ(check.check(45), DecodeError::kNone);
  const SequenceCounters before = check.counters();
  ASSERT_EQ(check.check(45), DecodeError::kRepeatedSequence);
  ASSERT_EQ(check.check(44), DecodeError::kStaleSequence);
  EXPECT_EQ(check.last(), 45);
  SequenceCounters expected = before;
  expected.repeated += 1;
  expected.stale += 1;
  expected.consecutive_rejections = 2;
  EXPECT_EQ(check.counters(), expected);
  EXPECT_EQ(check.check(46), DecodeError::kNone);  // continues from 45: no gap
  EXPECT_EQ(check.counters().missed, before.missed);
}

TEST(SequenceCheck, RestartAcceptsAnyNextValue) {
  SequenceCheck<std::uint8_t> check;
  ASSERT_EQ(check.check(100), DecodeError::kNone);
  check.restart();
  EXPECT_FALSE(check.has_last());
  EXPECT_EQ(check.check(100), DecodeError::kNone);
  EXPECT_EQ(check.counters().accepted, 2U);
  EXPECT_EQ(check.counters().resyncs, 0U);
}

}  // namespace
}  // namespace swarm::drivers
