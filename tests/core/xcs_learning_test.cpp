// Learning outcomes of the XCS-GD engine with fixed seeds: the 6-multiplexer
// (Wilson 1995 protocol: explore and exploit problems alternate) and a small
// multistep corridor.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <memory>

#include "swarm/core/xcs.hpp"
#include "swarm/sim/multiplexer.hpp"

namespace swarm::core {
namespace {

using Xcs6 = TernaryXcs<1, 512>;

BitString<1> one_word(const sim::Multiplexer::Input& in) {
  BitString<1> out;
  out.words[0] = in.words[0];
  return out;
}

// Exploit accuracy over the last 1000 exploit problems after `explore_problems`.
double six_multiplexer_accuracy(std::uint64_t seed, bool gradient, int explore_problems) {
  XcsParameters p;
  p.population_size = 400;
  p.condition_length = 6;
  p.seed = seed;
  p.gradient_descent = gradient;
  EXPECT_EQ(Xcs6::validate(p), std::nullopt);
  auto xcs = std::make_unique<Xcs6>(p);
  auto mux = sim::Multiplexer::with_bits(6, seed * 7919U + 1U);
  std::array<bool, 1000> window{};
  int correct = 0;
  for (int problem = 0; problem < explore_problems; ++problem) {
    const int action = xcs->decide(one_word(mux->next_problem()), XcsMode::kExplore);
    xcs->reward(mux->reward(action));
    const auto& exploit_input = mux->next_problem();
    const bool ok = xcs->decide(one_word(exploit_input), XcsMode::kExploit) ==
                    mux->correct_action(exploit_input);
    auto& slot = window[static_cast<std::size_t>(problem) % window.size()];
    correct += static_cast<int>(ok) - static_cast<int>(slot);
    slot = ok;
  }
  return correct / 1000.0;
}

TEST(XcsLearning, SixMultiplexerReaches99PercentWithin10000ExploreProblems) {
  for (const std::uint64_t seed : {1U, 2U, 3U})
    EXPECT_GE(six_multiplexer_accuracy(seed, true, 10000), 0.99) << "seed " << seed;
}

TEST(XcsLearning, SixMultiplexerWithoutGradientAlsoLearns) {
  EXPECT_GE(six_multiplexer_accuracy(4, false, 10000), 0.99);
}

// A corridor of 4 cells (one-hot inputs); action 0 moves right, action 1
// left (or stays at the left end); reaching the right end pays 1000.
TEST(XcsLearning, MultistepCorridorLearnsTheShortestPathAndDiscountedValues) {
  XcsParameters p;
  p.population_size = 200;
  p.condition_length = 4;
  p.seed = 5;
  p.p_hash = 0.0;
  p.do_action_set_subsumption = false;
  using Xcs4 = TernaryXcs<1, 256>;
  auto xcs = std::make_unique<Xcs4>(p);
  const auto cell_input = [](int cell) {
    BitString<1> in;
    in.words[0] = std::uint64_t{1} << static_cast<unsigned>(cell);
    return in;
  };
  Random start(9);
  for (int trial = 0; trial < 3000; ++trial) {
    int cell = static_cast<int>(start.below(3));
    for (int step = 0; step < 20; ++step) {
      const int action = xcs->decide(cell_input(cell), XcsMode::kExplore);
      cell = action == 0 ? cell + 1 : (cell > 0 ? cell - 1 : 0);
      const bool goal = cell == 3;
      xcs->reinforce(goal ? 1000.0 : 0.0, goal);
      if (goal)
        break;
    }
    xcs->end_trial();
  }
  // Exploit from the left end: three steps right, and PA close to
  // gamma^k * 1000 along the way.
  int cell = 0;
  int steps = 0;
  const std::array<double, 3> expected{0.71 * 0.71 * 1000.0, 0.71 * 1000.0, 1000.0};
  while (cell != 3 && steps < 10) {
    const int action = xcs->decide(cell_input(cell), XcsMode::kExploit);
    EXPECT_EQ(action, 0) << "cell " << cell;
    EXPECT_NEAR(xcs->prediction_array(0), expected[static_cast<std::size_t>(cell)], 60.0)
        << "cell " << cell;
    cell = action == 0 ? cell + 1 : (cell > 0 ? cell - 1 : 0);
    ++steps;
  }
  EXPECT_EQ(steps, 3);
}

}  // namespace
}  // namespace swarm::core

namespace swarm::core {
namespace {

// ga_runs after `problems` explore problems of the 6-multiplexer, the GA
// gate and the eq. (16) selection as given; `reward_scale` 0 makes every
// prediction 0.
std::uint64_t ga_runs_on_six_multiplexer(double gate, bool integrated, double reward_scale) {
  XcsParameters p;
  p.population_size = 400;
  p.condition_length = 6;
  p.seed = 3;
  p.p_initial = 0.0;
  p.integrated_fitness_selection = integrated;
  auto xcs = std::make_unique<Xcs6>(p);
  xcs->set_ga_gate(gate);
  auto mux = sim::Multiplexer::with_bits(6, 11);
  for (int problem = 0; problem < 2000; ++problem) {
    const int action = xcs->decide(one_word(mux->next_problem()), XcsMode::kExplore);
    xcs->reward(reward_scale * mux->reward(action));
  }
  return xcs->counters().ga_runs;
}

TEST(XcsSwarmFitness, AClosedGateStopsTheGa) {
  EXPECT_GT(ga_runs_on_six_multiplexer(1.0, false, 1.0), 100U);
  EXPECT_EQ(ga_runs_on_six_multiplexer(0.0, false, 1.0), 0U);
  EXPECT_EQ(ga_runs_on_six_multiplexer(0.0, true, 1.0), 0U);
}

TEST(XcsSwarmFitness, IntegratedSelectionNeedsAPositiveStrength) {
  // fit2 = max(p, 0): with every reward 0 no parent can be chosen.
  EXPECT_GT(ga_runs_on_six_multiplexer(1.0, false, 0.0), 100U);
  EXPECT_EQ(ga_runs_on_six_multiplexer(1.0, true, 0.0), 0U);
  EXPECT_GT(ga_runs_on_six_multiplexer(1.0, true, 1.0), 100U);
}

TEST(XcsSwarmFitness, IntegratedSelectionStillLearnsTheSixMultiplexer) {
  XcsParameters p;
  p.population_size = 400;
  p.condition_length = 6;
  p.seed = 5;
  p.integrated_fitness_selection = true;
  auto xcs = std::make_unique<Xcs6>(p);
  auto mux = sim::Multiplexer::with_bits(6, 17);
  int correct = 0;
  for (int problem = 0; problem < 10000; ++problem) {
    const int action = xcs->decide(one_word(mux->next_problem()), XcsMode::kExplore);
    xcs->reward(mux->reward(action));
    const auto& exploit_input = mux->next_problem();
    const bool ok = xcs->decide(one_word(exploit_input), XcsMode::kExploit) ==
                    mux->correct_action(exploit_input);
    if (problem >= 9000)
      correct += ok ? 1 : 0;
  }
  EXPECT_GE(correct, 950);  // of the last 1000 exploit problems
}

}  // namespace
}  // namespace swarm::core

namespace swarm::core {
namespace {

TEST(XcsActionMask, DecisionsStayWithinTheAllowedActions) {
  XcsParameters p;
  p.population_size = 400;
  p.condition_length = 6;
  p.number_of_actions = 2;
  p.seed = 8;
  auto xcs = std::make_unique<Xcs6>(p);
  auto mux = sim::Multiplexer::with_bits(6, 19);
  xcs->set_action_mask(std::uint64_t{1} << 1U);  // only action 1
  int ones = 0;
  for (int problem = 0; problem < 500; ++problem) {
    const int explore = xcs->decide(one_word(mux->next_problem()), XcsMode::kExplore);
    xcs->reward(mux->reward(explore));
    const int exploit = xcs->decide(one_word(mux->next_problem()), XcsMode::kExploit);
    ones += (explore == 1 ? 1 : 0) + (exploit == 1 ? 1 : 0);
  }
  EXPECT_EQ(ones, 1000);  // covering keeps both actions in [M]; the mask picks
  xcs->set_action_mask(~std::uint64_t{0});
  int zeros = 0;
  for (int problem = 0; problem < 200; ++problem)
    zeros += xcs->decide(one_word(mux->next_problem()), XcsMode::kExplore) == 0 ? 1 : 0;
  EXPECT_GT(zeros, 50);
}

}  // namespace
}  // namespace swarm::core
