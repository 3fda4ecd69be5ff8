// The interface every learner of the core offers to an environment loop
// (benchmarks, the robot controller): XCS-GD (xcs.hpp) and the paper's
// strength-based LCS (strength_lcs.hpp) both satisfy it, so a loop written
// against it runs either.
#pragma once

#include <concepts>
#include <cstddef>
#include <cstdint>

#include "swarm/core/xcs_parameters.hpp"

namespace swarm::core {

template <class L>
concept ClassifierSystem = requires(L& learner, const L& const_learner,
                                    const typename L::Input& input, double reward, bool last_step) {
  typename L::Input;
  // Forms [M] for the input and returns the chosen action.
  { learner.decide(input, XcsMode::kExplore) } -> std::same_as<int>;
  // Single-step reward of the last decision.
  learner.reward(reward);
  // Multistep reward; last_step ends the trial.
  learner.reinforce(reward, last_step);
  // Ends a trial without a final reward (step limit).
  learner.end_trial();
  { const_learner.counters().macro_classifiers } -> std::convertible_to<std::size_t>;
  { const_learner.counters().micro_classifiers } -> std::convertible_to<std::size_t>;
  { const_learner.counters().coverings } -> std::convertible_to<std::uint64_t>;
  { const_learner.counters().ga_runs } -> std::convertible_to<std::uint64_t>;
  { const_learner.counters().steps } -> std::convertible_to<std::uint64_t>;
};

}  // namespace swarm::core
