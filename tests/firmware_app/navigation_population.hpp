// Populations of the robot's navigation learner for persistence tests:
// grown by running seeded learner decisions on random situations.
#pragma once

#include <cstdint>
#include <memory>
#include <random>

#include "swarm/core/learning_navigator.hpp"

namespace swarm::firmware_app::test_support {

using NavigationLearner = core::XcsNavigator<4096>::Learner;

// The navigator's learner parameters (condition length, actions, N).
inline core::XcsParameters navigation_parameters(std::uint64_t seed) {
  core::NavigatorSettings settings =
      core::XcsNavigator<4096>::completed(core::default_navigator_settings());
  settings.xcs.seed = seed;
  return settings.xcs;
}

// A learner after `decisions` multistep explore decisions on random inputs
// with random rewards, trials of 10 steps: covering, the GA and deletion
// have all run once `decisions` is in the hundreds.
inline std::unique_ptr<NavigationLearner> grown_learner(std::uint64_t seed, int decisions) {
  auto learner = std::make_unique<NavigationLearner>(navigation_parameters(seed));
  std::mt19937_64 random(seed);
  const std::uint64_t input_mask = (std::uint64_t{1} << core::kNavigationConditionBits) - 1;
  for (int i = 0; i < decisions; ++i) {
    NavigationLearner::Input input;
    input.words[0] = random() & input_mask;
    learner->decide(input, core::XcsMode::kExplore);
    const bool last = i % 10 == 9;
    learner->reinforce(last ? 1000.0 * static_cast<double>(random() % 2) : 0.0, last);
  }
  return learner;
}

}  // namespace swarm::firmware_app::test_support
