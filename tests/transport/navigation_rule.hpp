// A valid rule of the navigation encoding (22 condition bits, 7 actions)
// for the transport tests: every field set, two policy parameters.
#pragma once

#include <cstdint>

#include "swarm/core/shared_rule.hpp"

namespace swarm::testing {

inline core::SharedRule navigation_rule(std::uint16_t action, double prediction) {
  core::SharedRule rule;
  rule.condition_length = 22;
  rule.condition_care[0] = 0b1011;
  rule.condition_value[0] = 0b1001;
  rule.action = action;
  rule.prediction = prediction;
  rule.prediction_error = 1.5;
  rule.fitness = 0.5;
  rule.numerosity = 3;
  rule.experience = 40;
  rule.policy_parameter_count = 2;
  rule.policy_parameters = {0.25, -0.5};
  return rule;
}

}  // namespace swarm::testing
