// Validation of a received swarm/rules sample before it can reach the core:
// every field a hostile or broken sender could get wrong is checked, and the
// first problem found is named. Pure function; allocates nothing.
#pragma once

#include <cstdint>
#include <string_view>

#include "swarm/idl/swarm_messages.h"

namespace swarm::transport {

// Robot ids of a swarm: 1..kMaxRobotId (the leader table's size,
// core::SwarmFeasibility::kMaxRobots; firmware_app's robot.id). A sample
// from any other id is nobody's robot: rejected, and never a member.
inline constexpr std::uint16_t kMaxRobotId = 256;

struct RuleLimits {
  std::uint16_t condition_length = 16;  // the receiving population's length
  std::uint16_t actions = 8;            // actions are 0..actions-1
  std::uint16_t own_robot = 0;          // a sample claiming this origin is rejected
  double max_prediction = 1.0e6;        // |prediction| and error bound
};

enum class RuleRejection : std::uint8_t {
  kAccepted = 0,
  kOwnRobotId,
  kConditionLength,
  kConditionNotCanonical,  // value bits outside care, or bits past the length
  kActionOutOfRange,
  kNonFinite,
  kPredictionOutOfRange,
  kNegativeError,
  kFitnessOutOfRange,
  kNumerosity,
  kNegativeExperience,
  kPolicyParameterCount,
  kOriginOutOfRange,  // an origin id no robot of a swarm can have (0, or above kMaxRobotId)
  // With DDS Security: the origin is not the robot whose identity the
  // sender's writer carries (SwarmNode checks it; validate_rule cannot).
  kNotSendersIdentity,
};

inline constexpr std::size_t kRuleRejectionKinds = 14;

std::string_view describe(RuleRejection rejection) noexcept;

RuleRejection validate_rule(const msg::SharedRule& rule, const RuleLimits& limits) noexcept;

}  // namespace swarm::transport
