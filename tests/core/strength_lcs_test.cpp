#include "swarm/core/strength_lcs.hpp"

#include <gtest/gtest.h>

#include <memory>

#include "swarm/core/classifier_system.hpp"
#include "swarm/core/xcs.hpp"
#include "swarm/sim/multiplexer.hpp"

namespace swarm::core {
namespace {

using Lcs = StrengthLcs<1, 512>;

StrengthLcsParameters mux6_parameters(std::uint64_t seed) {
  StrengthLcsParameters p;
  p.population_size = 400;
  p.condition_length = 6;
  p.number_of_actions = 2;
  p.seed = seed;
  return p;
}

BitString<1> bits(const char* text) {
  return *BitString<1>::parse(text);
}

TEST(StrengthLcs, ValidationNamesTheBadField) {
  auto p = mux6_parameters(1);
  EXPECT_FALSE(Lcs::validate(p).has_value());
  p.population_size = 600;
  EXPECT_EQ(*Lcs::validate(p), "population_size must be in [6, 512]");
  p = mux6_parameters(1);
  p.bid_coefficient = 0.0;
  EXPECT_EQ(*Lcs::validate(p), "bid_coefficient must be in (0, 1]");
  p = mux6_parameters(1);
  p.condition_length = 65;
  EXPECT_EQ(*Lcs::validate(p), "condition_length must be in [1, 64]");
}

TEST(StrengthLcs, BidIsRhoTimesStrengthTimesSpecificity) {
  Lcs lcs(mux6_parameters(3));
  for (std::size_t i = 0; i < lcs.size(); ++i) {
    const double f = static_cast<double>(lcs.condition(i).specificity()) / 6.0;
    EXPECT_DOUBLE_EQ(lcs.bid(i), 0.05 * 100.0 * f);  // eq. (1)-(2), S(0) = 100
  }
}

TEST(StrengthLcs, WinnerPaysItsBidAndCollectsTheReward) {
  auto p = mux6_parameters(5);
  p.life_tax = 0.0;
  p.ga_period = 1000000;  // no GA in this test
  Lcs lcs(p);
  const auto input = bits("010110");
  double before[512];
  for (std::size_t i = 0; i < lcs.size(); ++i)
    before[i] = lcs.strength(i);
  const std::uint64_t coverings = lcs.counters().coverings;
  lcs.decide(input, XcsMode::kExplore);
  lcs.reward(1000.0);
  int changed = 0;
  for (std::size_t i = 0; i < lcs.size(); ++i) {
    if (lcs.strength(i) == before[i])
      continue;
    ++changed;
    if (lcs.counters().coverings == coverings) {
      EXPECT_TRUE(lcs.condition(i).matches(input));
      // eq. (3): S(t+1) = S(t) + R - B with B = rho * S(t) * f.
      const double f = static_cast<double>(lcs.condition(i).specificity()) / 6.0;
      EXPECT_DOUBLE_EQ(lcs.strength(i), before[i] + 1000.0 - 0.05 * before[i] * f);
    }
  }
  EXPECT_EQ(changed, 1);  // only the winner; losing matchers keep their strength
}

TEST(StrengthLcs, NonMatchingRulesPayTheLifeTax) {
  auto p = mux6_parameters(7);
  p.life_tax = 0.1;
  p.ga_period = 1000000;
  Lcs lcs(p);
  const auto input = bits("111111");
  lcs.decide(input, XcsMode::kExplore);
  for (std::size_t i = 0; i < lcs.size(); ++i) {
    if (!lcs.condition(i).matches(input)) {
      EXPECT_DOUBLE_EQ(lcs.strength(i), 90.0);
    }
  }
}

TEST(StrengthLcs, CoveringOverwritesTheWeakestRuleWithTheInput) {
  auto p = mux6_parameters(9);
  p.p_hash = 0.0;  // fully specific random rules: most inputs match none
  p.population_size = 8;
  p.ga_period = 1000000;
  StrengthLcs<1, 8> lcs(p);
  BitString<1> input;
  bool covered = false;
  for (std::uint64_t x = 0; x < 64 && !covered; ++x) {
    input.words[0] = x;
    bool any = false;
    for (std::size_t i = 0; i < lcs.size(); ++i)
      any = any || lcs.condition(i).matches(input);
    if (any)
      continue;
    lcs.decide(input, XcsMode::kExplore);
    covered = true;
  }
  ASSERT_TRUE(covered);
  EXPECT_EQ(lcs.counters().coverings, 1U);
  int exact = 0;
  for (std::size_t i = 0; i < lcs.size(); ++i) {
    exact += lcs.condition(i) == TernaryCondition<1>::exactly(input, 6) ? 1 : 0;
  }
  EXPECT_EQ(exact, 1);
}

TEST(StrengthLcs, SameSeedSameRules) {
  Lcs a(mux6_parameters(11));
  Lcs b(mux6_parameters(11));
  auto env = *sim::Multiplexer::with_bits(6, 2);
  for (int i = 0; i < 2000; ++i) {
    BitString<1> in;
    in.words[0] = env.next_problem().words[0];
    const int action = a.decide(in, XcsMode::kExplore);
    ASSERT_EQ(action, b.decide(in, XcsMode::kExplore));
    a.reward(env.reward(action));
    b.reward(env.reward(action));
  }
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a.condition(i), b.condition(i));
    ASSERT_EQ(a.strength(i), b.strength(i));
  }
  EXPECT_GT(a.counters().ga_runs, 0U);
}

// The baseline learns something: clearly better than chance on the
// 6-multiplexer (it is not expected to reach XCS's 100%).
TEST(StrengthLcs, LearnsTheSixMultiplexerBetterThanChance) {
  Lcs lcs(mux6_parameters(13));
  auto env = *sim::Multiplexer::with_bits(6, 4);
  int correct = 0;
  constexpr int kProblems = 20000;
  constexpr int kLast = 2000;
  for (int i = 0; i < kProblems; ++i) {
    BitString<1> in;
    in.words[0] = env.next_problem().words[0];
    lcs.reward(env.reward(lcs.decide(in, XcsMode::kExplore)));
    in.words[0] = env.next_problem().words[0];
    const int action = lcs.decide(in, XcsMode::kExploit);
    if (i >= kProblems - kLast)
      correct += action == env.correct_action(env.current()) ? 1 : 0;
  }
  EXPECT_GT(static_cast<double>(correct) / kLast, 0.7);
}

}  // namespace
}  // namespace swarm::core

namespace swarm::core {
namespace {

// Both learners sit behind the same interface.
static_assert(ClassifierSystem<StrengthLcs<1, 512>>);
static_assert(ClassifierSystem<TernaryXcs<1, 512>>);

// One loop, written once against the interface, drives either learner.
template <ClassifierSystem Learner>
double mux6_exploit_accuracy(Learner& learner, int problems) {
  auto env = *sim::Multiplexer::with_bits(6, 21);
  int correct = 0;
  for (int i = 0; i < problems; ++i) {
    BitString<1> in;
    in.words[0] = env.next_problem().words[0];
    learner.reward(env.reward(learner.decide(in, XcsMode::kExplore)));
    in.words[0] = env.next_problem().words[0];
    correct += learner.decide(in, XcsMode::kExploit) == env.correct_action(env.current()) ? 1 : 0;
  }
  return static_cast<double>(correct) / problems;
}

TEST(ClassifierSystem, OneLoopDrivesBothLearners) {
  auto lcs = std::make_unique<StrengthLcs<1, 512>>(mux6_parameters(1));
  XcsParameters xp;
  xp.population_size = 400;
  xp.condition_length = 6;
  auto xcs = std::make_unique<TernaryXcs<1, 512>>(xp);
  const double lcs_accuracy = mux6_exploit_accuracy(*lcs, 6000);
  const double xcs_accuracy = mux6_exploit_accuracy(*xcs, 6000);
  EXPECT_GT(lcs_accuracy, 0.5);
  EXPECT_GT(xcs_accuracy, 0.9);  // averaged over the whole run, early errors included
  EXPECT_GT(xcs_accuracy, lcs_accuracy);
}

}  // namespace
}  // namespace swarm::core
