#include "swarm/core/ternary.hpp"

#include <gtest/gtest.h>

#include <string>

#include "swarm/core/random.hpp"

namespace swarm::core {
namespace {

using Condition1 = TernaryCondition<1>;
using Condition2 = TernaryCondition<2>;
using Input1 = BitString<1>;
using Input2 = BitString<2>;

Condition1 cond(const char* text) {
  return *Condition1::parse(text);
}
Input1 input(const char* text) {
  return *Input1::parse(text);
}

TEST(Ternary, ParseAndFormatRoundTrip) {
  const Condition1 c = cond("01#1##0");
  EXPECT_EQ(c.to_string(7), "01#1##0");
  EXPECT_EQ(c.at(0), TernarySymbol::kZero);
  EXPECT_EQ(c.at(1), TernarySymbol::kOne);
  EXPECT_EQ(c.at(2), TernarySymbol::kDontCare);
  EXPECT_EQ(c.specificity(), 4U);
  EXPECT_TRUE(c.is_canonical(7));
  EXPECT_FALSE(c.is_canonical(6));  // position 6 is specified
}

TEST(Ternary, ParseRejectsBadCharactersAndOverlongText) {
  EXPECT_FALSE(Condition1::parse("01x").has_value());
  EXPECT_FALSE(Condition1::parse(std::string(65, '#')).has_value());
  EXPECT_TRUE(Condition1::parse(std::string(64, '1')).has_value());
  EXPECT_FALSE(Input1::parse("01#").has_value());
}

TEST(Ternary, MatchesOnlyWhereCared) {
  const Condition1 c = cond("1#0");
  EXPECT_TRUE(c.matches(input("100")));
  EXPECT_TRUE(c.matches(input("110")));
  EXPECT_FALSE(c.matches(input("101")));
  EXPECT_FALSE(c.matches(input("000")));
  EXPECT_TRUE(Condition1::all_dont_care().matches(input("101")));
}

TEST(Ternary, SetKeepsValueZeroUnderDontCare) {
  Condition1 c = cond("111");
  c.set(1, TernarySymbol::kDontCare);
  EXPECT_EQ(c.to_string(3), "1#1");
  EXPECT_TRUE(c.is_canonical(3));
  EXPECT_EQ(c, cond("1#1"));  // equal words, not only equal text
  c.set(1, TernarySymbol::kZero);
  EXPECT_EQ(c, cond("101"));
}

TEST(Ternary, MoreGeneralIsAStrictSubsetWithEqualValues) {
  EXPECT_TRUE(cond("1##").is_more_general_than(cond("1#0")));
  EXPECT_TRUE(cond("###").is_more_general_than(cond("010")));
  EXPECT_FALSE(cond("1#0").is_more_general_than(cond("1#0")));  // equal: not strictly
  EXPECT_FALSE(cond("0##").is_more_general_than(cond("1#0")));  // value differs
  EXPECT_FALSE(cond("1#0").is_more_general_than(cond("1##")));  // more specific
  EXPECT_FALSE(cond("##1").is_more_general_than(cond("1#0")));
}

TEST(Ternary, ExactlyCopiesTheInputPrefix) {
  const Condition1 c = Condition1::exactly(input("10110111"), 5);
  EXPECT_EQ(c.to_string(8), "10110###");
  EXPECT_TRUE(c.matches(input("10110000")));
  EXPECT_TRUE(c.is_canonical(5));
}

TEST(Ternary, WorksAcrossWordBoundaries) {
  Input2 in;
  in.set_bit(63, true);
  in.set_bit(64, true);
  in.set_bit(100, true);
  Condition2 c;
  c.set(63, TernarySymbol::kOne);
  c.set(64, TernarySymbol::kOne);
  c.set(65, TernarySymbol::kZero);
  EXPECT_TRUE(c.matches(in));
  in.set_bit(65, true);
  EXPECT_FALSE(c.matches(in));
  EXPECT_EQ(c.specificity(), 3U);
  EXPECT_TRUE(c.is_canonical(66));
  EXPECT_FALSE(c.is_canonical(64));
  const auto mask = low_bits_mask<2>(70);
  EXPECT_EQ(mask[0], ~std::uint64_t{0});
  EXPECT_EQ(mask[1], (std::uint64_t{1} << 6) - 1);
}

// Bit-parallel matching agrees with a position-by-position definition on
// random conditions and inputs.
TEST(Ternary, MatchingAgreesWithTheSymbolDefinition) {
  Random rng(99);
  constexpr std::size_t kLength = 100;
  for (int trial = 0; trial < 2000; ++trial) {
    Condition2 c;
    Input2 in;
    for (std::size_t i = 0; i < kLength; ++i) {
      const auto pick = rng.below(10);
      c.set(i, pick < 8 ? TernarySymbol::kDontCare
                        : (pick == 8 ? TernarySymbol::kZero : TernarySymbol::kOne));
      in.set_bit(i, rng.chance(0.5));
    }
    bool expected = true;
    for (std::size_t i = 0; i < kLength; ++i) {
      const TernarySymbol s = c.at(i);
      if (s == TernarySymbol::kDontCare)
        continue;
      if ((s == TernarySymbol::kOne) != in.bit(i))
        expected = false;
    }
    ASSERT_EQ(c.matches(in), expected) << c.to_string(kLength) << " vs " << in.to_string(kLength);
  }
}

}  // namespace
}  // namespace swarm::core
