// The paper's "traditional" learning classifier system, kept as a baseline
// for XCS-GD (Shao, Lin and Zhang 2013, section 2.1): strength-based rules,
// bids, life and bid taxes, a GA whose children replace the weakest rules,
// and covering that overwrites the weakest rule. Same driving interface as
// swarm::core::Xcs (decide, reward, reinforce, end_trial, counters), fixed
// capacity, allocation-free after construction.
#pragma once

#include <algorithm>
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

struct StrengthLcsParameters {
  std::size_t population_size = 400;  // fixed number of rules
  double initial_strength = 100.0;    // S(0), eq. (1)
  double bid_coefficient = 0.05;      // rho in eq. (1), 0 < rho <= 1
  double life_tax = 0.0;              // Tax_life of non-matching rules, eq. (3), in [0, 1]
  double p_hash = 0.33;               // '#' probability of the random initial rules
  std::size_t ga_period = 100;        // explore steps between two GA runs
  double chi = 0.8;                   // crossover probability
  double mu = 0.04;                   // mutation probability per position and for the action
  std::size_t condition_length = 16;  // L in eq. (2)
  std::size_t number_of_actions = 2;
  // Explore: a roulette over the bids (the paper), or epsilon-greedy (the
  // highest bid, a random rule of [M] with probability p_explr), which lets
  // a robot that learns while it drives mostly exploit what it knows.
  bool epsilon_greedy = false;
  double p_explr = 0.3;
  // Share of the winner's bid the bucket brigade passes to the previous
  // winner (1: the classical brigade). Below 1 the chain's strengths track
  // a discounted return, like XCS's gamma; with 1 and a positive reward per
  // step a long wandering trial pays more than a short one to the goal.
  double brigade_share = 1.0;
  std::uint64_t seed = 1;

  // nullopt when valid; otherwise a message naming the first bad field.
  std::optional<std::string> validate(std::size_t capacity, std::size_t condition_bits) const {
    if (population_size < 6 || population_size > capacity) {
      return "population_size must be in [6, " + std::to_string(capacity) + "]";
    }
    if (!(initial_strength > 0.0))
      return std::string("initial_strength must be > 0");
    if (!(bid_coefficient > 0.0 && bid_coefficient <= 1.0)) {
      return std::string("bid_coefficient must be in (0, 1]");
    }
    if (!(life_tax >= 0.0 && life_tax <= 1.0))
      return std::string("life_tax must be in [0, 1]");
    if (!(p_hash >= 0.0 && p_hash <= 1.0))
      return std::string("p_hash must be in [0, 1]");
    if (ga_period == 0)
      return std::string("ga_period must be >= 1");
    if (!(chi >= 0.0 && chi <= 1.0))
      return std::string("chi must be in [0, 1]");
    if (!(mu >= 0.0 && mu <= 1.0))
      return std::string("mu must be in [0, 1]");
    if (!(p_explr >= 0.0 && p_explr <= 1.0))
      return std::string("p_explr must be in [0, 1]");
    if (!(brigade_share >= 0.0 && brigade_share <= 1.0))
      return std::string("brigade_share must be in [0, 1]");
    if (condition_length == 0 || condition_length > condition_bits) {
      return "condition_length must be in [1, " + std::to_string(condition_bits) + "]";
    }
    if (number_of_actions < 2 || number_of_actions > kMaxXcsActions) {
      return "number_of_actions must be in [2, " + std::to_string(kMaxXcsActions) + "]";
    }
    return std::nullopt;
  }
};

struct StrengthLcsCounters {
  std::size_t macro_classifiers = 0;
  std::size_t micro_classifiers = 0;
  std::uint64_t coverings = 0;
  std::uint64_t ga_runs = 0;
  std::uint64_t subsumptions = 0;  // always 0: the traditional LCS has none
  std::uint64_t deletions = 0;     // rules overwritten by GA children or covering
  std::uint64_t steps = 0;
};

template <std::size_t Words, std::size_t Capacity>
class StrengthLcs {
 public:
  using Condition = TernaryCondition<Words>;
  using Input = BitString<Words>;
  using Parameters = StrengthLcsParameters;
  static constexpr std::size_t kCapacity = Capacity;

  static std::optional<std::string> validate(const StrengthLcsParameters& parameters) {
    return parameters.validate(Capacity, Words * 64);
  }

  // Precondition: validate(parameters) returns nullopt. The initial rule set
  // is random (paper, section 2.2): P# per position, a random action.
  explicit StrengthLcs(const StrengthLcsParameters& parameters) noexcept
      : params_(parameters), rng_(parameters.seed) {
    size_ = params_.population_size;
    for (std::size_t i = 0; i < size_; ++i) {
      Condition c;
      for (std::size_t bit = 0; bit < params_.condition_length; ++bit) {
        if (rng_.chance(params_.p_hash))
          continue;
        c.set(bit, rng_.chance(0.5) ? TernarySymbol::kOne : TernarySymbol::kZero);
      }
      condition_[i] = c;
      action_[i] = static_cast<std::uint32_t>(rng_.below(params_.number_of_actions));
      strength_[i] = params_.initial_strength;
    }
  }

  const StrengthLcsParameters& parameters() const noexcept { return params_; }

  // Forms [M] (covering when it is empty), computes bids, eq. (1)-(2), and
  // picks the winning rule: the highest bid when exploiting, a roulette over
  // bids when exploring. Explore steps pay the bid tax and the life tax,
  // eq. (3), and, in multistep use, pass the winner's bid to the previous
  // winner (bucket brigade).
  int decide(const Input& input, XcsMode mode) noexcept {
    ++counters_.steps;
    mode_ = mode;
    match_size_ = 0;
    // [M] holds the matching rules whose action the action mask allows.
    const std::uint64_t allowed = allowed_actions();
    for (std::uint32_t i = 0; i < size_; ++i) {
      if (((allowed >> action_[i]) & 1U) != 0 && condition_[i].matches(input))
        match_set_[match_size_++] = i;
    }
    if (match_size_ == 0 && mode == XcsMode::kExplore) {
      match_set_[match_size_++] = cover(input, allowed);
    } else if (match_size_ == 0) {
      winner_ = kNone;
      return static_cast<int>(random_action(allowed));
    }
    double total_bid = 0.0;
    double best_bid = -1.0;
    std::uint32_t best = match_set_[0];
    for (std::uint32_t k = 0; k < match_size_; ++k) {
      const std::uint32_t i = match_set_[k];
      const double b = bid(i);
      bids_[k] = b;
      total_bid += b;
      if (b > best_bid) {
        best_bid = b;
        best = i;
      }
    }
    if (mode == XcsMode::kExploit) {
      winner_ = best;
      return static_cast<int>(action_[best]);
    }
    if (!params_.epsilon_greedy)
      winner_ = roulette(total_bid);
    else if (rng_.chance(params_.p_explr))
      winner_ = match_set_[rng_.index(match_size_)];
    else
      winner_ = best;
    const double winning_bid = bid(winner_);
    // eq. (3): the winner pays its bid (Tax_bid = 1, Tax_life = 0); matching
    // rules that lose keep their strength; non-matching rules pay Tax_life.
    strength_[winner_] -= winning_bid;
    if (previous_winner_ != kNone)
      strength_[previous_winner_] += params_.brigade_share * winning_bid;
    if (params_.life_tax > 0.0) {
      std::uint32_t next_match = 0;
      for (std::uint32_t i = 0; i < size_; ++i) {
        if (next_match < match_size_ && match_set_[next_match] == i) {
          ++next_match;
          continue;
        }
        strength_[i] *= 1.0 - params_.life_tax;
      }
    }
    ++explore_steps_;
    if (explore_steps_ % params_.ga_period == 0)
      run_ga();
    return static_cast<int>(action_[winner_]);
  }

  // Single-step reward: R of eq. (3) goes to the winner of the last explore
  // decide(). No-op after exploit.
  void reward(double r) noexcept {
    if (mode_ != XcsMode::kExplore || winner_ == kNone)
      return;
    strength_[winner_] += r;
    winner_ = kNone;
  }

  // Multistep reward: R to the winner; unless the trial ended, the winner
  // waits to receive the next winner's bid.
  void reinforce(double r, bool last_step_of_trial) noexcept {
    if (mode_ != XcsMode::kExplore || winner_ == kNone)
      return;
    strength_[winner_] += r;
    previous_winner_ = last_step_of_trial ? kNone : winner_;
    winner_ = kNone;
  }

  void end_trial() noexcept {
    previous_winner_ = kNone;
    winner_ = kNone;
  }

  // Decisions use only the rules whose action this mask allows (all rules
  // when it allows none of the actions); covering picks an allowed action.
  void set_action_mask(std::uint64_t allowed) noexcept { allowed_actions_ = allowed; }
  // p_explr of the epsilon-greedy explore (no effect on the roulette).
  void set_explore_probability(double p) noexcept {
    params_.p_explr = p < 0.0 ? 0.0 : (p > 1.0 ? 1.0 : p);
  }

  StrengthLcsCounters counters() const noexcept {
    StrengthLcsCounters c = counters_;
    c.macro_classifiers = size_;
    c.micro_classifiers = size_;
    return c;
  }

  std::size_t size() const noexcept { return size_; }
  const Condition& condition(std::size_t i) const noexcept { return condition_[i]; }
  int action(std::size_t i) const noexcept { return static_cast<int>(action_[i]); }
  double strength(std::size_t i) const noexcept { return strength_[i]; }
  // eq. (1)-(2): B = rho * S * f with specificity f = l / L.
  double bid(std::size_t i) const noexcept {
    const double f = static_cast<double>(condition_[i].specificity()) /
                     static_cast<double>(params_.condition_length);
    return params_.bid_coefficient * std::max(strength_[i], 0.0) * f;
  }

 private:
  static constexpr std::uint32_t kNone = ~std::uint32_t{0};

  std::uint32_t roulette(double total_bid) noexcept {
    if (!(total_bid > 0.0))
      return match_set_[rng_.index(match_size_)];
    double pick = rng_.uniform01() * total_bid;
    for (std::uint32_t k = 0; k < match_size_; ++k) {
      pick -= bids_[k];
      if (pick < 0.0)
        return match_set_[k];
    }
    return match_set_[match_size_ - 1];
  }

  // The weakest rule other than the excluded ones (kNone excludes nothing).
  std::uint32_t weakest(const std::array<std::uint32_t, 4>& excluded) const noexcept {
    std::uint32_t weakest_index = kNone;
    for (std::uint32_t i = 0; i < size_; ++i) {
      if (std::find(excluded.begin(), excluded.end(), i) != excluded.end())
        continue;
      if (weakest_index == kNone || strength_[i] < strength_[weakest_index])
        weakest_index = i;
    }
    return weakest_index;
  }

  double mean_strength() const noexcept {
    double sum = 0.0;
    for (std::uint32_t i = 0; i < size_; ++i)
      sum += strength_[i];
    return sum / static_cast<double>(size_);
  }

  std::uint64_t allowed_actions() const noexcept {
    return usable_actions(allowed_actions_, params_.number_of_actions);
  }
  std::uint32_t random_action(std::uint64_t allowed) noexcept {
    return random_action_in(allowed, rng_);
  }

  // Covering (section 2.1.3): the weakest rule takes the input as its
  // condition, a random (allowed) action and the population's mean strength.
  std::uint32_t cover(const Input& input, std::uint64_t allowed) noexcept {
    const std::uint32_t slot = weakest({kNone, kNone, kNone, kNone});
    condition_[slot] = Condition::exactly(input, params_.condition_length);
    action_[slot] = random_action(allowed);
    strength_[slot] = mean_strength();
    ++counters_.coverings;
    ++counters_.deletions;
    return slot;
  }

  // GA (section 2.1.3): two parents by strength-proportional selection in
  // [M], one-point crossover (chi) and mutation (mu); the children replace
  // the weakest rules of the population and start with the parents' mean
  // strength.
  void run_ga() noexcept {
    ++counters_.ga_runs;
    double total = 0.0;
    for (std::uint32_t k = 0; k < match_size_; ++k) {
      total += std::max(strength_[match_set_[k]], 0.0);
    }
    const std::uint32_t parent_a = select_by_strength(total);
    const std::uint32_t parent_b = select_by_strength(total);
    Condition child_a = condition_[parent_a];
    Condition child_b = condition_[parent_b];
    std::uint32_t action_a = action_[parent_a];
    std::uint32_t action_b = action_[parent_b];
    if (rng_.chance(params_.chi)) {
      const std::size_t cut = rng_.index(params_.condition_length);
      for (std::size_t bit = cut; bit < params_.condition_length; ++bit) {
        const TernarySymbol a = child_a.at(bit);
        child_a.set(bit, child_b.at(bit));
        child_b.set(bit, a);
      }
    }
    mutate(child_a, action_a);
    mutate(child_b, action_b);
    const double child_strength = 0.5 * (strength_[parent_a] + strength_[parent_b]);
    // Parents and the rule that is acting now are never overwritten.
    const std::uint32_t slot_a = weakest({parent_a, parent_b, winner_, kNone});
    place(slot_a, child_a, action_a, child_strength);
    const std::uint32_t slot_b = weakest({parent_a, parent_b, winner_, slot_a});
    place(slot_b, child_b, action_b, child_strength);
  }

  std::uint32_t select_by_strength(double total) noexcept {
    if (!(total > 0.0))
      return match_set_[rng_.index(match_size_)];
    double pick = rng_.uniform01() * total;
    for (std::uint32_t k = 0; k < match_size_; ++k) {
      pick -= std::max(strength_[match_set_[k]], 0.0);
      if (pick < 0.0)
        return match_set_[k];
    }
    return match_set_[match_size_ - 1];
  }

  void mutate(Condition& c, std::uint32_t& action) noexcept {
    for (std::size_t bit = 0; bit < params_.condition_length; ++bit) {
      if (!rng_.chance(params_.mu))
        continue;
      // One of the two other symbols, each with probability 1/2.
      const TernarySymbol now = c.at(bit);
      const bool first = rng_.chance(0.5);
      switch (now) {
        case TernarySymbol::kZero:
          c.set(bit, first ? TernarySymbol::kOne : TernarySymbol::kDontCare);
          break;
        case TernarySymbol::kOne:
          c.set(bit, first ? TernarySymbol::kZero : TernarySymbol::kDontCare);
          break;
        case TernarySymbol::kDontCare:
          c.set(bit, first ? TernarySymbol::kZero : TernarySymbol::kOne);
          break;
      }
    }
    if (rng_.chance(params_.mu)) {
      const auto other = static_cast<std::uint32_t>(rng_.below(params_.number_of_actions - 1));
      action = other >= action ? other + 1 : other;
    }
  }

  void place(std::uint32_t slot, const Condition& c, std::uint32_t action,
             double strength) noexcept {
    condition_[slot] = c;
    action_[slot] = action;
    strength_[slot] = strength;
    ++counters_.deletions;
  }

  StrengthLcsParameters params_;
  Random rng_;
  std::size_t size_ = 0;
  std::array<Condition, Capacity> condition_{};
  std::array<std::uint32_t, Capacity> action_{};
  std::array<double, Capacity> strength_{};
  std::array<std::uint32_t, Capacity> match_set_{};
  std::array<double, Capacity> bids_{};
  std::uint32_t match_size_ = 0;
  std::uint32_t winner_ = kNone;
  std::uint32_t previous_winner_ = kNone;
  std::uint64_t explore_steps_ = 0;
  std::uint64_t allowed_actions_ = ~std::uint64_t{0};
  XcsMode mode_ = XcsMode::kExplore;
  StrengthLcsCounters counters_;
};

}  // namespace swarm::core
