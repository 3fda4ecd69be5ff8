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

TEST(StrengthLcs, OnlyAllowedActionsAreChosenAndCovered) {
  auto p = mux6_parameters(4);
  p.number_of_actions = 4;
  p.epsilon_greedy = true;
  p.p_explr = 0.5;
  auto lcs = std::make_unique<Lcs>(p);
  lcs->set_action_mask(0b1000);
  const std::uint64_t coverings_before = lcs->counters().coverings;
  for (std::uint64_t x = 0; x < 400; ++x) {
    BitString<1> input;
    input.words[0] = x % 64;
    EXPECT_EQ(lcs->decide(input, x % 3 == 0 ? XcsMode::kExploit : XcsMode::kExplore), 3);
    lcs->reinforce(10.0, x % 9 == 0);
  }
  // About a quarter of the random rules advocate action 3; inputs no such
  // rule matches were covered with action 3.
  EXPECT_GE(lcs->counters().coverings, coverings_before);
}

// Two explore steps won by the same fully specific rule: it pays its bid
// each time and the second time receives brigade_share of that bid as the
// previous winner.
TEST(StrengthLcs, TheBrigadePassesItsShareOfTheBid) {
  auto p = mux6_parameters(6);
  p.p_hash = 0.0;  // fully specific random rules
  p.population_size = 6;
  p.ga_period = 1000000;
  p.brigade_share = 0.5;
  p.epsilon_greedy = true;
  p.p_explr = 0.0;  // the highest bid wins
  StrengthLcs<1, 8> lcs(p);
  BitString<1> x;
  std::size_t rule = 0;
  for (; rule < lcs.size(); ++rule) {
    x = BitString<1>{};
    for (std::size_t b = 0; b < 6; ++b)
      x.set_bit(b, lcs.condition(rule).at(b) == TernarySymbol::kOne);
    bool unique = true;
    for (std::size_t other = 0; other < lcs.size(); ++other)
      unique = unique && (other == rule || !lcs.condition(other).matches(x));
    if (unique)
      break;
  }
  ASSERT_LT(rule, lcs.size());
  const double rho = p.bid_coefficient;
  const double s0 = lcs.strength(rule);
  lcs.decide(x, XcsMode::kExplore);
  lcs.reinforce(0.0, false);
  const double s1 = s0 - rho * s0;
  EXPECT_NEAR(lcs.strength(rule), s1, 1e-9);
  lcs.decide(x, XcsMode::kExplore);
  EXPECT_NEAR(lcs.strength(rule), s1 - rho * s1 + 0.5 * rho * s1, 1e-9);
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
