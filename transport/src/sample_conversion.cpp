#include "swarm/transport/sample_conversion.hpp"

#include <algorithm>
#include <climits>
#include <cmath>

namespace swarm::transport {

void to_message(const core::SharedRule& rule, msg::SharedRule& sample) noexcept {
  sample.origin_robot(rule.origin_robot);
  sample.sequence_number(rule.sequence_number);
  sample.condition_length(rule.condition_length);
  sample.condition_value(rule.condition_value);
  sample.condition_care(rule.condition_care);
  sample.action(rule.action);
  sample.prediction(rule.prediction);
  sample.prediction_error(rule.prediction_error);
  sample.fitness(rule.fitness);
  sample.numerosity(
      static_cast<std::int32_t>(std::clamp<std::int64_t>(rule.numerosity, INT32_MIN, INT32_MAX)));
  sample.experience(
      static_cast<std::int32_t>(std::clamp<std::int64_t>(rule.experience, INT32_MIN, INT32_MAX)));
  sample.policy_parameter_count(rule.policy_parameter_count);
  sample.policy_parameters(rule.policy_parameters);
}

void from_message(const msg::SharedRule& sample, core::SharedRule& rule) noexcept {
  rule.origin_robot = sample.origin_robot();
  rule.sequence_number = sample.sequence_number();
  rule.condition_length = sample.condition_length();
  rule.condition_value = sample.condition_value();
  rule.condition_care = sample.condition_care();
  rule.action = sample.action();
  rule.prediction = sample.prediction();
  rule.prediction_error = sample.prediction_error();
  rule.fitness = sample.fitness();
  rule.numerosity = sample.numerosity();
  rule.experience = sample.experience();
  rule.policy_parameter_count = sample.policy_parameter_count();
  rule.policy_parameters = sample.policy_parameters();
}

void to_message(const core::SwarmEstimate& estimate, msg::LeaderEstimate& sample) noexcept {
  sample.robot(estimate.robot);
  sample.sequence_number(estimate.sequence_number);
  sample.stamp_s(estimate.stamp);
  sample.position({estimate.motion.position.x(), estimate.motion.position.y()});
  sample.speed(estimate.motion.speed);
  sample.azimuth(estimate.motion.azimuth);
  sample.target({estimate.target.x(), estimate.target.y()});
  sample.time_to_target(estimate.time_to_target);
  sample.at_target(estimate.at_target);
  sample.leader_robot(estimate.leader_robot);
  sample.t_leader(estimate.t_leader);
  sample.p_system(estimate.p_system);
  sample.swarm_size(estimate.swarm_size);
}

void from_message(const msg::LeaderEstimate& sample, core::SwarmEstimate& estimate) noexcept {
  estimate.robot = sample.robot();
  estimate.sequence_number = sample.sequence_number();
  estimate.stamp = sample.stamp_s();
  estimate.motion.position = {sample.position()[0], sample.position()[1]};
  estimate.motion.speed = sample.speed();
  estimate.motion.azimuth = sample.azimuth();
  estimate.target = {sample.target()[0], sample.target()[1]};
  estimate.time_to_target = sample.time_to_target();
  estimate.at_target = sample.at_target();
  estimate.leader_robot = sample.leader_robot();
  estimate.t_leader = sample.t_leader();
  estimate.p_system = sample.p_system();
  estimate.swarm_size = sample.swarm_size();
}

void to_message(const RobotStateRecord& state, msg::RobotState& sample) noexcept {
  sample.robot(state.robot);
  sample.sequence_number(state.sequence_number);
  sample.stamp_s(state.stamp);
  sample.pose(state.pose);
  sample.speed(state.speed);
  sample.turn_rate(state.turn_rate);
  sample.status(static_cast<msg::RobotStatus>(state.status));
  sample.episode(state.episode);
  sample.learning_steps(state.learning_steps);
  sample.macro_classifiers(state.macro_classifiers);
  sample.micro_classifiers(state.micro_classifiers);
  sample.loop_steps(state.loop_steps);
  sample.loop_overruns(state.loop_overruns);
  sample.loop_wakeup_p99_us(state.loop_wakeup_p99_us);
}

void from_message(const msg::RobotState& sample, RobotStateRecord& state) noexcept {
  state.robot = sample.robot();
  state.sequence_number = sample.sequence_number();
  state.stamp = sample.stamp_s();
  state.pose = sample.pose();
  state.speed = sample.speed();
  state.turn_rate = sample.turn_rate();
  state.status = static_cast<RobotStatus>(sample.status());
  state.episode = sample.episode();
  state.learning_steps = sample.learning_steps();
  state.macro_classifiers = sample.macro_classifiers();
  state.micro_classifiers = sample.micro_classifiers();
  state.loop_steps = sample.loop_steps();
  state.loop_overruns = sample.loop_overruns();
  state.loop_wakeup_p99_us = sample.loop_wakeup_p99_us();
}

std::string_view describe(SampleRejection rejection) noexcept {
  switch (rejection) {
    case SampleRejection::kAccepted:
      return "accepted";
    case SampleRejection::kOwnRobotId:
      return "sender claims the receiver's robot id";
    case SampleRejection::kNonFinite:
      return "NaN or infinite number";
    case SampleRejection::kOutOfRange:
      return "value out of range";
    case SampleRejection::kUnknownStatus:
      return "unknown status code";
    case SampleRejection::kRobotIdOutOfRange:
      return "robot id outside 1..256";
    case SampleRejection::kNotSendersIdentity:
      return "robot id is not the sender's authenticated robot";
  }
  return "unknown rejection";
}

SampleRejection validate_estimate(const msg::LeaderEstimate& sample,
                                  std::uint16_t own_robot) noexcept {
  if (sample.robot() == own_robot)
    return SampleRejection::kOwnRobotId;
  // The leader: 0 (nobody to lead) or a robot; the swarm: at most every id.
  if (sample.robot() == 0 || sample.robot() > kMaxRobotId || sample.leader_robot() > kMaxRobotId ||
      sample.swarm_size() > kMaxRobotId)
    return SampleRejection::kRobotIdOutOfRange;
  const double finite[] = {sample.stamp_s(),   sample.position()[0], sample.position()[1],
                           sample.speed(),     sample.azimuth(),     sample.target()[0],
                           sample.target()[1], sample.p_system()};
  for (const double x : finite) {
    if (!std::isfinite(x))
      return SampleRejection::kNonFinite;
  }
  // Times may be +infinity ("never arrives"), never NaN or negative.
  if (std::isnan(sample.time_to_target()) || std::isnan(sample.t_leader()))
    return SampleRejection::kNonFinite;
  if (sample.speed() < 0.0 || sample.time_to_target() < 0.0 || sample.t_leader() < 0.0 ||
      sample.p_system() < 0.0 || sample.p_system() > 1.0) {
    return SampleRejection::kOutOfRange;
  }
  return SampleRejection::kAccepted;
}

SampleRejection validate_state(const msg::RobotState& sample, std::uint16_t own_robot) noexcept {
  if (sample.robot() == own_robot)
    return SampleRejection::kOwnRobotId;
  if (sample.robot() == 0 || sample.robot() > kMaxRobotId)
    return SampleRejection::kRobotIdOutOfRange;
  const double finite[] = {sample.stamp_s(),           sample.pose()[0], sample.pose()[1],
                           sample.pose()[2],           sample.speed(),   sample.turn_rate(),
                           sample.loop_wakeup_p99_us()};
  for (const double x : finite) {
    if (!std::isfinite(x))
      return SampleRejection::kNonFinite;
  }
  if (static_cast<std::uint32_t>(sample.status()) > static_cast<std::uint32_t>(msg::FAULT))
    return SampleRejection::kUnknownStatus;
  if (sample.loop_wakeup_p99_us() < 0.0 || sample.micro_classifiers() < sample.macro_classifiers())
    return SampleRejection::kOutOfRange;
  return SampleRejection::kAccepted;
}

}  // namespace swarm::transport
