// Insertion of classifiers received from other robots: validation,
// deduplication and bounded influence.
#include <gtest/gtest.h>

#include <limits>
#include <memory>

#include "swarm/core/xcs.hpp"

namespace swarm::core {
namespace {

using Learner = TernaryXcs<1, 512>;

std::unique_ptr<Learner> empty_learner() {
  XcsParameters p;
  p.population_size = 400;
  p.condition_length = 6;
  p.number_of_actions = 2;
  return std::make_unique<Learner>(p);
}

Learner::Init rule(const char* condition, int action) {
  Learner::Init init;
  init.condition = *TernaryCondition<1>::parse(condition);
  init.action = action;
  init.prediction = 1000.0;
  init.error = 0.5;
  init.fitness = 0.9;
  init.numerosity = 25;
  init.experience = 5000;
  init.action_set_size = 20.0;
  return init;
}

TEST(SharedRule, EntersWithBoundedInfluence) {
  auto learner = empty_learner();
  ASSERT_EQ(learner->insert_shared_rule(rule("01#1##", 1), 0.1), SharedRuleOutcome::kInserted);
  int seen = 0;
  learner->for_each_classifier([&](std::uint32_t, const Learner::View& v) {
    ++seen;
    EXPECT_EQ(v.condition.to_string(6), "01#1##");
    EXPECT_EQ(v.action, 1);
    EXPECT_EQ(v.prediction, 1000.0);
    EXPECT_EQ(v.numerosity, 1U);        // not 25
    EXPECT_EQ(v.experience, 0U);        // not 5000
    EXPECT_EQ(v.error, 10.0);           // raised to epsilon0
    EXPECT_DOUBLE_EQ(v.fitness, 0.09);  // scaled
  });
  EXPECT_EQ(seen, 1);
  EXPECT_EQ(learner->counters().micro_classifiers, 1U);
}

TEST(SharedRule, DuplicatesChangeNothing) {
  auto learner = empty_learner();
  auto local = rule("01#1##", 1);
  local.fitness = 0.5;
  local.numerosity = 3;
  learner->add_classifier(local);
  EXPECT_EQ(learner->insert_shared_rule(rule("01#1##", 1)), SharedRuleOutcome::kDuplicate);
  EXPECT_EQ(learner->counters().micro_classifiers, 3U);
  learner->for_each_classifier(
      [&](std::uint32_t, const Learner::View& v) { EXPECT_EQ(v.fitness, 0.5); });
  // Same condition, other action: a different rule.
  EXPECT_EQ(learner->insert_shared_rule(rule("01#1##", 0)), SharedRuleOutcome::kInserted);
}

TEST(SharedRule, RejectsEveryKindOfBadRuleWithoutChangingThePopulation) {
  auto learner = empty_learner();
  auto r = rule("01#1##", 1);
  r.condition.care[0] |= 1U << 7U;  // position 7 of a 6-bit condition
  r.condition.value[0] |= 1U << 7U;
  EXPECT_EQ(learner->insert_shared_rule(r), SharedRuleOutcome::kConditionNotCanonical);
  r = rule("01#1##", 1);
  r.condition.value[0] |= 1U << 2U;  // value under '#'
  EXPECT_EQ(learner->insert_shared_rule(r), SharedRuleOutcome::kConditionNotCanonical);
  r = rule("01#1##", 2);
  EXPECT_EQ(learner->insert_shared_rule(r), SharedRuleOutcome::kActionOutOfRange);
  r = rule("01#1##", -1);
  EXPECT_EQ(learner->insert_shared_rule(r), SharedRuleOutcome::kActionOutOfRange);
  r = rule("01#1##", 1);
  r.prediction = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(learner->insert_shared_rule(r), SharedRuleOutcome::kNonFinite);
  r = rule("01#1##", 1);
  r.error = std::numeric_limits<double>::infinity();
  EXPECT_EQ(learner->insert_shared_rule(r), SharedRuleOutcome::kNonFinite);
  r = rule("01#1##", 1);
  r.error = -1.0;
  EXPECT_EQ(learner->insert_shared_rule(r), SharedRuleOutcome::kOutOfRange);
  r = rule("01#1##", 1);
  r.fitness = 1.5;
  EXPECT_EQ(learner->insert_shared_rule(r), SharedRuleOutcome::kOutOfRange);
  EXPECT_EQ(learner->counters().micro_classifiers, 0U);
}

TEST(SharedRule, KeepsThePopulationBound) {
  auto learner = empty_learner();
  for (std::uint64_t x = 0; x < 64; ++x) {
    auto r = rule("######", static_cast<int>(x & 1U));
    r.condition = TernaryCondition<1>::exactly(BitString<1>{{x}}, 6);
    auto local = r;
    local.numerosity = 10;
    learner->add_classifier(local);  // 640 > N = 400 is reduced below
  }
  learner->delete_from_population();
  EXPECT_LE(learner->counters().micro_classifiers, 400U);
  EXPECT_EQ(learner->insert_shared_rule(rule("1#####", 1)), SharedRuleOutcome::kInserted);
  EXPECT_LE(learner->counters().micro_classifiers, 400U);
}

}  // namespace
}  // namespace swarm::core
