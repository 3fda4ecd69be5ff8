// validate_estimate and validate_state: every kind of bad swarm/leader and
// swarm/state sample is rejected with its reason (the DDS path is in
// swarm_node_test).
#include <gtest/gtest.h>

#include <limits>

#include "swarm/transport/sample_conversion.hpp"

namespace swarm::transport {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

msg::LeaderEstimate good_estimate() {
  msg::LeaderEstimate sample;
  sample.robot(4);
  sample.speed(0.3);
  sample.time_to_target(12.0);
  sample.t_leader(10.0);
  sample.p_system(0.75);
  return sample;
}

msg::RobotState good_state() {
  msg::RobotState sample;
  sample.robot(4);
  sample.status(msg::DRIVING);
  sample.macro_classifiers(10);
  sample.micro_classifiers(30);
  return sample;
}

TEST(SampleValidation, EstimatesOfEveryKind) {
  EXPECT_EQ(validate_estimate(good_estimate(), 1), SampleRejection::kAccepted);
  auto sample = good_estimate();
  sample.time_to_target(kInf);  // never arrives: allowed
  EXPECT_EQ(validate_estimate(sample, 1), SampleRejection::kAccepted);
  EXPECT_EQ(validate_estimate(good_estimate(), 4), SampleRejection::kOwnRobotId);
  sample = good_estimate();
  sample.position({kNaN, 0.0});
  EXPECT_EQ(validate_estimate(sample, 1), SampleRejection::kNonFinite);
  sample = good_estimate();
  sample.speed(kInf);
  EXPECT_EQ(validate_estimate(sample, 1), SampleRejection::kNonFinite);
  sample = good_estimate();
  sample.time_to_target(kNaN);
  EXPECT_EQ(validate_estimate(sample, 1), SampleRejection::kNonFinite);
  sample = good_estimate();
  sample.speed(-0.1);
  EXPECT_EQ(validate_estimate(sample, 1), SampleRejection::kOutOfRange);
  sample = good_estimate();
  sample.t_leader(-1.0);
  EXPECT_EQ(validate_estimate(sample, 1), SampleRejection::kOutOfRange);
  sample = good_estimate();
  sample.p_system(1.01);
  EXPECT_EQ(validate_estimate(sample, 1), SampleRejection::kOutOfRange);
}

TEST(SampleValidation, StatesOfEveryKind) {
  EXPECT_EQ(validate_state(good_state(), 1), SampleRejection::kAccepted);
  EXPECT_EQ(validate_state(good_state(), 4), SampleRejection::kOwnRobotId);
  auto sample = good_state();
  sample.pose({0.0, 0.0, kInf});
  EXPECT_EQ(validate_state(sample, 1), SampleRejection::kNonFinite);
  sample = good_state();
  sample.status(static_cast<msg::RobotStatus>(7));
  EXPECT_EQ(validate_state(sample, 1), SampleRejection::kUnknownStatus);
  sample = good_state();
  sample.micro_classifiers(5);  // fewer micro- than macroclassifiers
  EXPECT_EQ(validate_state(sample, 1), SampleRejection::kOutOfRange);
  sample = good_state();
  sample.loop_wakeup_p99_us(-1.0);
  EXPECT_EQ(validate_state(sample, 1), SampleRejection::kOutOfRange);
}

TEST(SampleValidation, IdsNoSwarmRobotCanHaveAreRejected) {
  for (const std::uint16_t id : {std::uint16_t{0}, std::uint16_t{257}, std::uint16_t{65535}}) {
    msg::LeaderEstimate estimate = good_estimate();
    estimate.robot(id);
    EXPECT_EQ(validate_estimate(estimate, 1), SampleRejection::kRobotIdOutOfRange) << id;
    msg::RobotState state = good_state();
    state.robot(id);
    EXPECT_EQ(validate_state(state, 1), SampleRejection::kRobotIdOutOfRange) << id;
  }
  msg::LeaderEstimate estimate = good_estimate();
  estimate.leader_robot(0);  // nobody to lead
  EXPECT_EQ(validate_estimate(estimate, 1), SampleRejection::kAccepted);
  estimate.leader_robot(257);
  EXPECT_EQ(validate_estimate(estimate, 1), SampleRejection::kRobotIdOutOfRange);
  estimate = good_estimate();
  estimate.swarm_size(300);
  EXPECT_EQ(validate_estimate(estimate, 1), SampleRejection::kRobotIdOutOfRange);
  msg::RobotState state = good_state();
  state.robot(256);
  EXPECT_EQ(validate_state(state, 1), SampleRejection::kAccepted);
}

TEST(SampleValidation, RejectionsHaveNames) {
  EXPECT_EQ(describe(SampleRejection::kUnknownStatus), "unknown status code");
  EXPECT_EQ(describe(SampleRejection::kOwnRobotId), "sender claims the receiver's robot id");
}

}  // namespace
}  // namespace swarm::transport
