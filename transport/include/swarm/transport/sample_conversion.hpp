// Conversions between the swarm's DDS samples (idl/) and the plain records
// the control loop uses (core::SharedRule, core::SwarmEstimate,
// RobotStateRecord), and validation of the samples transport did not write
// itself. Runs on the communication thread; pure functions.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "swarm/core/leader_estimate.hpp"
#include "swarm/core/shared_rule.hpp"
#include "swarm/idl/swarm_messages.h"
#include "swarm/transport/rule_validation.hpp"

namespace swarm::transport {

enum class RobotStatus : std::uint8_t { kIdle, kDriving, kAtGoal, kSafeStop, kFault };

// swarm/state as the control loop fills it (the sender's id is the node's).
struct RobotStateRecord {
  std::uint16_t robot = 0;
  std::uint64_t sequence_number = 0;
  double stamp = 0.0;            // s, monotonic
  std::array<double, 3> pose{};  // x m, y m, theta rad
  double speed = 0.0;            // m/s
  double turn_rate = 0.0;        // rad/s
  RobotStatus status = RobotStatus::kIdle;
  std::uint32_t episode = 0;
  std::uint64_t learning_steps = 0;
  std::uint32_t macro_classifiers = 0;
  std::uint32_t micro_classifiers = 0;
  std::uint64_t loop_steps = 0;
  std::uint64_t loop_overruns = 0;
  double loop_wakeup_p99_us = 0.0;
};

void to_message(const core::SharedRule& rule, msg::SharedRule& sample) noexcept;
void from_message(const msg::SharedRule& sample, core::SharedRule& rule) noexcept;
void to_message(const core::SwarmEstimate& estimate, msg::LeaderEstimate& sample) noexcept;
void from_message(const msg::LeaderEstimate& sample, core::SwarmEstimate& estimate) noexcept;
void to_message(const RobotStateRecord& state, msg::RobotState& sample) noexcept;
void from_message(const msg::RobotState& sample, RobotStateRecord& state) noexcept;

// Why a swarm/leader or swarm/state sample was rejected.
enum class SampleRejection : std::uint8_t {
  kAccepted = 0,
  kOwnRobotId,         // another writer claims the receiver's robot id
  kNonFinite,          // NaN anywhere, or infinity where a value must be finite
  kOutOfRange,         // negative speed or time, P_system outside [0, 1], ...
  kUnknownStatus,      // a status code the receiver does not know
  kRobotIdOutOfRange,  // a robot, leader or swarm size no swarm can have (ids 1..kMaxRobotId)
  // With DDS Security: the sample's robot is not the one whose identity the
  // sender's writer carries (SwarmNode checks it; the validators cannot).
  kNotSendersIdentity,
};
inline constexpr std::size_t kSampleRejectionKinds = 7;

std::string_view describe(SampleRejection rejection) noexcept;

SampleRejection validate_estimate(const msg::LeaderEstimate& sample,
                                  std::uint16_t own_robot) noexcept;
SampleRejection validate_state(const msg::RobotState& sample, std::uint16_t own_robot) noexcept;

}  // namespace swarm::transport
