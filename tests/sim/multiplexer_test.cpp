#include "swarm/sim/multiplexer.hpp"

#include <gtest/gtest.h>

namespace swarm::sim {
namespace {

TEST(Multiplexer, AcceptsOnlyMultiplexerLengths) {
  for (std::size_t bits : {3U, 6U, 11U, 20U, 37U, 70U}) {
    ASSERT_TRUE(Multiplexer::with_bits(bits, 1).has_value()) << bits;
  }
  for (std::size_t bits : {0U, 1U, 2U, 4U, 5U, 7U, 12U, 36U, 71U}) {
    EXPECT_FALSE(Multiplexer::with_bits(bits, 1).has_value()) << bits;
  }
}

TEST(Multiplexer, AddressSelectsTheDataBit) {
  const auto mux = *Multiplexer::with_bits(6, 1);
  // Address "10" = 2 selects data bit 2, i.e. position 2 + 2 = 4.
  EXPECT_EQ(mux.correct_action(*Multiplexer::Input::parse("100010")), 1);
  EXPECT_EQ(mux.correct_action(*Multiplexer::Input::parse("101101")), 0);
  // Address "00" selects position 2; "11" position 5.
  EXPECT_EQ(mux.correct_action(*Multiplexer::Input::parse("001000")), 1);
  EXPECT_EQ(mux.correct_action(*Multiplexer::Input::parse("110000")), 0);
  EXPECT_EQ(mux.correct_action(*Multiplexer::Input::parse("110001")), 1);
  const auto mux11 = *Multiplexer::with_bits(11, 1);
  // Address "101" = 5 selects position 3 + 5 = 8.
  EXPECT_EQ(mux11.correct_action(*Multiplexer::Input::parse("10100000100")), 1);
  EXPECT_EQ(mux11.correct_action(*Multiplexer::Input::parse("10111111011")), 0);
}

TEST(Multiplexer, ProblemsUseOnlyTheirBitsAndAreSeeded) {
  auto a = *Multiplexer::with_bits(20, 5);
  auto b = *Multiplexer::with_bits(20, 5);
  int ones = 0;
  for (int i = 0; i < 1000; ++i) {
    const auto& x = a.next_problem();
    ASSERT_EQ(x, b.next_problem());
    ASSERT_EQ(x.words[0] >> 20U, 0U);
    ASSERT_EQ(x.words[1], 0U);
    ones += a.correct_action(x);
  }
  EXPECT_NEAR(ones / 1000.0, 0.5, 0.06);
}

TEST(Multiplexer, RewardsTheCorrectActionOnly) {
  auto mux = *Multiplexer::with_bits(6, 3);
  for (int i = 0; i < 100; ++i) {
    const auto& x = mux.next_problem();
    const int right = mux.correct_action(x);
    EXPECT_EQ(mux.reward(right), Multiplexer::kCorrectReward);
    EXPECT_EQ(mux.reward(1 - right), Multiplexer::kWrongReward);
  }
}

}  // namespace
}  // namespace swarm::sim
