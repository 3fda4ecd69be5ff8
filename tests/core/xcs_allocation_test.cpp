// Proves that the XCS-GD engine allocates nothing after construction: the
// counting operator new/delete of tests/support watches 10,000 steady-state
// steps on the multiplexer, a multistep corridor and Maze5.
#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "allocation_counter.hpp"
#include "swarm/core/xcs.hpp"
#include "swarm/sim/maze.hpp"
#include "swarm/sim/multiplexer.hpp"

namespace swarm::core {
namespace {

TEST(XcsAllocation, CountingHookSeesAllocations) {
  const long before = swarm::testing::heap_operations();
  auto probe = std::make_unique<int>(3);
  EXPECT_EQ(*probe, 3);
  probe.reset();
  EXPECT_EQ(swarm::testing::heap_operations() - before, 2);
}

template <int PolicySize>
long multiplexer_heap_operations(std::size_t bits, std::size_t population, int warm_up) {
  using Engine = TernaryXcs<1, 2048, PolicySize>;
  XcsParameters p;
  p.population_size = population;
  p.condition_length = bits;
  p.seed = 17;
  p.selection = PolicySize > 0 ? SelectionKind::kTournament : SelectionKind::kRouletteWheel;
  p.policy_initial_min = -1.0;
  p.policy_initial_max = 1.0;
  EXPECT_EQ(Engine::validate(p), std::nullopt);
  auto xcs = std::make_unique<Engine>(p);
  auto mux = sim::Multiplexer::with_bits(bits, 23);
  const auto one_word = [](const sim::Multiplexer::Input& in) {
    BitString<1> out;
    out.words[0] = in.words[0];
    return out;
  };
  const auto problem = [&] {
    const int action = xcs->decide(one_word(mux->next_problem()), XcsMode::kExplore);
    xcs->reward(mux->reward(action));
    xcs->decide(one_word(mux->next_problem()), XcsMode::kExploit);
  };
  for (int i = 0; i < warm_up; ++i)
    problem();
  const long before = swarm::testing::heap_operations();
  for (int i = 0; i < 5000; ++i)  // 10,000 steps: 5,000 explore + 5,000 exploit
    problem();
  const long after = swarm::testing::heap_operations();
  EXPECT_GT(xcs->counters().ga_runs, 0U);
  return after - before;
}

TEST(XcsAllocation, SixMultiplexerSteadyStateAllocatesNothing) {
  EXPECT_EQ(multiplexer_heap_operations<0>(6, 400, 2000), 0);
}

TEST(XcsAllocation, TwentyMultiplexerWithPolicyVectorsAllocatesNothing) {
  EXPECT_EQ(multiplexer_heap_operations<3>(20, 2000, 2000), 0);
}

long corridor_heap_operations(bool learn_in_exploit) {
  XcsParameters p;
  p.population_size = 300;
  p.condition_length = 8;
  p.number_of_actions = 2;
  p.seed = 3;
  p.learn_in_exploit = learn_in_exploit;
  auto xcs = std::make_unique<TernaryXcs<1, 512>>(p);
  Random start(4);
  const auto run_steps = [&](int steps) {
    int cell = 0;
    int in_trial = 0;
    int trial = 0;
    for (int s = 0; s < steps; ++s) {
      BitString<1> in;
      in.words[0] = std::uint64_t{1} << static_cast<unsigned>(cell);
      // Explore and exploit trials alternate.
      const int action = xcs->decide(in, trial % 2 == 0 ? XcsMode::kExplore : XcsMode::kExploit);
      cell = action == 0 ? cell + 1 : (cell > 0 ? cell - 1 : 0);
      ++in_trial;
      const bool goal = cell == 7;
      xcs->reinforce(goal ? 1000.0 : 0.0, goal);
      if (goal || in_trial == 50) {
        xcs->end_trial();
        cell = static_cast<int>(start.below(7));
        in_trial = 0;
        ++trial;
      }
    }
  };
  run_steps(5000);
  const long before = swarm::testing::heap_operations();
  run_steps(10000);
  EXPECT_GT(xcs->counters().ga_runs, 0U);
  return swarm::testing::heap_operations() - before;
}

TEST(XcsAllocation, MultistepCorridorAllocatesNothing) {
  EXPECT_EQ(corridor_heap_operations(false), 0);
}

TEST(XcsAllocation, MultistepCorridorWithExploitLearningAllocatesNothing) {
  EXPECT_EQ(corridor_heap_operations(true), 0);
}

}  // namespace
}  // namespace swarm::core

namespace swarm::core {
namespace {

// 10,000 steady-state maze steps (explore and exploit trials alternating,
// exploit learning as xcs_bench's maze defaults) after a warm-up.
TEST(XcsAllocation, Maze5SteadyStateAllocatesNothing) {
  auto loaded = sim::Maze::load(std::string(SWARM_MAZES_DIR) + "/maze5.txt");
  ASSERT_TRUE(loaded.maze.has_value()) << loaded.error;
  sim::MazeEnvironment env(*loaded.maze, 2, 9);
  XcsParameters p;
  p.population_size = 2000;
  p.condition_length = env.input_bits();
  p.number_of_actions = 8;
  p.learn_in_exploit = true;
  p.seed = 5;
  auto xcs = std::make_unique<TernaryXcs<1, 2048>>(p);
  long steps = 0;
  const auto run_steps = [&](long count) {
    const long until = steps + count;
    bool explore = true;
    while (steps < until) {
      env.start_trial();
      for (int s = 0; s < 50 && steps < until; ++s) {
        const int action =
            xcs->decide(env.sense(), explore ? XcsMode::kExplore : XcsMode::kExploit);
        const auto outcome = env.step(action);
        ++steps;
        xcs->reinforce(outcome.reward, outcome.reached_food);
        if (outcome.reached_food)
          break;
      }
      xcs->end_trial();
      explore = !explore;
    }
  };
  run_steps(20000);
  const long before = swarm::testing::heap_operations();
  run_steps(10000);
  EXPECT_EQ(swarm::testing::heap_operations() - before, 0);
  EXPECT_GT(xcs->counters().ga_runs, 0U);
}

}  // namespace
}  // namespace swarm::core
