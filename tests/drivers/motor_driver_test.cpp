// The motor driver (limits, ramp, safe stop) and the plant-side receiver.
#include "swarm/drivers/motor_driver.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "allocation_counter.hpp"
#include "swarm/drivers/heartbeat_frame.hpp"

namespace swarm::drivers {
namespace {

constexpr std::int64_t kMs = 1'000'000;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kTolerance = 1e-12;

MotorLimits test_limits() {
  MotorLimits limits;
  limits.max_speed_mps = 1.0;
  limits.max_omega_radps = 2.0;
  limits.max_acceleration_mps2 = 1.0;
  limits.max_angular_acceleration_radps2 = 4.0;
  limits.max_command_interval_s = 0.5;
  return limits;
}

MotorCommand sent(const can_frame& frame) {
  const auto decoded = decode_motor(frame);
  EXPECT_TRUE(decoded) << describe(decoded.error);
  return decoded.command;
}

TEST(MotorLimits, ValidateNamesTheBadField) {
  EXPECT_FALSE(MotorLimits{}.validate().has_value());
  EXPECT_FALSE(test_limits().validate().has_value());
  auto problem = [](auto change) {
    MotorLimits limits = test_limits();
    change(limits);
    return limits.validate().value_or("");
  };
  EXPECT_NE(problem([](auto& l) { l.max_speed_mps = 0.0; }).find("max_speed_mps"),
            std::string::npos);
  EXPECT_NE(problem([](auto& l) { l.max_speed_mps = 5.5; }).find("max_speed_mps"),
            std::string::npos);
  EXPECT_TRUE(problem([](auto& l) { l.max_speed_mps = 5.0; }).empty());
  EXPECT_NE(problem([](auto& l) { l.max_speed_mps = kNaN; }).find("max_speed_mps"),
            std::string::npos);
  EXPECT_NE(problem([](auto& l) { l.max_omega_radps = 11.0; }).find("max_omega_radps"),
            std::string::npos);
  EXPECT_NE(problem([](auto& l) { l.max_acceleration_mps2 = 0.0; }).find("max_acceleration_mps2"),
            std::string::npos);
  EXPECT_NE(problem([](auto& l) { l.max_acceleration_mps2 = kInf; }).find("max_acceleration_mps2"),
            std::string::npos);
  EXPECT_NE(problem([](auto& l) {
              l.max_angular_acceleration_radps2 = -1.0;
            }).find("max_angular_acceleration_radps2"),
            std::string::npos);
  EXPECT_NE(problem([](auto& l) { l.max_command_interval_s = 0.0; }).find("max_command_interval_s"),
            std::string::npos);
}

TEST(MotorDriver, FirstCommandStartsFromStandstill) {
  MotorDriver driver(test_limits());
  const MotorCommand first = sent(driver.command(0.5, 1.0, 0));
  EXPECT_EQ(first.v_mps, 0.0);
  EXPECT_EQ(first.omega_radps, 0.0);
  EXPECT_EQ(first.mode, MotorMode::kDrive);
  EXPECT_EQ(first.sequence, 0);
  EXPECT_EQ(driver.counters().rate_limited, 1U);
  const MotorCommand second = sent(driver.command(0.5, 1.0, 100 * kMs));
  EXPECT_DOUBLE_EQ(second.v_mps, 0.1);        // 1 m/s^2 for 0.1 s
  EXPECT_DOUBLE_EQ(second.omega_radps, 0.4);  // 4 rad/s^2 for 0.1 s
  EXPECT_EQ(second.sequence, 1);
  EXPECT_NEAR(driver.last_command().v_mps, 0.1, kTolerance);
  EXPECT_EQ(driver.counters().drive_commands, 2U);
  EXPECT_EQ(driver.counters().rate_limited, 2U);
}

TEST(MotorDriver, LimitsAccelerationByTheElapsedTime) {
  MotorDriver driver(test_limits());
  driver.command(0.0, 0.0, 0);
  EXPECT_DOUBLE_EQ(sent(driver.command(1.0, -2.0, 50 * kMs)).v_mps, 0.05);
  EXPECT_DOUBLE_EQ(sent(driver.command(1.0, -2.0, 100 * kMs)).v_mps, 0.10);
  const MotorCommand longer = sent(driver.command(1.0, -2.0, 300 * kMs));  // dt 0.2 s
  EXPECT_DOUBLE_EQ(longer.v_mps, 0.30);
  EXPECT_DOUBLE_EQ(longer.omega_radps, -1.2);  // 4 rad/s^2 * 0.3 s
  // Deceleration is limited alike.
  EXPECT_DOUBLE_EQ(sent(driver.command(0.0, 0.0, 400 * kMs)).v_mps, 0.20);
  // A target within reach is taken exactly, and that is not rate limiting.
  const auto limited = driver.counters().rate_limited;
  EXPECT_NEAR(sent(driver.command(0.25, -0.5, 500 * kMs)).v_mps, 0.25, kTolerance);
  EXPECT_EQ(driver.last_command().v_mps, 0.25);
  EXPECT_EQ(driver.last_command().omega_radps, -0.5);
  EXPECT_EQ(driver.counters().rate_limited, limited);
  // No time passed, or the clock went backwards: no change at all.
  EXPECT_NEAR(sent(driver.command(1.0, 2.0, 500 * kMs)).v_mps, 0.25, kTolerance);
  EXPECT_NEAR(sent(driver.command(1.0, 2.0, 400 * kMs)).v_mps, 0.25, kTolerance);
  EXPECT_EQ(driver.counters().rate_limited, limited + 2);
}

TEST(MotorDriver, ClampsToTheSpeedLimits) {
  MotorLimits brisk = test_limits();
  brisk.max_acceleration_mps2 = 1000.0;  // any ramp reaches the limits in one step
  brisk.max_angular_acceleration_radps2 = 1000.0;
  MotorDriver driver(brisk);
  driver.command(0.0, 0.0, 0);
  const MotorCommand fast = sent(driver.command(3.0, -5.0, 100 * kMs));
  EXPECT_DOUBLE_EQ(fast.v_mps, 1.0);
  EXPECT_DOUBLE_EQ(fast.omega_radps, -2.0);
  EXPECT_EQ(driver.counters().clamped, 1U);
  EXPECT_EQ(driver.counters().rate_limited, 0U);
  const MotorCommand reverse = sent(driver.command(-1e300, 1e300, 200 * kMs));
  EXPECT_DOUBLE_EQ(reverse.v_mps, -1.0);
  EXPECT_DOUBLE_EQ(reverse.omega_radps, 2.0);
  EXPECT_EQ(driver.counters().clamped, 2U);
  driver.command(0.5, 0.5, 300 * kMs);
  EXPECT_EQ(driver.counters().clamped, 2U);
}

TEST(MotorDriver, SafeStopBypassesTheRampAndTheNextCommandRampsUpFromZero) {
  MotorDriver driver(test_limits());
  driver.command(0.0, 0.0, 0);
  for (std::int64_t t = 100; t <= 1000; t += 100)
    driver.command(0.8, 1.0, t * kMs);
  ASSERT_NEAR(driver.last_command().v_mps, 0.8, kTolerance);
  const can_frame stop = driver.safe_stop(1010 * kMs);
  const MotorCommand stopped = sent(stop);
  EXPECT_EQ(stopped.mode, MotorMode::kSafeStop);
  EXPECT_EQ(stopped.v_mps, 0.0);  // at once, not 0.79
  EXPECT_EQ(stopped.omega_radps, 0.0);
  EXPECT_EQ(stopped.sequence, 11);  // after 11 drive commands
  EXPECT_EQ(driver.last_command().mode, MotorMode::kSafeStop);
  EXPECT_EQ(driver.counters().safe_stops, 1U);
  const MotorCommand resumed = sent(driver.command(0.8, 1.0, 1110 * kMs));
  EXPECT_EQ(resumed.mode, MotorMode::kDrive);
  EXPECT_DOUBLE_EQ(resumed.v_mps, 0.1);
  EXPECT_DOUBLE_EQ(resumed.omega_radps, 0.4);
  EXPECT_EQ(resumed.sequence, 12);
}

TEST(MotorDriver, AGapLongerThanTheCommandIntervalRampsAgainFromStandstill) {
  MotorDriver driver(test_limits());  // 1 m/s^2, interval 0.5 s
  driver.command(0.0, 0.0, 0);
  for (std::int64_t t = 100; t <= 1000; t += 100)
    driver.command(1.0, 0.0, t * kMs);
  ASSERT_NEAR(driver.last_command().v_mps, 1.0, kTolerance);
  // A safe stop, then a command after a pause of 5 s: not a jump to 1 m/s
  // (acceleration times 5 s), but one interval's ramp from standstill.
  driver.safe_stop(1100 * kMs);
  EXPECT_DOUBLE_EQ(sent(driver.command(1.0, 0.0, 6100 * kMs)).v_mps, 0.5);
  // The same after a loop that stalled while driving: from standstill.
  for (std::int64_t t = 6200; t <= 7000; t += 100)
    driver.command(1.0, 0.0, t * kMs);
  ASSERT_NEAR(driver.last_command().v_mps, 1.0, kTolerance);
  EXPECT_DOUBLE_EQ(sent(driver.command(1.0, 0.0, 9000 * kMs)).v_mps, 0.5);
  // Within the interval the ramp continues from the last command.
  EXPECT_DOUBLE_EQ(sent(driver.command(1.0, 0.0, 9400 * kMs)).v_mps, 0.9);
}

TEST(MotorDriver, NonFiniteInputCommandsZeroWithinTheLimits) {
  MotorDriver driver(test_limits());
  driver.command(0.0, 0.0, 0);
  ASSERT_DOUBLE_EQ(sent(driver.command(0.5, 1.0, 1000 * kMs)).v_mps, 0.5);
  const MotorCommand nan = sent(driver.command(kNaN, 1.0, 1100 * kMs));
  EXPECT_DOUBLE_EQ(nan.v_mps, 0.4);        // decelerating towards 0
  EXPECT_DOUBLE_EQ(nan.omega_radps, 0.6);  // omega's good value is not trusted either
  EXPECT_EQ(driver.counters().rejected_inputs, 1U);
  EXPECT_EQ(driver.counters().clamped, 0U);
  driver.command(0.2, kInf, 1200 * kMs);
  driver.command(-kInf, 0.0, 1300 * kMs);
  EXPECT_EQ(driver.counters().rejected_inputs, 3U);
  EXPECT_TRUE(std::isfinite(driver.last_command().v_mps));
  const MotorCommand settled = sent(driver.command(kNaN, kNaN, 5000 * kMs));
  EXPECT_EQ(settled.v_mps, 0.0);
  EXPECT_EQ(settled.omega_radps, 0.0);
  EXPECT_EQ(settled.mode, MotorMode::kDrive);
}

TEST(MotorDriver, SequenceWrapsAt255) {
  MotorDriver driver(test_limits());
  for (int i = 0; i < 600; ++i) {
    const can_frame frame =
        i % 7 == 0 ? driver.safe_stop(i * kMs) : driver.command(0.1, 0.0, i * kMs);
    ASSERT_EQ(frame.data[5], i % 256) << i;
  }
  EXPECT_EQ(driver.last_command().sequence, 599 % 256);
}

TEST(MotorCommandReceiver, AcceptsInOrderCommandsAndDropsTheRest) {
  MotorDriver driver(test_limits());
  MotorCommandReceiver receiver(100 * kMs);
  EXPECT_FALSE(receiver.fresh(0));
  EXPECT_EQ(receiver.active_command(0).mode, MotorMode::kSafeStop);  // nothing yet

  driver.command(0.0, 0.0, 0);
  const can_frame first = driver.command(0.5, 0.0, 100 * kMs);
  EXPECT_EQ(receiver.accept(first, 100 * kMs), DecodeError::kNone);
  EXPECT_EQ(receiver.accept(first, 110 * kMs), DecodeError::kRepeatedSequence);
  const can_frame second = driver.command(0.5, 0.0, 200 * kMs);
  const can_frame third = driver.command(0.5, 0.0, 300 * kMs);
  EXPECT_EQ(receiver.accept(third, 300 * kMs), DecodeError::kNone);
  EXPECT_EQ(receiver.accept(second, 310 * kMs), DecodeError::kStaleSequence);  // late
  EXPECT_EQ(receiver.sequence_counters().missed, 1U);
  const MotorCommand active = receiver.active_command(350 * kMs);
  EXPECT_EQ(active.mode, MotorMode::kDrive);
  EXPECT_DOUBLE_EQ(active.v_mps, 0.3);
  EXPECT_EQ(active.sequence, 3);

  can_frame bad = third;
  bad.data[4] = 5;
  EXPECT_EQ(receiver.accept(bad, 320 * kMs), DecodeError::kUnknownStatus);
  bad = third;
  bad.can_dlc = 8;
  EXPECT_EQ(receiver.accept(bad, 320 * kMs), DecodeError::kWrongLength);
  EXPECT_EQ(receiver.accept(encode_heartbeat({kRobotControllerNode, NodeState::kOperational, 0, 0}),
                            320 * kMs),
            DecodeError::kUnknownId);
  bad = third;
  bad.can_id |= CAN_EFF_FLAG;
  EXPECT_EQ(receiver.accept(bad, 320 * kMs), DecodeError::kNotClassicDataFrame);
  EXPECT_EQ(receiver.not_ours(), 2U);
  EXPECT_EQ(receiver.counters().accepted(), 2U);
  EXPECT_EQ(receiver.counters().rejected(DecodeError::kRepeatedSequence), 1U);
  EXPECT_EQ(receiver.counters().rejected(DecodeError::kStaleSequence), 1U);
  EXPECT_EQ(receiver.counters().rejected(DecodeError::kUnknownStatus), 1U);
  EXPECT_EQ(receiver.counters().rejected(DecodeError::kWrongLength), 1U);
  EXPECT_EQ(receiver.counters().rejected_total(), 4U);
  // The rejected frames did not refresh the command's age.
  EXPECT_TRUE(receiver.fresh(400 * kMs));
  EXPECT_FALSE(receiver.fresh(400 * kMs + 1));
}

TEST(MotorCommandReceiver, StopsWhenCommandsStopComing) {
  MotorDriver driver(test_limits());
  MotorCommandReceiver receiver(100 * kMs);
  driver.command(0.0, 0.0, 0);
  ASSERT_EQ(receiver.accept(driver.command(1.0, 1.0, 500 * kMs), 500 * kMs), DecodeError::kNone);
  EXPECT_DOUBLE_EQ(receiver.active_command(600 * kMs).v_mps, 0.5);
  const MotorCommand timed_out = receiver.active_command(600 * kMs + 1);
  EXPECT_EQ(timed_out.mode, MotorMode::kSafeStop);
  EXPECT_EQ(timed_out.v_mps, 0.0);
  EXPECT_EQ(timed_out.omega_radps, 0.0);
  // An explicit safe stop is applied as such.
  ASSERT_EQ(receiver.accept(driver.safe_stop(700 * kMs), 700 * kMs), DecodeError::kNone);
  EXPECT_EQ(receiver.active_command(710 * kMs).mode, MotorMode::kSafeStop);
}

TEST(MotorCommandReceiver, ResyncsAfterTheControllerRestarts) {
  MotorCommandReceiver receiver(100 * kMs);
  MotorDriver before_reboot(test_limits());
  for (int i = 0; i <= 100; ++i)
    before_reboot.command(0.0, 0.0, i * kMs);
  ASSERT_EQ(receiver.accept(before_reboot.command(0.0, 0.0, 101 * kMs), 101 * kMs),
            DecodeError::kNone);            // sequence 101
  MotorDriver after_reboot(test_limits());  // counts from 0 again
  for (std::uint32_t i = 0; i < kResyncAfterRejections; ++i)
    EXPECT_EQ(receiver.accept(after_reboot.command(0.0, 0.0, 200 * kMs), 200 * kMs),
              DecodeError::kStaleSequence);
  EXPECT_EQ(receiver.accept(after_reboot.command(0.0, 0.0, 210 * kMs), 210 * kMs),
            DecodeError::kNone);
  EXPECT_EQ(receiver.sequence_counters().resyncs, 1U);
}

TEST(MotorDriver, AllocatesNothingInSteadyState) {
  MotorDriver driver(test_limits());
  MotorCommandReceiver receiver(100 * kMs);
  double speed_sum = 0.0;
  const long before = swarm::testing::heap_operations();
  for (int step = 0; step < 5000; ++step) {
    const std::int64_t now_ns = std::int64_t{step} * 20 * kMs;
    const double target = step % 200 < 100 ? 0.8 : -0.8;
    const can_frame frame = step % 1000 == 999 ? driver.safe_stop(now_ns)
                                               : driver.command(target, 0.5 * target, now_ns);
    receiver.accept(frame, now_ns);
    speed_sum += std::abs(receiver.active_command(now_ns).v_mps);
  }
  EXPECT_EQ(swarm::testing::heap_operations() - before, 0);
  EXPECT_GT(speed_sum, 0.0);
  EXPECT_EQ(receiver.counters().accepted(), 5000U);
  EXPECT_EQ(driver.counters().safe_stops, 5U);
}

}  // namespace
}  // namespace swarm::drivers
