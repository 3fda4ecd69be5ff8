// The paper's "traditional reinforcement learning" baseline: tabular
// one-step Q-learning (Watkins) over the same binary situation as the
// classifier systems, with the same driving interface (decide, reward,
// reinforce, end_trial, counters, action mask, explore probability).
//
// The table is a fixed-capacity open-addressing hash of the situations met
// so far (the 22-bit navigation input has 4 M situations, a robot meets a
// few thousand); a situation met when the table is full is not stored: the
// learner acts on it at random among the allowed actions and counts it in
// counters().table_full. Fixed memory, allocation-free after construction.
//
//   Q(s, a) <- Q(s, a) + alpha * (r + gamma * max_a' Q(s', a') - Q(s, a))
//
// with the max over the actions the mask allows in s' (as XCS's prediction
// array), and target r alone at the end of a trial.
#pragma once

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include "swarm/core/action_mask.hpp"
#include "swarm/core/random.hpp"
#include "swarm/core/ternary.hpp"
#include "swarm/core/xcs_parameters.hpp"

namespace swarm::core {

struct TabularQParameters {
  std::size_t condition_length = 22;  // input bits that name a situation (at most 64)
  std::size_t number_of_actions = 7;
  double alpha = 0.2;        // learning rate
  double gamma = 0.71;       // discount, as the navigator's XCS
  double initial_q = 500.0;  // value of an action never tried (as XCS's p_initial)
  double p_explr = 0.3;      // epsilon-greedy explore probability
  std::uint64_t seed = 1;

  std::optional<std::string> validate() const {
    if (condition_length == 0 || condition_length > 64)
      return std::string("condition_length must be in [1, 64]");
    if (number_of_actions < 2 || number_of_actions > kMaxXcsActions)
      return "number_of_actions must be in [2, " + std::to_string(kMaxXcsActions) + "]";
    if (!(alpha > 0.0 && alpha <= 1.0))
      return std::string("alpha must be in (0, 1]");
    if (!(gamma >= 0.0 && gamma < 1.0))
      return std::string("gamma must be in [0, 1)");
    if (!(initial_q > -1e12 && initial_q < 1e12))
      return std::string("initial_q must be finite");
    if (!(p_explr >= 0.0 && p_explr <= 1.0))
      return std::string("p_explr must be in [0, 1]");
    return std::nullopt;
  }
};

struct TabularQCounters {
  std::size_t macro_classifiers = 0;  // situations stored (the table's "rules")
  std::size_t micro_classifiers = 0;  // the same
  std::uint64_t coverings = 0;        // situations added
  std::uint64_t ga_runs = 0;          // always 0
  std::uint64_t table_full = 0;       // decisions in a situation the full table could not store
  std::uint64_t steps = 0;
};

// Capacity: the number of situations the table holds, a power of two; the
// table stops adding at 7/8 of it so that probing stays short.
template <std::size_t Capacity = 16384, std::size_t MaxActions = 8>
class TabularQLearner {
  static_assert(std::has_single_bit(Capacity), "Capacity must be a power of two");

 public:
  using Input = BitString<1>;
  using Parameters = TabularQParameters;
  static constexpr std::size_t kCapacity = Capacity;

  static std::optional<std::string> validate(const TabularQParameters& p) {
    if (auto problem = p.validate())
      return problem;
    if (p.number_of_actions > MaxActions)
      return "number_of_actions must be at most " + std::to_string(MaxActions);
    return std::nullopt;
  }

  // Precondition: validate(parameters) is nullopt.
  explicit TabularQLearner(const TabularQParameters& parameters) noexcept
      : params_(parameters), rng_(parameters.seed) {
    key_mask_ = params_.condition_length == 64 ? ~std::uint64_t{0}
                                               : (std::uint64_t{1} << params_.condition_length) - 1;
  }

  const TabularQParameters& parameters() const noexcept { return params_; }

  // Looks up (or stores) the situation, completes the previous step's update
  // with max Q of this one, and picks an action: the best allowed one, or in
  // explore mode with probability p_explr a random allowed one.
  int decide(const Input& input, XcsMode mode) noexcept {
    ++counters_.steps;
    const std::uint64_t key = input.words[0] & key_mask_;
    const std::uint32_t slot = find_or_add(key, mode == XcsMode::kExplore);
    const std::uint64_t allowed = allowed_in_range();
    if (previous_ != kNone) {
      const double next = slot != kNone ? max_q(slot, allowed) : params_.initial_q;
      update(previous_, previous_action_, previous_reward_ + params_.gamma * next);
      previous_ = kNone;
    }
    std::uint32_t action = 0;
    if (slot == kNone) {
      if (mode == XcsMode::kExplore)
        ++counters_.table_full;
      action = random_allowed(allowed);
    } else if (mode == XcsMode::kExplore && rng_.chance(params_.p_explr)) {
      action = random_allowed(allowed);
    } else {
      action = best_allowed(slot, allowed);
    }
    acting_ = mode == XcsMode::kExplore ? slot : kNone;
    acting_action_ = action;
    return static_cast<int>(action);
  }

  // Single-step reward of the last explore decision (target r).
  void reward(double r) noexcept {
    if (acting_ != kNone)
      update(acting_, acting_action_, r);
    acting_ = kNone;
  }

  // Multistep reward: the last decision's update waits for the next
  // situation's max Q unless the trial ended.
  void reinforce(double r, bool last_step_of_trial) noexcept {
    if (acting_ == kNone)
      return;
    if (last_step_of_trial) {
      update(acting_, acting_action_, r);
    } else {
      previous_ = acting_;
      previous_action_ = acting_action_;
      previous_reward_ = r;
    }
    acting_ = kNone;
  }

  void end_trial() noexcept {
    previous_ = kNone;
    acting_ = kNone;
  }

  // Action selection (and max Q) only among these actions; all when none of
  // the allowed ones exists.
  void set_action_mask(std::uint64_t allowed) noexcept { allowed_actions_ = allowed; }
  void set_explore_probability(double p) noexcept {
    params_.p_explr = p < 0.0 ? 0.0 : (p > 1.0 ? 1.0 : p);
  }

  TabularQCounters counters() const noexcept {
    TabularQCounters c = counters_;
    c.macro_classifiers = stored_;
    c.micro_classifiers = stored_;
    return c;
  }

  // Q of a situation (initial_q for one not stored).
  double q(const Input& input, std::size_t action) const noexcept {
    const std::uint32_t slot = find(input.words[0] & key_mask_);
    return slot == kNone ? params_.initial_q : q_[slot][action];
  }
  std::size_t stored() const noexcept { return stored_; }

 private:
  static constexpr std::uint32_t kNone = ~std::uint32_t{0};
  static constexpr std::size_t kMaxStored = Capacity - Capacity / 8;

  static std::size_t home_of(std::uint64_t key) noexcept {
    return static_cast<std::size_t>(splitmix64_mix(key) & (Capacity - 1));
  }

  std::uint32_t find(std::uint64_t key) const noexcept {
    for (std::size_t i = home_of(key), probes = 0; probes < Capacity;
         i = (i + 1) & (Capacity - 1), ++probes) {
      if (!used_[i])
        return kNone;
      if (key_[i] == key)
        return static_cast<std::uint32_t>(i);
    }
    return kNone;
  }

  std::uint32_t find_or_add(std::uint64_t key, bool add) noexcept {
    std::size_t i = home_of(key);
    for (std::size_t probes = 0; probes < Capacity; i = (i + 1) & (Capacity - 1), ++probes) {
      if (!used_[i])
        break;
      if (key_[i] == key)
        return static_cast<std::uint32_t>(i);
    }
    if (!add || stored_ >= kMaxStored)
      return kNone;
    used_[i] = true;
    key_[i] = key;
    q_[i].fill(params_.initial_q);
    ++stored_;
    ++counters_.coverings;
    return static_cast<std::uint32_t>(i);
  }

  std::uint64_t allowed_in_range() const noexcept {
    return usable_actions(allowed_actions_, params_.number_of_actions);
  }

  double max_q(std::uint32_t slot, std::uint64_t allowed) const noexcept {
    return q_[slot][best_allowed(slot, allowed)];
  }

  // The first best (ties: lowest action), as XCS's exploit.
  std::uint32_t best_allowed(std::uint32_t slot, std::uint64_t allowed) const noexcept {
    auto best = static_cast<std::uint32_t>(std::countr_zero(allowed));
    for (std::uint64_t m = allowed & (allowed - 1); m != 0; m &= m - 1) {
      const auto a = static_cast<std::uint32_t>(std::countr_zero(m));
      if (q_[slot][a] > q_[slot][best])
        best = a;
    }
    return best;
  }

  std::uint32_t random_allowed(std::uint64_t allowed) noexcept {
    return random_action_in(allowed, rng_);
  }

  void update(std::uint32_t slot, std::uint32_t action, double target) noexcept {
    double& value = q_[slot][action];
    value += params_.alpha * (target - value);
  }

  TabularQParameters params_;
  Random rng_;
  std::uint64_t key_mask_ = 0;
  std::array<std::uint64_t, Capacity> key_{};
  std::array<bool, Capacity> used_{};
  std::array<std::array<double, MaxActions>, Capacity> q_{};
  std::size_t stored_ = 0;
  std::uint64_t allowed_actions_ = ~std::uint64_t{0};
  std::uint32_t acting_ = kNone;
  std::uint32_t acting_action_ = 0;
  std::uint32_t previous_ = kNone;
  std::uint32_t previous_action_ = 0;
  double previous_reward_ = 0.0;
  TabularQCounters counters_;
};

}  // namespace swarm::core
