// Saving and loading populations: round trips, and every rejection path
// leaves the learner unchanged.
#include "swarm/core/population_codec.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <limits>
#include <memory>
#include <vector>

#include "swarm/core/crc32.hpp"
#include "swarm/core/xcs.hpp"
#include "swarm/sim/multiplexer.hpp"

namespace swarm::core {
namespace {

using Learner = TernaryXcs<1, 512>;
using WideLearner = TernaryXcs<2, 512>;

XcsParameters mux6(std::uint64_t seed) {
  XcsParameters p;
  p.population_size = 400;
  p.condition_length = 6;
  p.number_of_actions = 2;
  p.seed = seed;
  return p;
}

std::unique_ptr<Learner> trained(std::uint64_t seed, int problems) {
  auto learner = std::make_unique<Learner>(mux6(seed));
  auto env = *sim::Multiplexer::with_bits(6, seed);
  for (int i = 0; i < problems; ++i) {
    BitString<1> in;
    in.words[0] = env.next_problem().words[0];
    learner->reward(env.reward(learner->decide(in, XcsMode::kExplore)));
  }
  return learner;
}

std::vector<Learner::View> classifiers(const Learner& learner) {
  std::vector<Learner::View> out;
  learner.for_each_classifier([&](std::uint32_t, const Learner::View& v) { out.push_back(v); });
  return out;
}

void expect_same_population(const Learner& a, const Learner& b) {
  const auto ca = classifiers(a);
  const auto cb = classifiers(b);
  ASSERT_EQ(ca.size(), cb.size());
  for (std::size_t i = 0; i < ca.size(); ++i) {
    EXPECT_EQ(ca[i].condition, cb[i].condition);
    EXPECT_EQ(ca[i].action, cb[i].action);
    EXPECT_EQ(ca[i].prediction, cb[i].prediction);
    EXPECT_EQ(ca[i].error, cb[i].error);
    EXPECT_EQ(ca[i].fitness, cb[i].fitness);
    EXPECT_EQ(ca[i].numerosity, cb[i].numerosity);
    EXPECT_EQ(ca[i].experience, cb[i].experience);
    EXPECT_EQ(ca[i].time_stamp, cb[i].time_stamp);
    EXPECT_EQ(ca[i].action_set_size, cb[i].action_set_size);
  }
  EXPECT_EQ(a.time(), b.time());
}

// Rewrites the trailing CRC so that a deliberately spoiled record passes the
// checksum and reaches the field checks.
void resign(std::vector<std::uint8_t>& bytes) {
  const std::uint32_t crc = crc32(std::span(bytes).first(bytes.size() - 4));
  for (int i = 0; i < 4; ++i)
    bytes[bytes.size() - 4 + static_cast<std::size_t>(i)] =
        static_cast<std::uint8_t>(crc >> (8 * i));
}

template <typename T>
void put(std::vector<std::uint8_t>& bytes, std::size_t offset, T value) {
  std::memcpy(bytes.data() + offset, &value, sizeof value);  // little-endian host
}

// CRC-32 of save_population(trained(7, 2000)), measured on x86-64.
constexpr std::uint32_t kPinnedPopulationCrc = 0x2144df1c;

constexpr std::size_t kRecord0 = kPopulationHeaderBytes;
constexpr std::size_t kActionOffset = 16;  // after value and care words
constexpr std::size_t kPredictionOffset = 20;
constexpr std::size_t kNumerosityOffset = 44;

TEST(Crc32, MatchesTheStandardCheckValue) {
  const char* text = "123456789";
  EXPECT_EQ(crc32(std::span(reinterpret_cast<const std::uint8_t*>(text), 9)), 0xCBF43926U);
}

TEST(PopulationCodec, RoundTripKeepsEveryClassifierAndEveryDecision) {
  const auto original = trained(1, 3000);
  const auto bytes = save_population(*original);
  auto copy = std::make_unique<Learner>(mux6(99));
  const auto result = load_population(*copy, bytes);
  ASSERT_TRUE(result) << result.error;
  EXPECT_EQ(result.micro_classifiers, original->counters().micro_classifiers);
  expect_same_population(*original, *copy);
  auto original_copy = trained(1, 3000);  // decide() changes state: compare fresh twins
  for (std::uint64_t x = 0; x < 64; ++x) {
    BitString<1> in;
    in.words[0] = x;
    EXPECT_EQ(copy->decide(in, XcsMode::kExploit), original_copy->decide(in, XcsMode::kExploit));
  }
}

TEST(PopulationCodec, EverySingleByteCorruptionIsRejected) {
  const auto original = trained(2, 300);
  const auto bytes = save_population(*original);
  auto target = std::make_unique<Learner>(mux6(5));
  const auto before = save_population(*target);
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    auto spoiled = bytes;
    spoiled[i] ^= 0x5aU;
    const auto result = load_population(*target, spoiled);
    ASSERT_FALSE(result) << "byte " << i;
  }
  EXPECT_EQ(save_population(*target), before);  // unchanged
}

TEST(PopulationCodec, TruncationsAreRejectedWithAMessage) {
  const auto bytes = save_population(*trained(3, 300));
  auto target = std::make_unique<Learner>(mux6(5));
  for (std::size_t size = 0; size < bytes.size(); ++size) {
    const auto result = load_population(*target, std::span(bytes).first(size));
    ASSERT_FALSE(result) << size;
    ASSERT_NE(result.error.find("truncated"), std::string::npos) << size << ": " << result.error;
  }
  auto longer = bytes;
  longer.push_back(0);
  EXPECT_NE(load_population(*target, longer).error.find("trailing bytes"), std::string::npos);
}

TEST(PopulationCodec, NamesEachKindOfProblem) {
  const auto bytes = save_population(*trained(4, 500));
  auto target = std::make_unique<Learner>(mux6(5));
  auto expect_error = [&](std::vector<std::uint8_t> spoiled, const std::string& fragment) {
    const auto result = load_population(*target, spoiled);
    EXPECT_NE(result.error.find(fragment), std::string::npos)
        << "wanted '" << fragment << "', got '" << result.error << "'";
  };
  auto b = bytes;
  b[0] = 'X';
  expect_error(b, "bad magic");
  b = bytes;
  put<std::uint16_t>(b, 8, 7);
  expect_error(b, "unsupported format version 7");
  b = bytes;
  b[40] ^= 1U;
  expect_error(b, "checksum mismatch");
  b = bytes;
  put<std::uint32_t>(b, kRecord0 + kActionOffset, 2);
  resign(b);
  expect_error(b, "classifier 0: action 2 out of range");
  b = bytes;
  put<double>(b, kRecord0 + kPredictionOffset, std::numeric_limits<double>::quiet_NaN());
  resign(b);
  expect_error(b, "classifier 0: NaN or infinite number");
  b = bytes;
  put<std::uint32_t>(b, kRecord0 + kNumerosityOffset, 0);
  resign(b);
  expect_error(b, "classifier 0: numerosity 0");
  b = bytes;
  put<std::uint32_t>(b, kRecord0 + kNumerosityOffset, 100000);
  resign(b);
  expect_error(b, "exceed N = 400");
  b = bytes;
  put<std::uint64_t>(b, kRecord0, 0x40);  // value bit 6: outside the 6-bit condition
  resign(b);
  expect_error(b, "classifier 0: condition bits outside");
}

TEST(PopulationCodec, RefusesALearnerOfAnotherShape) {
  const auto bytes = save_population(*trained(5, 300));
  auto other_length = mux6(1);
  other_length.condition_length = 11;
  auto eleven = std::make_unique<Learner>(other_length);
  EXPECT_NE(load_population(*eleven, bytes).error.find("learner mismatch"), std::string::npos);
  auto wide = std::make_unique<WideLearner>(mux6(1));
  EXPECT_NE(load_population(*wide, bytes).error.find("classifier shape differs"),
            std::string::npos);
}

}  // namespace
}  // namespace swarm::core

namespace swarm::core {
namespace {

// The same seed and inputs give the same population bit for bit on every
// platform the project builds for (x86-64, aarch64, armhf under qemu): the
// CRC-32 of the saved population after 2,000 explore problems is pinned.
// Floating-point contraction is off project-wide, so FMA cannot differ.
TEST(PopulationCodec, LearningIsBitIdenticalAcrossPlatforms) {
  const auto bytes = save_population(*trained(7, 2000));
  EXPECT_EQ(crc32(bytes), kPinnedPopulationCrc) << std::hex << crc32(bytes);
}

}  // namespace
}  // namespace swarm::core
