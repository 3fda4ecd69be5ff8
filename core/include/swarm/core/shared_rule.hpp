// A shared classifier as it travels between robots (the paper's public rule
// set, section 3.3): a plain, fixed-size record that transport converts to
// and from the swarm/rules DDS sample and that any learner's classifier
// record converts to and from. Capacities are the wire's, so one record type
// serves every population size and condition length up to them.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "swarm/core/xcs.hpp"

namespace swarm::core {

inline constexpr std::size_t kSharedRuleConditionWords = 4;    // conditions up to 256 bits
inline constexpr std::size_t kSharedRulePolicyParameters = 8;  // real-valued policy vector

struct SharedRule {
  std::uint16_t origin_robot = 0;
  std::uint64_t sequence_number = 0;  // per origin, +1 per published rule
  std::uint16_t condition_length = 0;
  std::array<std::uint64_t, kSharedRuleConditionWords> condition_value{};
  std::array<std::uint64_t, kSharedRuleConditionWords> condition_care{};
  std::uint16_t action = 0;
  double prediction = 0.0;
  double prediction_error = 0.0;
  double fitness = 0.0;
  std::int64_t numerosity = 0;  // signed on the wire so that a bad sender is visible
  std::int64_t experience = 0;
  std::uint8_t policy_parameter_count = 0;
  std::array<double, kSharedRulePolicyParameters> policy_parameters{};

  friend bool operator==(const SharedRule&, const SharedRule&) = default;
};

// The wire record of a learner's classifier (Words <= 4, PolicySize <= 8).
template <std::size_t Words, int PolicySize>
SharedRule to_shared_rule(const ClassifierRecord<TernaryCondition<Words>, PolicySize>& record,
                          std::uint16_t origin_robot, std::uint64_t sequence_number,
                          std::uint16_t condition_length) noexcept {
  static_assert(Words <= kSharedRuleConditionWords, "condition wider than the wire's");
  static_assert(
      PolicySize >= 0 && static_cast<std::size_t>(PolicySize) <= kSharedRulePolicyParameters,
      "policy longer than the wire's");
  SharedRule rule;
  rule.origin_robot = origin_robot;
  rule.sequence_number = sequence_number;
  rule.condition_length = condition_length;
  for (std::size_t w = 0; w < Words; ++w) {
    rule.condition_value[w] = record.condition.value[w];
    rule.condition_care[w] = record.condition.care[w];
  }
  rule.action = static_cast<std::uint16_t>(record.action);
  rule.prediction = record.prediction;
  rule.prediction_error = record.error;
  rule.fitness = record.fitness;
  rule.numerosity = record.numerosity;
  rule.experience = record.experience;
  rule.policy_parameter_count = static_cast<std::uint8_t>(PolicySize);
  for (int i = 0; i < PolicySize; ++i)
    rule.policy_parameters[static_cast<std::size_t>(i)] = record.policy(i);
  return rule;
}

// The learner's record of a received rule, or false when it does not fit
// this learner: wider condition or longer policy than the learner's, or a
// length other than `condition_length`. The learner's insert_shared_rule
// then checks the values (canonical condition, action, finite, ranges).
template <std::size_t Words, int PolicySize>
bool from_shared_rule(const SharedRule& rule, std::uint16_t condition_length,
                      ClassifierRecord<TernaryCondition<Words>, PolicySize>& record) noexcept {
  if (rule.condition_length != condition_length || condition_length > Words * 64)
    return false;
  for (std::size_t w = Words; w < kSharedRuleConditionWords; ++w) {
    if (rule.condition_value[w] != 0 || rule.condition_care[w] != 0)
      return false;
  }
  if (rule.policy_parameter_count != static_cast<std::uint8_t>(PolicySize))
    return false;
  if (rule.numerosity < 1 || rule.experience < 0)
    return false;
  ClassifierRecord<TernaryCondition<Words>, PolicySize> made;
  for (std::size_t w = 0; w < Words; ++w) {
    made.condition.value[w] = rule.condition_value[w];
    made.condition.care[w] = rule.condition_care[w];
  }
  made.action = rule.action;
  made.prediction = rule.prediction;
  made.error = rule.prediction_error;
  made.fitness = rule.fitness;
  made.numerosity = static_cast<std::uint32_t>(std::min<std::int64_t>(rule.numerosity, UINT32_MAX));
  made.experience = static_cast<std::uint32_t>(std::min<std::int64_t>(rule.experience, UINT32_MAX));
  for (int i = 0; i < PolicySize; ++i)
    made.policy(i) = rule.policy_parameters[static_cast<std::size_t>(i)];
  record = made;
  return true;
}

}  // namespace swarm::core
