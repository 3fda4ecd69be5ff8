// The public rule set: what a robot publishes (rate, experience, accuracy,
// eq. 16 ranking, no repeats) and how received rules enter (bounded).
#include "swarm/core/rule_sharing.hpp"

#include <gtest/gtest.h>

#include <array>
#include <memory>

namespace swarm::core {
namespace {

using Learner = TernaryXcs<1, 256>;
using Record = Learner::Init;

std::unique_ptr<Learner> learner_with(std::initializer_list<Record> rules) {
  XcsParameters p;
  p.population_size = 200;
  p.condition_length = 8;
  p.number_of_actions = 4;
  auto learner = std::make_unique<Learner>(p);
  for (const Record& r : rules)
    learner->add_classifier(r);
  return learner;
}

Record rule(std::uint64_t value, int action, double prediction, double error, double fitness,
            std::uint32_t experience) {
  Record r;
  r.condition.value[0] = value;
  r.condition.care[0] = 0xffU;
  r.action = action;
  r.prediction = prediction;
  r.error = error;
  r.fitness = fitness;
  r.experience = experience;
  return r;
}

TEST(RuleSharing, PublishesExperiencedAccurateRulesByIntegratedFitness) {
  auto learner = learner_with({
      rule(1, 0, 800.0, 5.0, 0.5, 100),    // f = 400
      rule(2, 1, 900.0, 5.0, 0.9, 100),    // f = 810: first
      rule(3, 2, 950.0, 500.0, 0.9, 100),  // inaccurate
      rule(4, 3, 990.0, 1.0, 0.9, 3),      // inexperienced
      rule(5, 0, 100.0, 1.0, 0.8, 100),    // f = 80
      rule(6, 1, -50.0, 1.0, 0.9, 100),    // fit2 = 0
  });
  RuleSharingSettings settings;
  settings.rules_per_publication = 2;
  RuleSharer<Learner> sharer(settings);
  std::array<Record, 8> out{};
  ASSERT_EQ(sharer.pick(*learner, 0.0, 1.0, out), 2U);
  EXPECT_EQ(out[0].condition.value[0], 2U);
  EXPECT_EQ(out[1].condition.value[0], 1U);
  // Not again before the period, and then not the same rules.
  EXPECT_EQ(sharer.pick(*learner, 1.0, 1.0, out), 0U);
  ASSERT_EQ(sharer.pick(*learner, 2.5, 1.0, out), 1U);
  EXPECT_EQ(out[0].condition.value[0], 5U);
  // A closed gate (robot unsafe or plan infeasible) publishes nothing.
  EXPECT_EQ(sharer.pick(*learner, 10.0, 0.0, out), 0U);
}

TEST(RuleSharing, ReceivedRulesEnterBoundedAndDuplicatesChangeNothing) {
  auto learner = learner_with({rule(1, 0, 800.0, 5.0, 0.5, 100)});
  RuleSharingSettings settings;
  settings.max_taken_per_decision = 2;
  settings.fitness_scale = 0.1;
  RuleSharer<Learner> sharer(settings);
  const std::array<Record, 3> received{rule(1, 0, 10.0, 0.0, 1.0, 500),  // duplicate
                                       rule(7, 2, 700.0, 0.0, 0.8, 500),
                                       rule(8, 3, 600.0, 0.0, 0.8, 500)};  // over the bound
  EXPECT_EQ(sharer.take(*learner, received), 1U);
  EXPECT_EQ(sharer.duplicates(), 1U);
  EXPECT_EQ(sharer.over_bound(), 1U);  // rule 8: read, not offered
  bool found_new = false;
  learner->for_each_classifier([&](std::uint32_t, const Record& r) {
    if (r.condition.value[0] == 1U) {
      EXPECT_EQ(r.prediction, 800.0);  // local statistics win
    }
    if (r.condition.value[0] == 7U) {
      found_new = true;
      EXPECT_EQ(r.experience, 0U);
      EXPECT_NEAR(r.fitness, 0.08, 1e-12);
      EXPECT_GE(r.error, learner->parameters().epsilon0);
    }
    EXPECT_NE(r.condition.value[0], 8U);
  });
  EXPECT_TRUE(found_new);
  // A bad rule is rejected, not inserted.
  const std::array<Record, 1> bad{rule(9, 7, 1.0, 0.0, 0.5, 10)};  // action 7 of 4
  EXPECT_EQ(sharer.take(*learner, bad), 0U);
  EXPECT_EQ(sharer.rejected(), 1U);
}

}  // namespace
}  // namespace swarm::core
