// Accuracy-based XCS with gradient descent (XCS-GD) over a fixed-capacity
// structure-of-arrays population of macroclassifiers; allocates nothing after
// construction. Single-step (decide, reward) and multistep (decide,
// reinforce, end_trial) interfaces. Algorithms follow Butz and Wilson, "An
// algorithmic description of XCS" (2001), with the gradient of Butz,
// Goldberg and Lanzi (2005) and the policy-parameter BLX-alpha crossover of
// the source paper (section 3.1). "eq. (n)" refers to that paper.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include "swarm/core/action_mask.hpp"
#include "swarm/core/policy_crossover.hpp"
#include "swarm/core/random.hpp"
#include "swarm/core/swarm_fitness.hpp"
#include "swarm/core/ternary_condition_store.hpp"
#include "swarm/core/xcs_parameters.hpp"

namespace swarm::core {

// Learning counters of one XCS instance.
struct XcsCounters {
  std::size_t macro_classifiers = 0;
  std::size_t micro_classifiers = 0;
  std::uint64_t coverings = 0;     // covering classifiers created
  std::uint64_t ga_runs = 0;       // GA invocations that produced offspring
  std::uint64_t subsumptions = 0;  // micro-classifiers absorbed by GA or action-set subsumption
  std::uint64_t deletions = 0;     // micro-classifiers deleted by vote
  std::uint64_t steps = 0;         // decide() calls
};

// One macroclassifier as plain values: what introspection returns (a
// copy) and what a hand-made, loaded or imported classifier is built from.
// The defaults are those of a fresh classifier (p_I, F_I of Butz and Wilson).
template <class Condition, int PolicySize>
struct ClassifierRecord {
  Condition condition;
  int action = 0;
  double prediction = 10.0;
  double error = 0.0;
  double fitness = 0.01;
  std::uint32_t numerosity = 1;
  std::uint32_t experience = 0;
  std::uint64_t time_stamp = 0;
  double action_set_size = 1.0;
  Eigen::Matrix<double, PolicySize, 1> policy = Eigen::Matrix<double, PolicySize, 1>::Zero();
};

template <class Condition, int PolicySize>
using ClassifierView = ClassifierRecord<Condition, PolicySize>;
template <class Condition, int PolicySize>
using ClassifierInit = ClassifierRecord<Condition, PolicySize>;

// What became of a classifier offered by another robot.
enum class SharedRuleOutcome {
  kInserted,
  kDuplicate,              // the population already has this condition and action
  kConditionNotCanonical,  // bits outside the condition length or the care mask
  kActionOutOfRange,
  kNonFinite,   // NaN or infinite prediction, error, fitness or policy
  kOutOfRange,  // negative error, fitness outside [0, 1]
  kNoRoom,      // no free slot even after compaction
};

// The XCS-GD learner. Store: the condition representation (ConditionStore,
// e.g. TernaryConditionStore<Words, Capacity>); PolicySize: length of the
// real-valued policy parameter vector each classifier carries (may be 0).
// Construct once (it is large: prefer std::make_unique) and then run steps.
template <ConditionStore Store, int PolicySize = 0>
class Xcs {
 public:
  static_assert(PolicySize >= 0);
  using Condition = typename Store::Condition;
  using Input = typename Store::Input;
  using PolicyVector = Eigen::Matrix<double, PolicySize, 1>;
  using View = ClassifierView<Condition, PolicySize>;
  using Init = ClassifierInit<Condition, PolicySize>;
  using Parameters = XcsParameters;
  static constexpr std::size_t kCapacity = Store::kCapacity;
  static constexpr std::uint32_t kNoAction = ~std::uint32_t{0};
  static constexpr std::uint32_t kNoSlot = ~std::uint32_t{0};
  static constexpr int kPolicySize = PolicySize;

  // nullopt when `parameters` suit this instance type (capacity, condition
  // bits); otherwise a message naming the first bad field.
  static std::optional<std::string> validate(const XcsParameters& parameters) {
    return parameters.validate(kCapacity, Store::kConditionCapacityBits);
  }

  // Precondition: validate(parameters) returns nullopt.
  explicit Xcs(const XcsParameters& parameters) noexcept
      : params_(parameters), rng_(parameters.seed) {
    inverse_beta_ = 1.0 / params_.beta;
    const double rounded_nu = std::round(params_.nu);
    nu_is_integer_ = rounded_nu == params_.nu && rounded_nu <= 16.0;
    nu_integer_ = static_cast<int>(rounded_nu);
    theta_mna_ = params_.effective_theta_mna();
  }

  const XcsParameters& parameters() const noexcept { return params_; }

  // ---- Single-step and multistep interface -------------------------------

  // Forms [M] for `input` (covering as needed), the prediction array, picks
  // an action and, in explore mode, forms [A]. In explore mode a pending
  // previous action set (multistep) is updated with r(-1) + gamma * max PA
  // and the GA runs on it (Butz and Wilson, RUN EXPERIMENT, multistep).
  // With learn_in_exploit, exploit steps also form [A] and update [A]-1,
  // without the GA (XCSJava's exploit trials).
  int decide(const Input& input, XcsMode mode) noexcept {
    ++counters_.steps;
    compact();
    current_input_ = input;
    mode_ = mode;
    if (mode == XcsMode::kExplore)
      ++time_;
    form_match_set(input);
    const std::uint32_t action = select_action(mode);
    action_size_ = 0;
    if (mode == XcsMode::kExplore || params_.learn_in_exploit) {
      form_action_set(action);
      if (previous_size_ > 0) {
        // eq. (5): P = r(-1) + gamma * max_a PA(a)
        const double payoff = previous_reward_ + params_.gamma * max_prediction();
        update_set(previous_action_set_.data(), previous_size_, payoff);
        if (mode == XcsMode::kExplore)
          run_ga(previous_action_set_.data(), previous_size_, previous_input_);
      }
    }
    last_action_ = action;
    return static_cast<int>(action);
  }

  // Single-step reward for the last decide(): after an explore decision,
  // updates [A] with P = r and runs the GA in [A]. No-op after exploit.
  void reward(double r) noexcept {
    if (mode_ != XcsMode::kExplore || action_size_ == 0)
      return;
    update_set(action_set_.data(), action_size_, r);
    run_ga(action_set_.data(), action_size_, current_input_);
    action_size_ = 0;
  }

  // Multistep reward for the last decide(). On the last step of a trial [A]
  // is updated with P = r, the GA runs in [A] and [A]-1 is cleared;
  // otherwise [A] becomes [A]-1 and waits for the next decide() to bring
  // max PA. After exploit it is a no-op unless learn_in_exploit is set; then
  // the same updates happen without the GA.
  void reinforce(double r, bool last_step_of_trial) noexcept {
    if (action_size_ == 0 || (mode_ != XcsMode::kExplore && !params_.learn_in_exploit))
      return;
    if (last_step_of_trial) {
      update_set(action_set_.data(), action_size_, r);
      if (mode_ == XcsMode::kExplore)
        run_ga(action_set_.data(), action_size_, current_input_);
      previous_size_ = 0;
    } else {
      std::copy_n(action_set_.data(), action_size_, previous_action_set_.data());
      previous_size_ = action_size_;
      previous_reward_ = r;
      previous_input_ = current_input_;
    }
    action_size_ = 0;
  }

  // Ends a trial without a final reward (step limit, teletransportation):
  // the pending [A]-1 is dropped without update.
  void end_trial() noexcept {
    previous_size_ = 0;
    action_size_ = 0;
  }

  // The situation's factor (1 + fit1) * fit3 of the paper's integrated
  // fitness, eq. (16), for the GA runs that follow (swarm_fitness.hpp): at
  // 0 (robot unsafe, or swarm plan infeasible) the GA does not run, and the
  // niche keeps its GA clock so that it runs when the gate opens. 1 by
  // default.
  void set_ga_gate(double gate) noexcept { ga_gate_ = gate; }
  // Changes p_explr of the epsilon-greedy explore strategy (for example an
  // annealing schedule); values outside [0, 1] are clamped.
  void set_explore_probability(double p) noexcept {
    params_.p_explr = p < 0.0 ? 0.0 : (p > 1.0 ? 1.0 : p);
  }
  double ga_gate() const noexcept { return ga_gate_; }
  // Restricts the actions the next decide() may choose (bit a: action a
  // allowed), a safety shield: action selection and the max PA of the
  // multistep payoff see only allowed actions present in [M] (all present
  // actions when none of them is allowed). ~0 (every action) by default.
  void set_action_mask(std::uint64_t allowed) noexcept { allowed_actions_ = allowed; }

  // ---- Introspection -----------------------------------------------------

  XcsCounters counters() const noexcept {
    XcsCounters c = counters_;
    c.macro_classifiers = live_macro_count();
    c.micro_classifiers = micro_size_;
    return c;
  }
  // Number of population slots in use; classifier(i) for i < slot_count()
  // with numerosity 0 is a deleted slot not yet compacted.
  std::size_t slot_count() const noexcept { return size_; }
  View classifier(std::uint32_t slot) const noexcept {
    View v;
    v.condition = store_.get(slot);
    v.action = static_cast<int>(action_[slot]);
    v.prediction = prediction_[slot];
    v.error = error_[slot];
    v.fitness = fitness_[slot];
    v.numerosity = numerosity_[slot];
    v.experience = experience_[slot];
    v.time_stamp = time_stamp_[slot];
    v.action_set_size = action_set_size_[slot];
    if constexpr (PolicySize > 0)
      v.policy = policy_[slot];
    return v;
  }
  // Calls f(slot, view) for every live macroclassifier.
  template <class F>
  void for_each_classifier(F&& f) const {
    for (std::uint32_t i = 0; i < size_; ++i) {
      if (numerosity_[i] > 0)
        f(i, classifier(i));
    }
  }
  PolicyVector& policy(std::uint32_t slot) noexcept requires(PolicySize > 0) {
    return policy_[slot];
  }
  std::span<const std::uint32_t> match_set() const noexcept {
    return {match_set_.data(), match_size_};
  }
  std::span<const std::uint32_t> action_set() const noexcept {
    return {action_set_.data(), action_size_};
  }
  std::span<const std::uint32_t> previous_action_set() const noexcept {
    return {previous_action_set_.data(), previous_size_};
  }
  // PA(a) of the last decide(); meaningful when action_in_match_set(a).
  double prediction_array(int action) const noexcept {
    return prediction_array_[static_cast<std::size_t>(action)];
  }
  bool action_in_match_set(int action) const noexcept {
    return ((present_actions_ >> static_cast<unsigned>(action)) & 1U) != 0;
  }
  std::uint64_t time() const noexcept { return time_; }

  // ---- Exchange: loading and shared rules --------------------------------

  // Empties the population (counters are kept) and sets the learner's time,
  // before a saved population is added back (population_codec.hpp).
  void clear_population(std::uint64_t time) noexcept {
    for (std::uint32_t i = 0; i < size_; ++i) {
      numerosity_[i] = 0;
      fitness_[i] = 0.0;
    }
    size_ = 0;
    micro_size_ = 0;
    fitness_total_ = 0.0;
    deleted_count_ = 0;
    match_size_ = 0;
    action_size_ = 0;
    previous_size_ = 0;
    match_set_fresh_ = false;
    present_actions_ = 0;
    prediction_array_.fill(0.0);
    fitness_sum_array_.fill(0.0);
    time_ = time;
  }

  // Inserts one classifier received from another robot (the paper's public
  // rule set, section 3.3). It is validated first; a rule whose condition
  // and action the population already holds is a duplicate and changes
  // nothing (local statistics win); otherwise it enters with bounded
  // influence: numerosity 1, experience 0 (so its statistics must be
  // confirmed locally before it can subsume or be protected from deletion),
  // prediction error at least epsilon0, and fitness scaled by
  // `fitness_scale`. Deletion then restores the bound N as usual.
  SharedRuleOutcome insert_shared_rule(const Init& rule, double fitness_scale = 0.1) noexcept {
    if (!rule.condition.is_canonical(params_.condition_length))
      return SharedRuleOutcome::kConditionNotCanonical;
    if (rule.action < 0 || static_cast<std::size_t>(rule.action) >= params_.number_of_actions)
      return SharedRuleOutcome::kActionOutOfRange;
    if (!std::isfinite(rule.prediction) || !std::isfinite(rule.error) ||
        !std::isfinite(rule.fitness))
      return SharedRuleOutcome::kNonFinite;
    if (rule.error < 0.0 || rule.fitness < 0.0 || rule.fitness > 1.0)
      return SharedRuleOutcome::kOutOfRange;
    if constexpr (PolicySize > 0) {
      if (!rule.policy.allFinite())
        return SharedRuleOutcome::kNonFinite;
    }
    for (std::uint32_t i = 0; i < size_; ++i) {
      if (numerosity_[i] > 0 && action_[i] == static_cast<std::uint32_t>(rule.action) &&
          store_.equals(i, rule.condition))
        return SharedRuleOutcome::kDuplicate;
    }
    Init bounded = rule;
    bounded.numerosity = 1;
    bounded.experience = 0;
    bounded.time_stamp = time_;
    bounded.error = std::max(rule.error, params_.epsilon0);
    bounded.fitness = std::clamp(rule.fitness * fitness_scale, 0.0, 1.0);
    bounded.action_set_size = std::max(rule.action_set_size, 1.0);
    if (add_classifier(bounded) == kNoSlot)
      return SharedRuleOutcome::kNoRoom;
    delete_from_population();
    return SharedRuleOutcome::kInserted;
  }

  // ---- Operators, public for tests and tools -----------------------------

  // Adds a hand-made macroclassifier as is (no identity check, no deletion)
  // and returns its slot, or kNoSlot when the population has no free slot.
  // Precondition: a valid action and a canonical condition.
  std::uint32_t add_classifier(const Init& init) noexcept {
    ensure_free_slots(1);
    if (size_ >= kCapacity)
      return kNoSlot;
    return append_slot(init);
  }

  // Butz and Wilson DELETION VOTE: as * num, multiplied by avF / (F / num)
  // when the classifier is experienced (exp > theta_del) and its fitness per
  // micro-classifier is below delta * avF.
  double deletion_vote(std::uint32_t slot, double average_fitness) const noexcept {
    const auto num = static_cast<double>(numerosity_[slot]);
    double vote = action_set_size_[slot] * num;
    if (experience_[slot] > params_.theta_del && fitness_[slot] > 0.0 &&
        fitness_[slot] < params_.delta * average_fitness * num)
      vote *= average_fitness * num / fitness_[slot];
    return vote;
  }

  // Butz and Wilson DELETE FROM POPULATION: while the micro size exceeds N,
  // removes one micro-classifier chosen by roulette over the deletion votes.
  // One pass computes every vote and the sums of blocks of 16 votes; the
  // victim is then found by scanning block sums and one block's votes.
  void delete_from_population() noexcept {
    while (micro_size_ > params_.population_size) {
      // The population's fitness sum is kept up to date by every change
      // and recomputed exactly every kFitnessResync deletions.
      if (++deletions_since_resync_ >= kFitnessResync) {
        fitness_total_ = sum_of(fitness_.data(), size_);  // deleted slots hold 0
        deletions_since_resync_ = 0;
      }
      const double average_fitness = fitness_total_ / static_cast<double>(micro_size_);
      double* votes = deletion_votes_.data();
      const double total = compute_votes(average_fitness, votes);
      remove_micro(roulette_victim(votes, total));
    }
  }

 private:
  // ---- Matching, covering, prediction array ------------------------------

  // Butz and Wilson GENERATE MATCH SET with covering: while [M] holds fewer
  // than theta_mna actions, one covering classifier per missing action
  // (chosen at random among the missing ones), inserted with deletion.
  // Deletion after covering may remove a classifier of [M] (even the new
  // one), which restarts the round; with a tiny N that could repeat forever,
  // so after kMaxCoveringRounds rounds [M] is taken as it is (select_action
  // only picks actions present in [M]).
  static constexpr int kMaxCoveringRounds = 8;

  void form_match_set(const Input& input) noexcept {
    for (int round = 0;; ++round) {
      match_size_ = store_.match_all(input, size_, match_set_.data());
      compute_prediction_array();
      const auto present_count = static_cast<std::size_t>(popcount64(present_actions_));
      if (present_count >= theta_mna_ || (round >= kMaxCoveringRounds && present_count > 0) ||
          round >= 4 * kMaxCoveringRounds) {
        match_input_ = input;
        match_slot_end_ = size_;
        match_set_fresh_ = true;
        return;
      }
      for (std::size_t count = present_count; count < theta_mna_; ++count) {
        const std::uint32_t action = random_missing_action();
        present_actions_ |= std::uint64_t{1} << action;
        cover(input, action);
        delete_from_population();
      }
      compact();
    }
  }

  std::uint32_t random_missing_action() noexcept {
    return random_action_in(all_actions(params_.number_of_actions) & ~present_actions_, rng_);
  }

  // GENERATE COVERING CLASSIFIER: condition from the input with P#,
  // p = p_I, eps = eps_I, F = F_I, exp = 0, as = 1, num = 1, ts = t.
  void cover(const Input& input, std::uint32_t action) noexcept {
    ensure_free_slots(1);
    if (size_ >= kCapacity)
      return;  // cannot happen while micro size <= N <= capacity - 2
    Init covering;
    covering.condition = Store::cover(input, params_.condition_length, params_.p_hash, rng_);
    covering.action = static_cast<int>(action);
    covering.prediction = params_.p_initial;
    covering.error = params_.epsilon_initial;
    covering.fitness = params_.fitness_initial;
    covering.time_stamp = time_;
    if constexpr (PolicySize > 0) {
      for (int k = 0; k < PolicySize; ++k)
        covering.policy[k] = rng_.uniform(params_.policy_initial_min, params_.policy_initial_max);
    }
    append_slot(covering);
    ++counters_.coverings;
  }

  // eq. (4): PA(a) = sum(p * F) / sum(F) over the classifiers of [M] with
  // action a; also the mask of actions present in [M].
  // Entries of actions outside present_actions_ are kept at zero, so only
  // the previous step's actions need clearing.
  void compute_prediction_array() noexcept {
    for (std::uint64_t m = present_actions_; m != 0; m &= m - 1) {
      const auto a = static_cast<std::size_t>(std::countr_zero(m));
      prediction_array_[a] = 0.0;
      fitness_sum_array_[a] = 0.0;
    }
    std::uint64_t present = 0;
    for (std::uint32_t k = 0; k < match_size_; ++k) {
      const std::uint32_t i = match_set_[k];
      const std::uint32_t a = action_[i];
      present |= std::uint64_t{1} << a;
      prediction_array_[a] += prediction_[i] * fitness_[i];
      fitness_sum_array_[a] += fitness_[i];
    }
    for (std::uint64_t m = present; m != 0; m &= m - 1) {
      const auto a = static_cast<std::size_t>(std::countr_zero(m));
      if (fitness_sum_array_[a] > 0.0)
        prediction_array_[a] /= fitness_sum_array_[a];
    }
    present_actions_ = present;
  }

  // The actions of [M] that the action mask allows (all of [M] when none).
  std::uint64_t usable_actions() const noexcept {
    const std::uint64_t allowed = present_actions_ & allowed_actions_;
    return allowed != 0 ? allowed : present_actions_;
  }

  double max_prediction() const noexcept {
    double best = 0.0;
    bool any = false;
    for (std::uint64_t m = usable_actions(); m != 0; m &= m - 1) {
      const double v = prediction_array_[static_cast<std::size_t>(std::countr_zero(m))];
      if (!any || v > best)
        best = v;
      any = true;
    }
    return best;
  }

  std::uint32_t best_action() const noexcept {
    std::uint32_t best = 0;
    bool any = false;
    for (std::uint64_t m = usable_actions(); m != 0; m &= m - 1) {
      const auto a = static_cast<std::uint32_t>(std::countr_zero(m));
      if (!any || prediction_array_[a] > prediction_array_[best])
        best = a;
      any = true;
    }
    return best;
  }

  std::uint32_t random_present_action() noexcept {
    const std::uint64_t usable = usable_actions();
    return random_action_in(usable, rng_);
  }

  // SELECT ACTION: explore picks uniformly among the actions in [M] (or
  // epsilon-greedy with p_explr); exploit picks the best PA (first of ties);
  // both only among the actions the action mask allows.
  std::uint32_t select_action(XcsMode mode) noexcept {
    if (present_actions_ == 0)
      return 0;  // only after failed covering rounds with a degenerate N
    if (mode == XcsMode::kExplore) {
      if (params_.explore_strategy == ExploreStrategy::kRandom || rng_.chance(params_.p_explr))
        return random_present_action();
    }
    return best_action();
  }

  void form_action_set(std::uint32_t action) noexcept {
    std::uint32_t n = 0;
    for (std::uint32_t k = 0; k < match_size_; ++k) {
      const std::uint32_t i = match_set_[k];
      action_set_[n] = i;
      n += static_cast<std::uint32_t>(action_[i] == action);
    }
    action_size_ = n;
  }

  // ---- Reinforcement -----------------------------------------------------

  // eq. (8): kappa = 1 if eps < eps0 else alpha * (eps / eps0)^-nu; no pow()
  // for the accurate case nor for integral nu.
  double accuracy(double eps) const noexcept {
    if (eps < params_.epsilon0)
      return 1.0;
    const double ratio = params_.epsilon0 / eps;
    if (nu_is_integer_) {
      double power = 1.0;
      for (int k = 0; k < nu_integer_; ++k)
        power *= ratio;
      return params_.alpha * power;
    }
    return params_.alpha * std::pow(ratio, params_.nu);
  }

  // Butz and Wilson UPDATE SET with MAM, the XCS-GD prediction gradient, then
  // UPDATE FITNESS and DO ACTION SET SUBSUMPTION. `set` is [A] or [A]-1.
  void update_set(std::uint32_t* set, std::uint32_t& set_size, double payoff) noexcept {
    set_size = prune_deleted(set, set_size);
    double numerosity_sum = 0.0;
    double fitness_sum = 0.0;
    for (std::uint32_t k = 0; k < set_size; ++k) {
      numerosity_sum += static_cast<double>(numerosity_[set[k]]);
      fitness_sum += fitness_[set[k]];
    }
    const double gradient_scale =
        (params_.gradient_descent && fitness_sum > 0.0) ? 1.0 / fitness_sum : 0.0;
    const bool error_first = params_.error_update_order == ErrorUpdateOrder::kErrorBeforePrediction;
    for (std::uint32_t k = 0; k < set_size; ++k) {
      const std::uint32_t i = set[k];
      const std::uint32_t exp = ++experience_[i];
      const bool averaging = params_.mam && static_cast<double>(exp) < inverse_beta_;
      const double rate = averaging ? 1.0 / static_cast<double>(exp) : params_.beta;
      // eq. (6), with the XCS-GD gradient p += beta * (P - p) * F_j / sum F.
      // While MAM averages (exp < 1/beta) the prediction is the plain sample
      // mean of the payoffs seen; the gradient factor applies afterwards.
      const double prediction_rate =
          (gradient_scale > 0.0 && !averaging) ? rate * fitness_[i] * gradient_scale : rate;
      if (error_first) {
        error_[i] += rate * (std::abs(payoff - prediction_[i]) - error_[i]);  // eq. (7)
        prediction_[i] += prediction_rate * (payoff - prediction_[i]);
      } else {
        prediction_[i] += prediction_rate * (payoff - prediction_[i]);
        error_[i] += rate * (std::abs(payoff - prediction_[i]) - error_[i]);  // eq. (7)
      }
      action_set_size_[i] += rate * (numerosity_sum - action_set_size_[i]);
    }
    update_fitness(set, set_size);
    if (params_.do_action_set_subsumption)
      action_set_subsumption(set, set_size);
  }

  // Butz and Wilson UPDATE FITNESS: eqs. (8)-(10) (with beta as the rate in
  // (10)); relative accuracy kappa' = kappa * num / sum(kappa * num) over the set.
  void update_fitness(const std::uint32_t* set, std::uint32_t set_size) noexcept {
    double accuracy_sum = 0.0;
    double* weighted = set_scratch_.data();
    for (std::uint32_t k = 0; k < set_size; ++k) {
      const std::uint32_t i = set[k];
      weighted[k] = accuracy(error_[i]) * static_cast<double>(numerosity_[i]);
      accuracy_sum += weighted[k];
    }
    if (!(accuracy_sum > 0.0))
      return;
    const double inverse_sum = 1.0 / accuracy_sum;
    double change = 0.0;
    for (std::uint32_t k = 0; k < set_size; ++k) {
      const std::uint32_t i = set[k];
      const double step = params_.beta * (weighted[k] * inverse_sum - fitness_[i]);
      fitness_[i] += step;
      change += step;
    }
    fitness_total_ += change;
  }

  bool could_subsume(std::uint32_t slot) const noexcept {
    return experience_[slot] > params_.theta_sub && error_[slot] < params_.epsilon0;
  }

  // Butz and Wilson DO ACTION SET SUBSUMPTION: the most general classifier
  // able to subsume absorbs every more specific one of the set.
  void action_set_subsumption(std::uint32_t* set, std::uint32_t& set_size) noexcept {
    std::uint32_t best = kNoAction;
    std::size_t best_generality = 0;
    for (std::uint32_t k = 0; k < set_size; ++k) {
      const std::uint32_t i = set[k];
      if (!could_subsume(i))
        continue;
      const std::size_t generality = store_.generality(i);
      if (best == kNoAction || generality > best_generality ||
          (generality == best_generality && rng_.chance(0.5))) {
        best = i;
        best_generality = generality;
      }
    }
    if (best == kNoAction)
      return;
    const Condition general = store_.get(best);
    std::uint32_t kept = 0;
    for (std::uint32_t k = 0; k < set_size; ++k) {
      const std::uint32_t i = set[k];
      if (i != best && Store::is_more_general(general, store_.get(i))) {
        numerosity_[best] += numerosity_[i];
        counters_.subsumptions += numerosity_[i];
        mark_deleted(i);
      } else {
        set[kept++] = i;
      }
    }
    set_size = kept;
  }

  // ---- Genetic algorithm -------------------------------------------------

  // F_j, or with integrated_fitness_selection fit2 * F_j = max(p_j, 0) * F_j
  // (paper eq. 16 without its per-situation factors, see set_ga_gate).
  double selection_weight(std::uint32_t slot) const noexcept {
    if (!params_.integrated_fitness_selection)
      return fitness_[slot];
    return strength_fitness(prediction_[slot]) * fitness_[slot];
  }

  // Roulette wheel over fitness (Butz and Wilson SELECT OFFSPRING), from a
  // running-sum array over the set built once for both parents.
  std::uint32_t roulette_select(const std::uint32_t* set, std::uint32_t set_size) noexcept {
    const double* cumulative = set_scratch_.data();
    const double choice = rng_.uniform01() * cumulative[set_size - 1];
    auto k = static_cast<std::uint32_t>(
        std::upper_bound(cumulative, cumulative + set_size, choice) - cumulative);
    return set[std::min(k, set_size - 1)];
  }

  // Tournament selection (Butz, Sastry and Goldberg 2003): ceil(tau * micro
  // size of the set) micro-classifiers drawn uniformly (running numerosity
  // sums in scratch); the winner has the highest fitness per micro-classifier.
  std::uint32_t tournament_select(const std::uint32_t* set, std::uint32_t set_size) noexcept {
    const double* cumulative = set_scratch_.data();
    const double micro = cumulative[set_size - 1];
    const auto draws = static_cast<std::uint32_t>(std::max(1.0, std::ceil(params_.tau * micro)));
    std::uint32_t winner = kNoAction;
    double winner_fitness = 0.0;
    for (std::uint32_t d = 0; d < draws; ++d) {
      const auto choice = static_cast<double>(rng_.below(static_cast<std::uint64_t>(micro)));
      auto k = static_cast<std::uint32_t>(
          std::upper_bound(cumulative, cumulative + set_size, choice) - cumulative);
      const std::uint32_t i = set[std::min(k, set_size - 1)];
      const double f = selection_weight(i) / static_cast<double>(numerosity_[i]);
      if (winner == kNoAction || f > winner_fitness) {
        winner = i;
        winner_fitness = f;
      }
    }
    return winner;
  }

  struct Offspring {
    Condition condition;
    std::uint32_t action;
    double prediction;
    double error;
    double fitness;
    double action_set_size;
    PolicyVector policy;
  };

  // A child starts as a copy of its parent with one micro-classifier's share
  // of the macroclassifier's fitness (F / num, as in Butz's XCSJava; Butz and
  // Wilson's listing copies F, which over-rates children of large
  // macroclassifiers); run_ga then takes 10% of it.
  Offspring copy_parent(std::uint32_t parent) const noexcept {
    Offspring child{store_.get(parent),
                    action_[parent],
                    prediction_[parent],
                    error_[parent],
                    fitness_[parent] / static_cast<double>(numerosity_[parent]),
                    action_set_size_[parent],
                    PolicyVector::Zero()};
    if constexpr (PolicySize > 0)
      child.policy = policy_[parent];
    return child;
  }

  bool does_subsume(std::uint32_t parent, const Offspring& child) const noexcept {
    return numerosity_[parent] > 0 && action_[parent] == child.action && could_subsume(parent) &&
           Store::is_more_general(store_.get(parent), child.condition);
  }

  // Butz and Wilson RUN GA on `set` with the input it was formed for.
  void run_ga(std::uint32_t* set, std::uint32_t& set_size, const Input& input) noexcept {
    set_size = prune_deleted(set, set_size);
    if (set_size == 0)
      return;
    double numerosity_sum = 0.0;
    double stamp_sum = 0.0;
    for (std::uint32_t k = 0; k < set_size; ++k) {
      const auto num = static_cast<double>(numerosity_[set[k]]);
      numerosity_sum += num;
      stamp_sum += static_cast<double>(time_stamp_[set[k]]) * num;
    }
    if (static_cast<double>(time_) - stamp_sum / numerosity_sum <= params_.theta_ga)
      return;
    if (!(ga_gate_ > 0.0))
      return;  // eq. (16) gate closed: (1 + fit1) * fit3 = 0
    for (std::uint32_t k = 0; k < set_size; ++k)
      time_stamp_[set[k]] = time_;
    ensure_free_slots(2);  // may compact; `set` is remapped in place

    double running = 0.0;
    const bool roulette = params_.selection == SelectionKind::kRouletteWheel;
    for (std::uint32_t k = 0; k < set_size; ++k) {
      running += roulette ? selection_weight(set[k]) : static_cast<double>(numerosity_[set[k]]);
      set_scratch_[k] = running;
    }
    if (!(running > 0.0))
      return;  // every weight 0 (eq. 16 with no positive prediction)
    const std::uint32_t parent1 =
        roulette ? roulette_select(set, set_size) : tournament_select(set, set_size);
    const std::uint32_t parent2 =
        roulette ? roulette_select(set, set_size) : tournament_select(set, set_size);
    std::array<Offspring, 2> children{copy_parent(parent1), copy_parent(parent2)};

    if (rng_.chance(params_.chi)) {
      Store::crossover(children[0].condition, children[1].condition, params_.crossover,
                       params_.condition_length, rng_);
      const double prediction = 0.5 * (prediction_[parent1] + prediction_[parent2]);
      const double error = 0.5 * (error_[parent1] + error_[parent2]);
      const double fitness = 0.5 * (children[0].fitness + children[1].fitness);
      for (auto& child : children) {
        child.prediction = prediction;
        child.error = error;
        child.fitness = fitness;
      }
      if constexpr (PolicySize > 0) {
        children[0].policy =
            blx_alpha_crossover(policy_[parent1], policy_[parent2], params_.blx_alpha, rng_);
        children[1].policy =
            blx_alpha_crossover(policy_[parent1], policy_[parent2], params_.blx_alpha, rng_);
      }
    }
    for (auto& child : children) {
      child.fitness *= 0.1;
      Store::mutate_niche(child.condition, input, params_.condition_length, params_.mu, rng_);
      if (rng_.chance(params_.mu)) {
        // Action mutation: a different action, uniformly.
        auto other = static_cast<std::uint32_t>(rng_.below(params_.number_of_actions - 1));
        if (other >= child.action)
          ++other;
        child.action = other;
      }
      if (params_.do_ga_subsumption && does_subsume(parent1, child)) {
        ++numerosity_[parent1];
        ++micro_size_;
        ++counters_.subsumptions;
      } else if (params_.do_ga_subsumption && does_subsume(parent2, child)) {
        ++numerosity_[parent2];
        ++micro_size_;
        ++counters_.subsumptions;
      } else {
        insert_in_population(child, input);
      }
      delete_from_population();
    }
    ++counters_.ga_runs;
  }

  // Butz and Wilson INSERT IN POPULATION: an identical classifier gains a
  // micro-classifier; otherwise the child takes a new slot.
  // An identical classifier matches the child's input (niche mutation keeps
  // children matching), so when [M] was formed for that input only [M] and
  // the slots added since need a look.
  void insert_in_population(const Offspring& child, const Input& input) noexcept {
    const bool identical_in_match_set = match_set_fresh_ && input == match_input_;
    const auto absorb_if_identical = [&](std::uint32_t i) {
      if (action_[i] != child.action || numerosity_[i] == 0 || !store_.equals(i, child.condition))
        return false;
      ++numerosity_[i];
      ++micro_size_;
      return true;
    };
    if (identical_in_match_set) {
      for (std::uint32_t k = 0; k < match_size_; ++k) {
        if (absorb_if_identical(match_set_[k]))
          return;
      }
    }
    for (std::uint32_t i = identical_in_match_set ? match_slot_end_ : 0; i < size_; ++i) {
      if (absorb_if_identical(i))
        return;
    }
    if (size_ >= kCapacity)  // run_ga made room for both children; never compact here
      return;
    Init offspring;
    offspring.condition = child.condition;
    offspring.action = static_cast<int>(child.action);
    offspring.prediction = child.prediction;
    offspring.error = child.error;
    offspring.fitness = child.fitness;
    offspring.time_stamp = time_;
    offspring.action_set_size = child.action_set_size;
    if constexpr (PolicySize > 0)
      offspring.policy = child.policy;
    append_slot(offspring);
  }

  // Writes a classifier into the next slot; the caller has made room.
  std::uint32_t append_slot(const Init& c) noexcept {
    const std::uint32_t slot = size_++;
    store_.set(slot, c.condition);
    action_[slot] = static_cast<std::uint32_t>(c.action);
    prediction_[slot] = c.prediction;
    error_[slot] = c.error;
    fitness_[slot] = c.fitness;
    fitness_total_ += c.fitness;
    numerosity_[slot] = c.numerosity;
    experience_[slot] = c.experience;
    time_stamp_[slot] = c.time_stamp;
    action_set_size_[slot] = c.action_set_size;
    if constexpr (PolicySize > 0)
      policy_[slot] = c.policy;
    micro_size_ += c.numerosity;
    return slot;
  }

  static constexpr std::uint32_t kVoteBlock = 16;

  // Every slot's deletion vote into votes[], the sum of each block of
  // kVoteBlock votes into vote_block_sums_, and the total (the block sums
  // added in order).
  double compute_votes(double average_fitness, double* votes) noexcept {
#if defined(SWARM_TERNARY_AVX2_DISPATCH)
    if (avx2_)
      return compute_votes_avx2(average_fitness, votes);
#endif
    double total = 0.0;
    for (std::uint32_t first = 0; first < size_; first += kVoteBlock) {
      const std::uint32_t last = std::min<std::uint32_t>(first + kVoteBlock, size_);
      const double block = compute_block_votes(first, last, average_fitness, votes);
      vote_block_sums_[first / kVoteBlock] = block;
      total += block;
    }
    return total;
  }

  // The deletion votes of slots [first, last) (at most one block) into
  // votes[], and their sum in sum_of's order (four running sums over the
  // offsets modulo 4, the leftover slots into the first one), in AVX2, SSE2
  // and plain code alike: the same votes and sums as vote_at and sum_of.
  double compute_block_votes(std::uint32_t first, std::uint32_t last, double average_fitness,
                             double* votes) const noexcept {
    const double low_fitness = params_.delta * average_fitness;
    std::uint32_t i = first;
    double a0 = 0.0;
    double a1 = 0.0;
    double a2 = 0.0;
    double a3 = 0.0;
#if defined(__SSE2__)
    {
      const __m128d average = _mm_set1_pd(average_fitness);
      const __m128d low = _mm_set1_pd(low_fitness);
      const __m128d zero = _mm_setzero_pd();
      const __m128d one = _mm_set1_pd(1.0);
      // Unsigned compare exp > theta_del as a signed one on flipped sign bits.
      const __m128i sign = _mm_set1_epi32(static_cast<int>(0x80000000U));
      const __m128i theta =
          _mm_xor_si128(_mm_set1_epi32(static_cast<int>(params_.theta_del)), sign);
      const auto pair = [&](std::uint32_t k) {
        const __m128d num = _mm_cvtepi32_pd(
            _mm_loadl_epi64(reinterpret_cast<const __m128i*>(numerosity_.data() + k)));
        const __m128d f = _mm_loadu_pd(fitness_.data() + k);
        __m128d vote = _mm_mul_pd(_mm_loadu_pd(action_set_size_.data() + k), num);
        const __m128i exp32 = _mm_xor_si128(
            _mm_loadl_epi64(reinterpret_cast<const __m128i*>(experience_.data() + k)), sign);
        const __m128i experienced32 = _mm_cmpgt_epi32(exp32, theta);
        const __m128d experienced =
            _mm_castsi128_pd(_mm_unpacklo_epi32(experienced32, experienced32));
        const __m128d below = _mm_and_pd(
            _mm_and_pd(_mm_cmplt_pd(f, _mm_mul_pd(low, num)), experienced), _mm_cmpgt_pd(f, zero));
        if (_mm_movemask_pd(below) != 0) {
          const __m128d safe_f = _mm_or_pd(_mm_and_pd(below, f), _mm_andnot_pd(below, one));
          const __m128d scaled = _mm_div_pd(_mm_mul_pd(_mm_mul_pd(vote, average), num), safe_f);
          vote = _mm_or_pd(_mm_and_pd(below, scaled), _mm_andnot_pd(below, vote));
        }
        _mm_storeu_pd(votes + k, vote);
        return vote;
      };
      __m128d sum01 = _mm_setzero_pd();
      __m128d sum23 = _mm_setzero_pd();
      for (; i + 4 <= last; i += 4) {
        sum01 = _mm_add_pd(sum01, pair(i));
        sum23 = _mm_add_pd(sum23, pair(i + 2));
      }
      a0 = _mm_cvtsd_f64(sum01);
      a1 = _mm_cvtsd_f64(_mm_unpackhi_pd(sum01, sum01));
      a2 = _mm_cvtsd_f64(sum23);
      a3 = _mm_cvtsd_f64(_mm_unpackhi_pd(sum23, sum23));
    }
#else
    for (; i + 4 <= last; i += 4) {
      votes[i] = vote_at(i, average_fitness, low_fitness);
      votes[i + 1] = vote_at(i + 1, average_fitness, low_fitness);
      votes[i + 2] = vote_at(i + 2, average_fitness, low_fitness);
      votes[i + 3] = vote_at(i + 3, average_fitness, low_fitness);
      a0 += votes[i];
      a1 += votes[i + 1];
      a2 += votes[i + 2];
      a3 += votes[i + 3];
    }
#endif
    for (; i < last; ++i) {
      votes[i] = vote_at(i, average_fitness, low_fitness);
      a0 += votes[i];
    }
    return (a0 + a1) + (a2 + a3);
  }

  // One deletion vote (DELETION VOTE with avF and delta * avF given).
  double vote_at(std::uint32_t i, double average_fitness, double low_fitness) const noexcept {
    const auto num = static_cast<double>(numerosity_[i]);
    const double f = fitness_[i];
    const double vote = action_set_size_[i] * num;
    // Rare case first: most classifiers are not below delta * avF.
    if (f < low_fitness * num && experience_[i] > params_.theta_del && f > 0.0)
      return vote * average_fitness * num / f;
    return vote;
  }

#if defined(SWARM_TERNARY_AVX2_DISPATCH)
  // compute_votes with four slots per AVX2 operation.
  __attribute__((target("avx2"))) double compute_votes_avx2(double average_fitness,
                                                            double* votes) noexcept {
    const double low_fitness = params_.delta * average_fitness;
    const __m256d average = _mm256_set1_pd(average_fitness);
    const __m256d low = _mm256_set1_pd(low_fitness);
    const __m256d zero = _mm256_setzero_pd();
    const __m256d one = _mm256_set1_pd(1.0);
    const __m128i sign = _mm_set1_epi32(static_cast<int>(0x80000000U));
    const __m128i theta = _mm_xor_si128(_mm_set1_epi32(static_cast<int>(params_.theta_del)), sign);
    double total = 0.0;
    for (std::uint32_t first = 0; first < size_; first += kVoteBlock) {
      const std::uint32_t last = std::min<std::uint32_t>(first + kVoteBlock, size_);
      __m256d sum = _mm256_setzero_pd();
      std::uint32_t i = first;
      for (; i + 4 <= last; i += 4) {
        const __m256d num = _mm256_cvtepi32_pd(
            _mm_loadu_si128(reinterpret_cast<const __m128i*>(numerosity_.data() + i)));
        const __m256d f = _mm256_loadu_pd(fitness_.data() + i);
        __m256d vote = _mm256_mul_pd(_mm256_loadu_pd(action_set_size_.data() + i), num);
        const __m128i exp32 = _mm_xor_si128(
            _mm_loadu_si128(reinterpret_cast<const __m128i*>(experience_.data() + i)), sign);
        const __m256d experienced =
            _mm256_castsi256_pd(_mm256_cvtepi32_epi64(_mm_cmpgt_epi32(exp32, theta)));
        const __m256d below = _mm256_and_pd(
            _mm256_and_pd(_mm256_cmp_pd(f, _mm256_mul_pd(low, num), _CMP_LT_OQ), experienced),
            _mm256_cmp_pd(f, zero, _CMP_GT_OQ));
        if (_mm256_movemask_pd(below) != 0) {
          const __m256d safe_f = _mm256_blendv_pd(one, f, below);
          const __m256d scaled =
              _mm256_div_pd(_mm256_mul_pd(_mm256_mul_pd(vote, average), num), safe_f);
          vote = _mm256_blendv_pd(vote, scaled, below);
        }
        _mm256_storeu_pd(votes + i, vote);
        sum = _mm256_add_pd(sum, vote);
      }
      alignas(32) double lanes[4];
      _mm256_store_pd(lanes, sum);
      for (; i < last; ++i) {
        votes[i] = vote_at(i, average_fitness, low_fitness);
        lanes[0] += votes[i];
      }
      const double block = (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]);
      vote_block_sums_[first / kVoteBlock] = block;
      total += block;
    }
    return total;
  }
#endif

  // Sum with four accumulators in a fixed order: fast and the same on every
  // platform.
  static double sum_of(const double* x, std::uint32_t n) noexcept {
    double a0 = 0.0;
    double a1 = 0.0;
    double a2 = 0.0;
    double a3 = 0.0;
    std::uint32_t i = 0;
    for (; i + 4 <= n; i += 4) {
      a0 += x[i];
      a1 += x[i + 1];
      a2 += x[i + 2];
      a3 += x[i + 3];
    }
    for (; i < n; ++i)
      a0 += x[i];
    return (a0 + a1) + (a2 + a3);
  }

  // The slot where the running sum of votes first exceeds u * total.
  std::uint32_t roulette_victim(const double* votes, double total) noexcept {
    const double choice = rng_.uniform01() * total;
    double running = 0.0;
    std::uint32_t first = 0;
    for (; first < size_; first += kVoteBlock) {
      const double block = vote_block_sums_[first / kVoteBlock];
      if (running + block > choice)
        break;
      running += block;
    }
    if (first >= size_)
      first = (size_ - 1) / kVoteBlock * kVoteBlock;  // rounding: last block
    const std::uint32_t last = std::min<std::uint32_t>(first + kVoteBlock, size_);
    std::uint32_t fallback = last_live_slot();
    for (std::uint32_t i = first; i < last; ++i) {
      if (votes[i] <= 0.0)
        continue;
      running += votes[i];
      fallback = i;
      if (running > choice)
        return i;
    }
    return fallback;
  }

  // ---- Slot bookkeeping --------------------------------------------------
  // Deleted macroclassifiers keep their slot (numerosity 0, fitness 0) until
  // compact() moves the last slots into the holes, so index sets formed in
  // the current step stay valid; compact() runs at the start of a step and
  // whenever free slots are needed, renaming the indices of [M], [A], [A]-1.

  void remove_micro(std::uint32_t slot) noexcept {
    ++counters_.deletions;
    --micro_size_;
    if (numerosity_[slot] > 1) {
      --numerosity_[slot];
    } else {
      mark_deleted(slot);
    }
  }

  // The slot stops counting: numerosity and fitness 0. micro_size_ is the
  // caller's business (subsumption moves the micro-classifiers elsewhere).
  void mark_deleted(std::uint32_t slot) noexcept {
    numerosity_[slot] = 0;
    fitness_total_ -= fitness_[slot];
    fitness_[slot] = 0.0;
    action_set_size_[slot] = 0.0;
    deleted_[deleted_count_++] = slot;
  }

  std::uint32_t prune_deleted(std::uint32_t* set, std::uint32_t set_size) const noexcept {
    if (deleted_count_ == 0)
      return set_size;
    std::uint32_t kept = 0;
    for (std::uint32_t k = 0; k < set_size; ++k) {
      set[kept] = set[k];
      kept += static_cast<std::uint32_t>(numerosity_[set[k]] > 0);
    }
    return kept;
  }

  static void rename(std::uint32_t* set, std::uint32_t set_size, std::uint32_t from,
                     std::uint32_t to) noexcept {
    for (std::uint32_t k = 0; k < set_size; ++k) {
      if (set[k] == from)
        set[k] = to;
    }
  }

  void move_slot(std::uint32_t to, std::uint32_t from) noexcept {
    store_.move(to, from);
    action_[to] = action_[from];
    prediction_[to] = prediction_[from];
    error_[to] = error_[from];
    fitness_[to] = fitness_[from];
    numerosity_[to] = numerosity_[from];
    experience_[to] = experience_[from];
    time_stamp_[to] = time_stamp_[from];
    action_set_size_[to] = action_set_size_[from];
    if constexpr (PolicySize > 0)
      policy_[to] = policy_[from];
  }

  void compact() noexcept {
    if (deleted_count_ == 0)
      return;
    match_set_fresh_ = false;  // slots move: [M] no longer lists every match
    match_size_ = prune_deleted(match_set_.data(), match_size_);
    action_size_ = prune_deleted(action_set_.data(), action_size_);
    previous_size_ = prune_deleted(previous_action_set_.data(), previous_size_);
    for (std::uint32_t d = 0; d < deleted_count_; ++d) {
      while (size_ > 0 && numerosity_[size_ - 1] == 0)
        --size_;
      const std::uint32_t hole = deleted_[d];
      if (hole >= size_ || numerosity_[hole] != 0)
        continue;
      const std::uint32_t last = size_ - 1;
      move_slot(hole, last);
      --size_;
      rename(match_set_.data(), match_size_, last, hole);
      rename(action_set_.data(), action_size_, last, hole);
      rename(previous_action_set_.data(), previous_size_, last, hole);
    }
    while (size_ > 0 && numerosity_[size_ - 1] == 0)
      --size_;
    deleted_count_ = 0;
  }

  void ensure_free_slots(std::uint32_t count) noexcept {
    if (size_ + count > kCapacity)
      compact();
  }

  std::uint32_t last_live_slot() const noexcept {
    std::uint32_t i = size_;
    while (i > 0 && numerosity_[i - 1] == 0)
      --i;
    return i == 0 ? 0 : i - 1;
  }

  std::size_t live_macro_count() const noexcept {
    std::size_t n = 0;
    for (std::uint32_t i = 0; i < size_; ++i)
      n += numerosity_[i] > 0 ? 1U : 0U;
    return n;
  }

  template <class T>
  using Slots = std::array<T, kCapacity>;
  static constexpr std::size_t kPolicySlots = PolicySize > 0 ? kCapacity : 0;

  XcsParameters params_;
  Random rng_;
#if defined(SWARM_TERNARY_AVX2_DISPATCH)
  bool avx2_ = detail::cpu_has_avx2();
#endif
  double inverse_beta_ = 5.0;
  double ga_gate_ = 1.0;
  bool nu_is_integer_ = true;
  int nu_integer_ = 5;
  std::size_t theta_mna_ = 2;

  // Population: structure of arrays, slots [0, size_).
  Store store_{};
  Slots<std::uint32_t> action_{};
  Slots<double> prediction_{};
  Slots<double> error_{};
  Slots<double> fitness_{};
  Slots<std::uint32_t> numerosity_{};
  Slots<std::uint32_t> experience_{};
  Slots<std::uint64_t> time_stamp_{};
  Slots<double> action_set_size_{};
  std::array<PolicyVector, kPolicySlots> policy_{};
  std::uint32_t size_ = 0;
  std::size_t micro_size_ = 0;
  double fitness_total_ = 0.0;  // sum of fitness_ over all slots
  std::uint32_t deletions_since_resync_ = 0;
  static constexpr std::uint32_t kFitnessResync = 256;

  // Index sets and scratch space, all preallocated.
  Slots<std::uint32_t> match_set_{};
  Slots<std::uint32_t> action_set_{};
  Slots<std::uint32_t> previous_action_set_{};
  Slots<std::uint32_t> deleted_{};
  Slots<double> deletion_votes_{};
  std::array<double, kCapacity / kVoteBlock + 1> vote_block_sums_{};
  Slots<double> set_scratch_{};
  std::uint32_t match_size_ = 0;
  std::uint32_t action_size_ = 0;
  std::uint32_t previous_size_ = 0;
  std::uint32_t deleted_count_ = 0;
  std::array<double, kMaxXcsActions> prediction_array_{};
  std::array<double, kMaxXcsActions> fitness_sum_array_{};
  std::uint64_t present_actions_ = 0;
  std::uint64_t allowed_actions_ = ~std::uint64_t{0};
  // [M] lists every classifier in slots [0, match_slot_end_) matching match_input_.
  Input match_input_{};
  std::uint32_t match_slot_end_ = 0;
  bool match_set_fresh_ = false;

  Input current_input_{};
  Input previous_input_{};
  double previous_reward_ = 0.0;
  std::uint32_t last_action_ = 0;
  XcsMode mode_ = XcsMode::kExploit;
  std::uint64_t time_ = 0;
  XcsCounters counters_{};
};

// The XCS-GD learner over ternary conditions of Words x 64 bits with room
// for Capacity macroclassifiers.
template <std::size_t Words, std::size_t Capacity, int PolicySize = 0>
using TernaryXcs = Xcs<TernaryConditionStore<Words, Capacity>, PolicySize>;

}  // namespace swarm::core
