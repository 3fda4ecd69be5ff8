#include "swarm/core/random.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>

namespace swarm::core {
namespace {

// Reference values from an independent implementation of SplitMix64 seeding
// and xoshiro256** (Python, arbitrary-precision integers). Pinning them
// proves the generator gives the same sequence on x86-64, aarch64 and armhf.
TEST(Random, MatchesReferenceSequenceForSeed42) {
  Random rng(42);
  EXPECT_EQ(rng(), 0x15780b2e0c2ec716ULL);
  EXPECT_EQ(rng(), 0x6104d9866d113a7eULL);
  EXPECT_EQ(rng(), 0xae17533239e499a1ULL);
}

TEST(Random, SameSeedSameSequenceAndReseedRestarts) {
  Random a(7);
  Random b(7);
  for (int i = 0; i < 1000; ++i)
    ASSERT_EQ(a(), b());
  a.reseed(7);
  Random c(7);
  for (int i = 0; i < 100; ++i)
    ASSERT_EQ(a(), c());
}

TEST(Random, DifferentSeedsDiffer) {
  Random a(1);
  Random b(2);
  int equal = 0;
  for (int i = 0; i < 100; ++i)
    equal += a() == b() ? 1 : 0;
  EXPECT_EQ(equal, 0);
}

TEST(Random, Uniform01StaysInHalfOpenUnitInterval) {
  Random rng(3);
  double sum = 0.0;
  constexpr int kDraws = 100000;
  for (int i = 0; i < kDraws; ++i) {
    const double u = rng.uniform01();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum += u;
  }
  EXPECT_NEAR(sum / kDraws, 0.5, 0.01);
}

TEST(Random, BelowIsInRangeAndUnbiased) {
  Random rng(11);
  constexpr std::uint64_t kBound = 6;
  constexpr int kDraws = 60000;
  std::array<int, kBound> counts{};
  for (int i = 0; i < kDraws; ++i) {
    const std::uint64_t k = rng.below(kBound);
    ASSERT_LT(k, kBound);
    ++counts[static_cast<std::size_t>(k)];
  }
  // Chi-square with 5 degrees of freedom; 20.5 is the 0.999 quantile.
  double chi_square = 0.0;
  const double expected = static_cast<double>(kDraws) / kBound;
  for (int count : counts)
    chi_square += (count - expected) * (count - expected) / expected;
  EXPECT_LT(chi_square, 20.5);
  EXPECT_EQ(rng.below(0), 0U);
  EXPECT_EQ(rng.below(1), 0U);
}

TEST(Random, BelowHandlesBoundsNearTheTop) {
  Random rng(5);
  const std::uint64_t bound = (std::uint64_t{1} << 63) + 12345;
  for (int i = 0; i < 1000; ++i)
    ASSERT_LT(rng.below(bound), bound);
}

TEST(Random, ChanceRespectsProbability) {
  Random rng(9);
  int hits = 0;
  constexpr int kDraws = 100000;
  for (int i = 0; i < kDraws; ++i)
    hits += rng.chance(0.25) ? 1 : 0;
  EXPECT_NEAR(static_cast<double>(hits) / kDraws, 0.25, 0.01);
  EXPECT_FALSE(rng.chance(0.0));
  EXPECT_TRUE(rng.chance(1.0));
}

TEST(Random, BitsWithProbabilitySetsTheExpectedShare) {
  Random rng(13);
  int ones = 0;
  for (int i = 0; i < 1000; ++i)
    ones += std::popcount(rng.bits_with_probability(0.33));
  EXPECT_NEAR(ones / 64000.0, 0.33, 0.01);
  EXPECT_EQ(rng.bits_with_probability(0.0), 0U);
  EXPECT_EQ(rng.bits_with_probability(1.0), ~std::uint64_t{0});
}

}  // namespace
}  // namespace swarm::core
