// The sensor-array driver: range and pose frames into a RangeScan and a Pose.
#include "swarm/drivers/range_sensor_array.hpp"

#include <gtest/gtest.h>
#include <linux/can/error.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "allocation_counter.hpp"
#include "swarm/drivers/heartbeat_frame.hpp"
#include "swarm/drivers/sync_frame.hpp"

namespace swarm::drivers {
namespace {

constexpr std::int64_t kMs = 1'000'000;

RangeSensorArrayConfig three_sensors() {
  RangeSensorArrayConfig config;
  config.sensor_count = 3;
  config.max_range_m = 5.0;
  config.range_stale_timeout_ns = 100 * kMs;
  config.pose_stale_timeout_ns = 50 * kMs;
  return config;
}

can_frame range(std::uint8_t sensor, std::uint16_t mm, std::uint8_t sequence,
                RangeStatus status = RangeStatus::kOk) {
  return encode_range({sensor, mm, status, sequence});
}

struct Snapshot {
  RangeScan scan;
  Pose pose;
};

Snapshot take(const RangeSensorArray& array, std::int64_t now_ns) {
  Snapshot s;
  array.snapshot(now_ns, s.scan, s.pose);
  return s;
}

TEST(RangeSensorArrayConfig, ValidateNamesTheBadField) {
  EXPECT_FALSE(RangeSensorArrayConfig{}.validate().has_value());
  EXPECT_FALSE(three_sensors().validate().has_value());
  auto problem = [](auto change) {
    RangeSensorArrayConfig config = three_sensors();
    change(config);
    return config.validate().value_or("");
  };
  EXPECT_NE(problem([](auto& c) { c.sensor_count = 0; }).find("sensor_count"), std::string::npos);
  EXPECT_NE(problem([](auto& c) { c.sensor_count = 33; }).find("sensor_count"), std::string::npos);
  EXPECT_TRUE(problem([](auto& c) { c.sensor_count = 32; }).empty());
  EXPECT_NE(problem([](auto& c) { c.max_range_m = 0.0; }).find("max_range_m"), std::string::npos);
  EXPECT_NE(problem([](auto& c) { c.max_range_m = 60.5; }).find("max_range_m"), std::string::npos);
  EXPECT_NE(problem([](auto& c) { c.max_range_m = std::nan(""); }).find("max_range_m"),
            std::string::npos);
  EXPECT_NE(problem([](auto& c) { c.range_stale_timeout_ns = 0; }).find("range_stale_timeout_ns"),
            std::string::npos);
  EXPECT_NE(problem([](auto& c) { c.pose_stale_timeout_ns = -1; }).find("pose_stale_timeout_ns"),
            std::string::npos);
}

TEST(RangeSensorArray, ABadSensorCountIsCutToTheCapacity) {
  RangeSensorArrayConfig config = three_sensors();
  config.sensor_count = 40;
  EXPECT_EQ(RangeSensorArray(config).config().sensor_count, kMaxRangeSensors);
  config.sensor_count = 0;
  EXPECT_EQ(RangeSensorArray(config).config().sensor_count, 1);
}

TEST(RangeSensorArray, StartsWithEverythingMissing) {
  const RangeSensorArray array(three_sensors());
  const Snapshot s = take(array, 1000 * kMs);
  EXPECT_EQ(s.scan.sensor_count, 3);
  for (std::size_t k = 0; k < kMaxRangeSensors; ++k) {
    EXPECT_EQ(s.scan.health[k], RangeHealth::kMissing) << k;
    EXPECT_EQ(s.scan.age_ns[k], kNeverReceivedAgeNs) << k;
    EXPECT_EQ(s.scan.distance_m[k], 5.0) << k;
  }
  EXPECT_FALSE(s.pose.valid);
  EXPECT_EQ(s.pose.age_ns, kNeverReceivedAgeNs);
  EXPECT_FALSE(array.healthy(1000 * kMs));
}

TEST(RangeSensorArray, HealthGoesFromMissingToOkToStaleAndBack) {
  RangeSensorArray array(three_sensors());
  ASSERT_EQ(array.accept(range(0, 1234, 1), 0), DecodeError::kNone);
  Snapshot s = take(array, 50 * kMs);
  EXPECT_EQ(s.scan.health[0], RangeHealth::kOk);
  EXPECT_DOUBLE_EQ(s.scan.distance_m[0], 1.234);
  EXPECT_EQ(s.scan.age_ns[0], 50 * kMs);
  EXPECT_EQ(s.scan.health[1], RangeHealth::kMissing);
  // At exactly the timeout the reading is still fresh; one nanosecond later it is stale.
  EXPECT_EQ(take(array, 100 * kMs).scan.health[0], RangeHealth::kOk);
  s = take(array, 100 * kMs + 1);
  EXPECT_EQ(s.scan.health[0], RangeHealth::kStale);
  EXPECT_DOUBLE_EQ(s.scan.distance_m[0], 1.234);  // the last reading, flagged stale
  EXPECT_EQ(s.scan.age_ns[0], 100 * kMs + 1);
  ASSERT_EQ(array.accept(range(0, 2000, 2), 300 * kMs), DecodeError::kNone);
  s = take(array, 310 * kMs);
  EXPECT_EQ(s.scan.health[0], RangeHealth::kOk);
  EXPECT_DOUBLE_EQ(s.scan.distance_m[0], 2.0);
  EXPECT_EQ(s.scan.age_ns[0], 10 * kMs);
}

TEST(RangeSensorArray, FaultNoEchoAndLongReadings) {
  RangeSensorArray array(three_sensors());
  ASSERT_EQ(array.accept(range(0, 800, 0, RangeStatus::kSensorFault), 0), DecodeError::kNone);
  ASSERT_EQ(array.accept(range(1, 0, 0, RangeStatus::kNoEcho), 0), DecodeError::kNone);
  ASSERT_EQ(array.accept(range(2, 7000, 0), 0), DecodeError::kNone);
  Snapshot s = take(array, 10 * kMs);
  EXPECT_EQ(s.scan.health[0], RangeHealth::kError);
  EXPECT_EQ(s.scan.distance_m[0], 5.0);  // a faulty sensor's number is not a distance
  EXPECT_EQ(s.scan.health[1], RangeHealth::kOk);
  EXPECT_EQ(s.scan.distance_m[1], 5.0);  // no echo: nothing within range
  EXPECT_EQ(s.scan.health[2], RangeHealth::kOk);
  EXPECT_EQ(s.scan.distance_m[2], 5.0);  // cut to max_range_m
  // A fault that is no longer reported is stale, not an error any more.
  EXPECT_EQ(take(array, 200 * kMs).scan.health[0], RangeHealth::kStale);
  // The sensor recovers.
  ASSERT_EQ(array.accept(range(0, 800, 1), 300 * kMs), DecodeError::kNone);
  s = take(array, 300 * kMs);
  EXPECT_EQ(s.scan.health[0], RangeHealth::kOk);
  EXPECT_DOUBLE_EQ(s.scan.distance_m[0], 0.8);
}

TEST(RangeSensorArray, PerSensorAgeAndIndependentSequences) {
  RangeSensorArray array(three_sensors());
  ASSERT_EQ(array.accept(range(0, 1000, 5), 10 * kMs), DecodeError::kNone);
  ASSERT_EQ(array.accept(range(1, 1000, 5), 20 * kMs), DecodeError::kNone);  // own sequence
  ASSERT_EQ(array.accept(range(2, 1000, 200), 30 * kMs), DecodeError::kNone);
  ASSERT_EQ(array.accept(range(0, 1000, 9), 40 * kMs), DecodeError::kNone);  // 6, 7, 8 lost
  const Snapshot s = take(array, 50 * kMs);
  EXPECT_EQ(s.scan.age_ns[0], 10 * kMs);
  EXPECT_EQ(s.scan.age_ns[1], 30 * kMs);
  EXPECT_EQ(s.scan.age_ns[2], 20 * kMs);
  EXPECT_EQ(array.sequence_counters(0).missed, 3U);
  EXPECT_EQ(array.sequence_counters(1).missed, 0U);
  EXPECT_EQ(array.counters().accepted(), 4U);
  // A clock that went back before the reading (a restarted simulation)
  // makes it stale, never fresh and never a negative age.
  EXPECT_EQ(take(array, 0).scan.age_ns[0], kNeverReceivedAgeNs - 1);
  EXPECT_EQ(take(array, 0).scan.health[0], RangeHealth::kStale);
  EXPECT_FALSE(array.healthy(0));
}

TEST(RangeSensorArray, PoseFreshness) {
  RangeSensorArray array(three_sensors());
  ASSERT_EQ(array.accept(encode_pose({1.5, -2.25, 0.75}), 10 * kMs), DecodeError::kNone);
  Snapshot s = take(array, 40 * kMs);
  EXPECT_TRUE(s.pose.valid);
  EXPECT_DOUBLE_EQ(s.pose.x_m, 1.5);
  EXPECT_DOUBLE_EQ(s.pose.y_m, -2.25);
  EXPECT_DOUBLE_EQ(s.pose.heading_rad, 0.75);
  EXPECT_EQ(s.pose.age_ns, 30 * kMs);
  EXPECT_TRUE(take(array, 60 * kMs).pose.valid);  // exactly the timeout
  s = take(array, 60 * kMs + 1);
  EXPECT_FALSE(s.pose.valid);
  EXPECT_DOUBLE_EQ(s.pose.x_m, 1.5);  // kept, but no longer valid
  EXPECT_EQ(s.pose.age_ns, 50 * kMs + 1);
}

TEST(RangeSensorArray, HealthyNeedsEverySensorOkAndAFreshPose) {
  RangeSensorArray array(three_sensors());
  for (std::uint8_t k = 0; k < 3; ++k)
    ASSERT_EQ(array.accept(range(k, 1000, 0), 0), DecodeError::kNone);
  EXPECT_FALSE(array.healthy(10 * kMs));  // no pose yet
  ASSERT_EQ(array.accept(encode_pose({0, 0, 0}), 0), DecodeError::kNone);
  EXPECT_TRUE(array.healthy(10 * kMs));
  EXPECT_FALSE(array.healthy(60 * kMs));  // pose stale
  ASSERT_EQ(array.accept(encode_pose({0, 0, 0}), 60 * kMs), DecodeError::kNone);
  ASSERT_EQ(array.accept(range(0, 1000, 1), 60 * kMs), DecodeError::kNone);
  ASSERT_EQ(array.accept(range(1, 1000, 1), 60 * kMs), DecodeError::kNone);
  EXPECT_FALSE(array.healthy(101 * kMs));  // sensor 2 went stale (last at 0)
  ASSERT_EQ(array.accept(range(2, 1000, 1, RangeStatus::kSensorFault), 101 * kMs),
            DecodeError::kNone);
  EXPECT_FALSE(array.healthy(101 * kMs));  // sensor 2 faulty
  ASSERT_EQ(array.accept(range(2, 1000, 2), 101 * kMs), DecodeError::kNone);
  EXPECT_TRUE(array.healthy(101 * kMs));
}

TEST(RangeSensorArray, OtherFramesOnTheBusAreNotOurs) {
  RangeSensorArray array(three_sensors());
  EXPECT_EQ(array.accept(encode_heartbeat({kPlantNode, NodeState::kOperational, 0, 0}), 0),
            DecodeError::kUnknownId);
  EXPECT_EQ(array.accept(encode_sync({1, 1000}), 0), DecodeError::kUnknownId);
  can_frame extended = range(0, 1000, 0);
  extended.can_id |= CAN_EFF_FLAG;
  EXPECT_EQ(array.accept(extended, 0), DecodeError::kNotClassicDataFrame);
  can_frame error{};
  error.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF;
  error.can_dlc = 8;
  EXPECT_EQ(array.accept(error, 0), DecodeError::kNotClassicDataFrame);
  EXPECT_EQ(array.not_ours(), 4U);
  EXPECT_EQ(array.counters().rejected_total(), 0U);  // a shared bus is not a broken bus
  EXPECT_EQ(array.counters().accepted(), 0U);
  EXPECT_EQ(take(array, 0).scan.health[0], RangeHealth::kMissing);
  // A range id beyond the configured sensors is a configuration mismatch: counted.
  EXPECT_EQ(array.accept(range(5, 1000, 0), 0), DecodeError::kUnknownId);
  EXPECT_EQ(array.counters().rejected(DecodeError::kUnknownId), 1U);
  EXPECT_EQ(array.not_ours(), 4U);
}

TEST(RangeSensorArray, CountsEveryRejectionAndKeepsTheLastGoodReading) {
  RangeSensorArray array(three_sensors());
  ASSERT_EQ(array.accept(range(1, 1000, 10), 0), DecodeError::kNone);
  ASSERT_EQ(array.accept(encode_pose({1.0, 1.0, 0.0}), 0), DecodeError::kNone);
  can_frame frame = range(1, 3000, 11);
  frame.can_dlc = 3;
  EXPECT_EQ(array.accept(frame, 10 * kMs), DecodeError::kWrongLength);
  frame = range(1, 3000, 11);
  frame.can_id |= CAN_RTR_FLAG;
  EXPECT_EQ(array.accept(frame, 10 * kMs), DecodeError::kNotClassicDataFrame);
  frame = range(1, 3000, 11);
  frame.data[0] = frame.data[1] = 0xff;
  EXPECT_EQ(array.accept(frame, 10 * kMs), DecodeError::kValueOutOfRange);
  frame = range(1, 3000, 11);
  frame.data[2] = 7;
  EXPECT_EQ(array.accept(frame, 10 * kMs), DecodeError::kUnknownStatus);
  EXPECT_EQ(array.accept(range(1, 3000, 10), 10 * kMs), DecodeError::kRepeatedSequence);
  EXPECT_EQ(array.accept(range(1, 3000, 9), 10 * kMs), DecodeError::kStaleSequence);
  frame = encode_pose({2.0, 2.0, 0.0});
  frame.data[6] = frame.data[7] = 0x7f;  // heading 32639 > 31416
  EXPECT_EQ(array.accept(frame, 10 * kMs), DecodeError::kValueOutOfRange);
  frame.can_dlc = 9;
  EXPECT_EQ(array.accept(frame, 10 * kMs), DecodeError::kWrongLength);

  const DecodeCounters& counters = array.counters();
  EXPECT_EQ(counters.accepted(), 2U);
  EXPECT_EQ(counters.rejected(DecodeError::kWrongLength), 2U);
  EXPECT_EQ(counters.rejected(DecodeError::kNotClassicDataFrame), 1U);
  EXPECT_EQ(counters.rejected(DecodeError::kValueOutOfRange), 2U);
  EXPECT_EQ(counters.rejected(DecodeError::kUnknownStatus), 1U);
  EXPECT_EQ(counters.rejected(DecodeError::kRepeatedSequence), 1U);
  EXPECT_EQ(counters.rejected(DecodeError::kStaleSequence), 1U);
  EXPECT_EQ(counters.rejected_total(), 8U);
  EXPECT_EQ(array.not_ours(), 0U);

  const Snapshot s = take(array, 20 * kMs);
  EXPECT_DOUBLE_EQ(s.scan.distance_m[1], 1.0);
  EXPECT_EQ(s.scan.age_ns[1], 20 * kMs);  // still the reading from t = 0
  EXPECT_DOUBLE_EQ(s.pose.x_m, 1.0);
  EXPECT_EQ(s.pose.age_ns, 20 * kMs);
  // The sequence check resumes from 10.
  EXPECT_EQ(array.accept(range(1, 3000, 11), 30 * kMs), DecodeError::kNone);
  EXPECT_EQ(array.sequence_counters(1).missed, 0U);
}

TEST(RangeSensorArray, SensorRebootResyncs) {
  RangeSensorArray array(three_sensors());
  ASSERT_EQ(array.accept(range(0, 1000, 100), 0), DecodeError::kNone);
  for (std::uint8_t s = 0; s < kResyncAfterRejections; ++s)
    EXPECT_EQ(array.accept(range(0, 2000, s), 10 * kMs), DecodeError::kStaleSequence);
  EXPECT_EQ(array.accept(range(0, 2000, 3), 20 * kMs), DecodeError::kNone);
  EXPECT_EQ(array.sequence_counters(0).resyncs, 1U);
  EXPECT_DOUBLE_EQ(take(array, 20 * kMs).scan.distance_m[0], 2.0);
}

TEST(RangeSensorArray, AllocatesNothingInSteadyState) {
  RangeSensorArrayConfig config = three_sensors();
  config.sensor_count = 24;
  RangeSensorArray array(config);
  RangeScan scan;
  Pose pose;
  can_frame heartbeat = encode_heartbeat({kMotorControllerNode, NodeState::kOperational, 0, 0});
  bool all_healthy = true;
  double distance_sum = 0.0;

  const long before = swarm::testing::heap_operations();
  std::int64_t now_ns = 0;
  for (int step = 0; step < 2000; ++step) {
    now_ns += 20 * kMs;
    const auto sequence = static_cast<std::uint8_t>(step);
    for (std::uint8_t k = 0; k < config.sensor_count; ++k)
      array.accept(range(k, static_cast<std::uint16_t>(500 + 10 * k), sequence), now_ns);
    array.accept(range(3, 100, sequence), now_ns);  // repeated: rejected
    array.accept(encode_pose({0.001 * step, -0.001 * step, 0.0}), now_ns);
    array.accept(heartbeat, now_ns);
    array.snapshot(now_ns + kMs, scan, pose);
    all_healthy = all_healthy && array.healthy(now_ns + kMs);
    distance_sum += scan.distance_m[23];
  }
  EXPECT_EQ(swarm::testing::heap_operations() - before, 0);
  EXPECT_TRUE(all_healthy);
  EXPECT_TRUE(pose.valid);
  EXPECT_NEAR(distance_sum, 2000 * 0.73, 1e-9);
  EXPECT_EQ(array.counters().accepted(), 2000U * 25U);
  EXPECT_EQ(array.counters().rejected(DecodeError::kRepeatedSequence), 2000U);
  EXPECT_EQ(array.not_ours(), 2000U);
}

}  // namespace
}  // namespace swarm::drivers
