#include "swarm/transport/rule_validation.hpp"

#include <cmath>

#include "swarm/core/ternary.hpp"

namespace swarm::transport {

std::string_view describe(RuleRejection rejection) noexcept {
  switch (rejection) {
    case RuleRejection::kAccepted:
      return "accepted";
    case RuleRejection::kOwnRobotId:
      return "sender claims the receiver's robot id";
    case RuleRejection::kConditionLength:
      return "condition length differs from the receiver's";
    case RuleRejection::kConditionNotCanonical:
      return "condition bits set outside its length or care mask";
    case RuleRejection::kActionOutOfRange:
      return "action out of range";
    case RuleRejection::kNonFinite:
      return "NaN or infinite number";
    case RuleRejection::kPredictionOutOfRange:
      return "prediction out of range";
    case RuleRejection::kNegativeError:
      return "prediction error out of range";
    case RuleRejection::kFitnessOutOfRange:
      return "fitness outside [0, 1]";
    case RuleRejection::kNumerosity:
      return "numerosity below 1";
    case RuleRejection::kNegativeExperience:
      return "negative experience";
    case RuleRejection::kPolicyParameterCount:
      return "too many policy parameters";
    case RuleRejection::kOriginOutOfRange:
      return "origin robot id outside 1..256";
    case RuleRejection::kNotSendersIdentity:
      return "origin is not the sender's authenticated robot";
  }
  return "unknown rejection";
}

RuleRejection validate_rule(const msg::SharedRule& rule, const RuleLimits& limits) noexcept {
  if (rule.origin_robot() == limits.own_robot)
    return RuleRejection::kOwnRobotId;
  if (rule.origin_robot() == 0 || rule.origin_robot() > kMaxRobotId)
    return RuleRejection::kOriginOutOfRange;
  const std::uint16_t length = rule.condition_length();
  if (length != limits.condition_length || length == 0 || length > 64U * msg::kMaxConditionWords) {
    return RuleRejection::kConditionLength;
  }
  // The core's own invariant: no value bit outside care, nothing past the length.
  core::TernaryCondition<msg::kMaxConditionWords> condition;
  condition.value = rule.condition_value();
  condition.care = rule.condition_care();
  if (!condition.is_canonical(length))
    return RuleRejection::kConditionNotCanonical;
  if (rule.action() >= limits.actions)
    return RuleRejection::kActionOutOfRange;
  const double numbers[] = {rule.prediction(), rule.prediction_error(), rule.fitness()};
  for (double x : numbers) {
    if (!std::isfinite(x))
      return RuleRejection::kNonFinite;
  }
  if (std::fabs(rule.prediction()) > limits.max_prediction) {
    return RuleRejection::kPredictionOutOfRange;
  }
  if (rule.prediction_error() < 0.0 || rule.prediction_error() > limits.max_prediction) {
    return RuleRejection::kNegativeError;
  }
  if (rule.fitness() < 0.0 || rule.fitness() > 1.0)
    return RuleRejection::kFitnessOutOfRange;
  if (rule.numerosity() < 1)
    return RuleRejection::kNumerosity;
  if (rule.experience() < 0)
    return RuleRejection::kNegativeExperience;
  if (rule.policy_parameter_count() > msg::kMaxPolicyParameters) {
    return RuleRejection::kPolicyParameterCount;
  }
  for (std::size_t i = 0; i < rule.policy_parameter_count(); ++i) {
    if (!std::isfinite(rule.policy_parameters()[i]))
      return RuleRejection::kNonFinite;
  }
  return RuleRejection::kAccepted;
}

}  // namespace swarm::transport
