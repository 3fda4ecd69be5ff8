#include "swarm/transport/rule_validation.hpp"

#include <gtest/gtest.h>

#include <limits>

namespace swarm::transport {
namespace {

RuleLimits limits() {
  RuleLimits l;
  l.condition_length = 70;
  l.actions = 4;
  l.own_robot = 1;
  return l;
}

msg::SharedRule good_rule() {
  msg::SharedRule rule;
  rule.origin_robot(2);
  rule.condition_length(70);
  rule.condition_care({0x0f, 0x3f, 0, 0});  // second word: 6 bits, positions 64..69
  rule.condition_value({0x05, 0x21, 0, 0});
  rule.action(3);
  rule.prediction(500.0);
  rule.prediction_error(10.0);
  rule.fitness(0.5);
  rule.numerosity(1);
  rule.experience(0);
  rule.policy_parameter_count(2);
  rule.policy_parameters({1.0, 2.0, 0, 0, 0, 0, 0, 0});
  return rule;
}

TEST(RuleValidation, AcceptsAWellFormedRule) {
  EXPECT_EQ(validate_rule(good_rule(), limits()), RuleRejection::kAccepted);
}

TEST(RuleValidation, RejectsEveryKindOfBadField) {
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  constexpr double inf = std::numeric_limits<double>::infinity();
  struct Case {
    void (*spoil)(msg::SharedRule&);
    RuleRejection expected;
  };
  const Case cases[] = {
      {[](msg::SharedRule& r) { r.origin_robot(1); }, RuleRejection::kOwnRobotId},
      {[](msg::SharedRule& r) { r.condition_length(16); }, RuleRejection::kConditionLength},
      {[](msg::SharedRule& r) { r.condition_length(0); }, RuleRejection::kConditionLength},
      {[](msg::SharedRule& r) { r.condition_value()[0] |= 0x10; },
       RuleRejection::kConditionNotCanonical},
      {[](msg::SharedRule& r) { r.condition_care()[1] |= 0x40; },  // position 70
       RuleRejection::kConditionNotCanonical},
      {[](msg::SharedRule& r) { r.condition_care()[3] = 1; },
       RuleRejection::kConditionNotCanonical},
      {[](msg::SharedRule& r) { r.action(4); }, RuleRejection::kActionOutOfRange},
      {[](msg::SharedRule& r) { r.prediction(nan); }, RuleRejection::kNonFinite},
      {[](msg::SharedRule& r) { r.prediction_error(inf); }, RuleRejection::kNonFinite},
      {[](msg::SharedRule& r) { r.fitness(-inf); }, RuleRejection::kNonFinite},
      {[](msg::SharedRule& r) { r.prediction(-2.0e6); }, RuleRejection::kPredictionOutOfRange},
      {[](msg::SharedRule& r) { r.prediction_error(-1.0); }, RuleRejection::kNegativeError},
      {[](msg::SharedRule& r) { r.fitness(1.5); }, RuleRejection::kFitnessOutOfRange},
      {[](msg::SharedRule& r) { r.numerosity(0); }, RuleRejection::kNumerosity},
      {[](msg::SharedRule& r) { r.numerosity(-3); }, RuleRejection::kNumerosity},
      {[](msg::SharedRule& r) { r.experience(-1); }, RuleRejection::kNegativeExperience},
      {[](msg::SharedRule& r) { r.policy_parameter_count(9); },
       RuleRejection::kPolicyParameterCount},
      {[](msg::SharedRule& r) { r.policy_parameters()[1] = nan; }, RuleRejection::kNonFinite},
      {[](msg::SharedRule& r) { r.origin_robot(0); }, RuleRejection::kOriginOutOfRange},
      {[](msg::SharedRule& r) { r.origin_robot(257); }, RuleRejection::kOriginOutOfRange},
      {[](msg::SharedRule& r) { r.origin_robot(65535); }, RuleRejection::kOriginOutOfRange},
  };
  for (const Case& c : cases) {
    msg::SharedRule rule = good_rule();
    c.spoil(rule);
    EXPECT_EQ(validate_rule(rule, limits()), c.expected) << describe(c.expected);
  }
}

TEST(RuleValidation, IgnoresPolicyParametersBeyondTheCount) {
  msg::SharedRule rule = good_rule();
  rule.policy_parameters()[5] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(validate_rule(rule, limits()), RuleRejection::kAccepted);
}

TEST(RuleValidation, EveryRejectionHasADescription) {
  for (std::size_t k = 0; k < kRuleRejectionKinds; ++k) {
    EXPECT_NE(describe(static_cast<RuleRejection>(k)), "unknown rejection") << k;
  }
}

}  // namespace
}  // namespace swarm::transport
