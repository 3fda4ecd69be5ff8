// The paper's public rule set (section 3.3, step 6): robots publish good
// rules and take in the others'. Allocation-free and transport-agnostic:
// the simulator passes rules in process, the firmware over DDS (swarm/rules).
//
// What a robot publishes: at most `rules_per_publication` rules every
// `publish_period` seconds (a bounded rate), chosen among its experienced
// (experience >= min_experience) and accurate (prediction error <=
// max_error) classifiers by the highest integrated fitness of eq. (16),
// f_j = (1 + fit1) * fit2 * fit3 * F_j with fit2 = max(p_j, 0); nothing while
// (1 + fit1) * fit3 = 0 (the robot unsafe or the swarm plan infeasible). A
// rule published in the last `repeat_memory` picks is not sent again.
//
// How a received rule enters (Xcs::insert_shared_rule): validated, dropped
// when the population already has its condition and action (local
// statistics win), otherwise inserted with numerosity 1, experience 0,
// error at least epsilon0 and fitness times `fitness_scale`, so that it must
// prove itself locally; XCS's deletion vote then restores the bound N
// (low-fitness, inexperienced newcomers are the likeliest to go). At most
// `max_taken_per_decision` rules enter per decision.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "swarm/core/swarm_fitness.hpp"
#include "swarm/core/xcs.hpp"

namespace swarm::core {

struct RuleSharingSettings {
  double publish_period = 2.0;  // s
  std::size_t rules_per_publication = 4;
  std::uint32_t min_experience = 30;
  double max_error = 50.0;  // payoff units
  std::size_t max_taken_per_decision = 4;
  double fitness_scale = 0.1;
};

inline constexpr std::size_t kMaxRulesPerPublication = 16;

// One robot's side of the public rule set.
template <class Learner>
class RuleSharer {
 public:
  using Record = typename Learner::Init;
  static constexpr std::size_t kRepeatMemory = 64;

  explicit RuleSharer(const RuleSharingSettings& settings = {}) noexcept : settings_(settings) {}

  // The rules to publish now (written to `out`, at most
  // min(out.size(), rules_per_publication, kMaxRulesPerPublication));
  // returns how many: 0 before publish_period has passed since the last
  // publication, or while the gate (1 + fit1) * fit3 is 0.
  std::size_t pick(const Learner& learner, double now, double gate,
                   std::span<Record> out) noexcept {
    if (now < next_publication_ || !(gate > 0.0))
      return 0;
    next_publication_ = now + settings_.publish_period;
    const std::size_t wanted =
        std::min({out.size(), settings_.rules_per_publication, kMaxRulesPerPublication});
    // Top `wanted` by f_j, kept sorted in a small array (insertion).
    std::array<std::uint32_t, kMaxRulesPerPublication> best{};
    std::array<double, kMaxRulesPerPublication> best_f{};
    std::size_t count = 0;
    for (std::uint32_t slot = 0; slot < learner.slot_count(); ++slot) {
      const Record r = learner.classifier(slot);
      if (r.numerosity == 0 || r.experience < settings_.min_experience ||
          r.error > settings_.max_error)
        continue;
      const std::uint64_t key = key_of(r);
      if (recently_published(key))
        continue;
      const double f =
          integrated_fitness(0.0, strength_fitness(r.prediction), 1.0, r.fitness) * gate;
      if (!(f > 0.0))
        continue;
      if (count == wanted && f <= best_f[count - 1])
        continue;
      std::size_t at = count < wanted ? count++ : count - 1;
      while (at > 0 && best_f[at - 1] < f) {
        best[at] = best[at - 1];
        best_f[at] = best_f[at - 1];
        --at;
      }
      best[at] = slot;
      best_f[at] = f;
    }
    for (std::size_t k = 0; k < count; ++k) {
      out[k] = learner.classifier(best[k]);
      remember(key_of(out[k]));
    }
    published_ += count;
    return count;
  }

  // Offers received rules to the population, at most max_taken_per_decision
  // of them (the rest are dropped: bounded influence; counted in
  // over_bound()). Returns how many were inserted.
  std::size_t take(Learner& learner, std::span<const Record> received) noexcept {
    std::size_t inserted = 0;
    const std::size_t n = std::min(received.size(), settings_.max_taken_per_decision);
    for (std::size_t k = 0; k < n; ++k) {
      const SharedRuleOutcome outcome =
          learner.insert_shared_rule(received[k], settings_.fitness_scale);
      if (outcome == SharedRuleOutcome::kInserted) {
        ++inserted;
      } else if (outcome == SharedRuleOutcome::kDuplicate) {
        ++duplicates_;
      } else {
        ++rejected_;
      }
    }
    taken_ += inserted;
    over_bound_ += received.size() - n;
    return inserted;
  }

  // The clock restarts (a new episode): the next pick may publish at once.
  void restart_schedule() noexcept { next_publication_ = 0.0; }

  std::uint64_t published() const noexcept { return published_; }
  std::uint64_t taken() const noexcept { return taken_; }
  std::uint64_t duplicates() const noexcept { return duplicates_; }
  std::uint64_t rejected() const noexcept { return rejected_; }
  // Received in a decision beyond max_taken_per_decision: not offered.
  std::uint64_t over_bound() const noexcept { return over_bound_; }

 private:
  // Condition and action folded into 64 bits (FNV-1a over the words).
  static std::uint64_t key_of(const Record& r) noexcept {
    std::uint64_t h = 1469598103934665603ULL;
    const auto mix = [&h](std::uint64_t v) {
      for (int b = 0; b < 8; ++b) {
        h ^= (v >> (8 * b)) & 0xffU;
        h *= 1099511628211ULL;
      }
    };
    for (std::size_t w = 0; w < r.condition.value.size(); ++w) {
      mix(r.condition.value[w]);
      mix(r.condition.care[w]);
    }
    mix(static_cast<std::uint64_t>(r.action));
    return h;
  }
  bool recently_published(std::uint64_t key) const noexcept {
    for (std::size_t k = 0; k < remembered_; ++k) {
      if (recent_[k] == key)
        return true;
    }
    return false;
  }
  void remember(std::uint64_t key) noexcept {
    recent_[next_recent_] = key;
    next_recent_ = (next_recent_ + 1) % kRepeatMemory;
    remembered_ = std::min(remembered_ + 1, kRepeatMemory);
  }

  RuleSharingSettings settings_;
  double next_publication_ = 0.0;
  std::array<std::uint64_t, kRepeatMemory> recent_{};
  std::size_t next_recent_ = 0;
  std::size_t remembered_ = 0;
  std::uint64_t published_ = 0;
  std::uint64_t taken_ = 0;
  std::uint64_t duplicates_ = 0;
  std::uint64_t rejected_ = 0;
  std::uint64_t over_bound_ = 0;
};

}  // namespace swarm::core
