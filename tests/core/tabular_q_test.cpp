#include "swarm/core/tabular_q.hpp"

#include <gtest/gtest.h>

#include <memory>

#include "allocation_counter.hpp"

namespace swarm::core {
namespace {

BitString<1> state(std::uint64_t bits) {
  BitString<1> s;
  s.words[0] = bits;
  return s;
}

TabularQParameters chain_parameters() {
  TabularQParameters p;
  p.condition_length = 8;
  p.number_of_actions = 2;
  p.alpha = 0.5;
  p.gamma = 0.9;
  p.initial_q = 0.0;
  p.p_explr = 0.5;
  p.seed = 3;
  return p;
}

TEST(TabularQ, ValidationNamesTheBadField) {
  TabularQParameters p = chain_parameters();
  EXPECT_EQ(TabularQLearner<64>::validate(p), std::nullopt);
  p.alpha = 0.0;
  EXPECT_NE(TabularQLearner<64>::validate(p)->find("alpha"), std::string::npos);
  p = chain_parameters();
  p.gamma = 1.0;
  EXPECT_NE(TabularQLearner<64>::validate(p)->find("gamma"), std::string::npos);
  p = chain_parameters();
  p.number_of_actions = 9;  // more than MaxActions = 8
  EXPECT_NE(TabularQLearner<64>::validate(p)->find("number_of_actions"), std::string::npos);
  p = chain_parameters();
  p.condition_length = 65;
  EXPECT_NE(TabularQLearner<64>::validate(p)->find("condition_length"), std::string::npos);
}

// One explore step and its reward: Q moves by alpha towards the target.
TEST(TabularQ, TheUpdateIsWatkinsQLearning) {
  TabularQParameters p = chain_parameters();
  p.p_explr = 0.0;
  TabularQLearner<64> q(p);
  const int a = q.decide(state(1), XcsMode::kExplore);  // ties: action 0
  EXPECT_EQ(a, 0);
  q.reinforce(10.0, false);
  EXPECT_EQ(q.q(state(1), 0), 0.0);  // waits for the next state's max Q
  q.decide(state(2), XcsMode::kExplore);
  EXPECT_DOUBLE_EQ(q.q(state(1), 0), 0.5 * (10.0 + 0.9 * 0.0));
  q.reinforce(100.0, true);  // the trial ends: target r alone
  EXPECT_DOUBLE_EQ(q.q(state(2), 0), 50.0);
  // Now from state 1 the max of state 2 is 50.
  q.decide(state(1), XcsMode::kExplore);
  q.reinforce(10.0, false);
  q.decide(state(2), XcsMode::kExplore);
  EXPECT_DOUBLE_EQ(q.q(state(1), 0), 5.0 + 0.5 * (10.0 + 0.9 * 50.0 - 5.0));
}

// A 6-state corridor: action 1 steps right, action 0 left; the right end
// pays 100. Exploit then walks straight right from the left end.
TEST(TabularQ, LearnsACorridor) {
  TabularQLearner<64> q(chain_parameters());
  for (int trial = 0; trial < 300; ++trial) {
    std::uint64_t s = 0;
    for (int step = 0; step < 50; ++step) {
      const int a = q.decide(state(s), XcsMode::kExplore);
      s = a == 1 ? s + 1 : (s == 0 ? 0 : s - 1);
      const bool end = s == 5;
      q.reinforce(end ? 100.0 : 0.0, end);
      if (end)
        break;
    }
    q.end_trial();
  }
  std::uint64_t s = 0;
  int steps = 0;
  while (s != 5 && steps < 20) {
    s = q.decide(state(s), XcsMode::kExploit) == 1 ? s + 1 : s - 1;
    ++steps;
  }
  EXPECT_EQ(steps, 5);
  EXPECT_EQ(q.stored(), 5U);  // states 0..4 (5 ends the trial before it is looked up)
}

TEST(TabularQ, TheActionMaskIsObeyed) {
  TabularQParameters p = chain_parameters();
  p.number_of_actions = 4;
  TabularQLearner<64> q(p);
  q.set_action_mask(0b0100);
  for (int k = 0; k < 200; ++k) {
    EXPECT_EQ(q.decide(state(static_cast<std::uint64_t>(k % 7)), XcsMode::kExplore), 2);
    q.reinforce(1.0, false);
  }
  q.set_action_mask(0);  // none allowed: all are
  bool other = false;
  for (int k = 0; k < 200; ++k)
    other = other || q.decide(state(1), XcsMode::kExplore) != 2;
  EXPECT_TRUE(other);
}

TEST(TabularQ, AFullTableActsAtRandomAndCountsIt) {
  TabularQLearner<8> q(chain_parameters());  // stores at most 7
  for (std::uint64_t s = 0; s < 20; ++s) {
    q.decide(state(s), XcsMode::kExplore);
    q.reinforce(1.0, false);
  }
  EXPECT_EQ(q.stored(), 7U);
  EXPECT_EQ(q.counters().table_full, 13U);
  EXPECT_EQ(q.counters().macro_classifiers, 7U);
}

TEST(TabularQ, ExploitStoresNothing) {
  TabularQLearner<64> q(chain_parameters());
  q.decide(state(9), XcsMode::kExploit);
  EXPECT_EQ(q.stored(), 0U);
}

TEST(TabularQ, SameSeedSameChoices) {
  TabularQLearner<64> a(chain_parameters());
  TabularQLearner<64> b(chain_parameters());
  for (std::uint64_t k = 0; k < 500; ++k) {
    ASSERT_EQ(a.decide(state(k % 13), XcsMode::kExplore),
              b.decide(state(k % 13), XcsMode::kExplore));
    a.reinforce(static_cast<double>(k % 5), k % 11 == 0);
    b.reinforce(static_cast<double>(k % 5), k % 11 == 0);
  }
}

TEST(TabularQ, StepsAllocateNothing) {
  auto q = std::make_unique<TabularQLearner<1024>>(chain_parameters());
  const long before = swarm::testing::heap_operations();
  for (std::uint64_t k = 0; k < 5000; ++k) {
    q->decide(state(k % 300), XcsMode::kExplore);
    q->reinforce(1.0, k % 40 == 0);
  }
  EXPECT_EQ(swarm::testing::heap_operations() - before, 0);
}

}  // namespace
}  // namespace swarm::core
