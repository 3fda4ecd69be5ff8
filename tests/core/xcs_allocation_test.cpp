// Proves that the XCS-GD engine allocates nothing after construction: a
// counting replacement of the global operator new/delete (this executable
// only) watches 10,000 steady-state steps on the multiplexer and on a
// multistep corridor.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <memory>
#include <new>

#include "swarm/core/xcs.hpp"
#include "swarm/sim/multiplexer.hpp"

namespace {

std::atomic<long> heap_operations{0};

void* counted_allocation(std::size_t size, std::size_t alignment) {
  heap_operations.fetch_add(1, std::memory_order_relaxed);
  if (size == 0)
    size = 1;
  void* p = alignment <= alignof(std::max_align_t)
                ? std::malloc(size)
                : std::aligned_alloc(alignment, (size + alignment - 1) / alignment * alignment);
  if (p == nullptr)
    throw std::bad_alloc();
  return p;
}

void counted_free(void* p) noexcept {
  if (p == nullptr)
    return;
  heap_operations.fetch_add(1, std::memory_order_relaxed);
  std::free(p);
}

}  // namespace

void* operator new(std::size_t size) {
  return counted_allocation(size, 0);
}
void* operator new[](std::size_t size) {
  return counted_allocation(size, 0);
}
void* operator new(std::size_t size, std::align_val_t a) {
  return counted_allocation(size, static_cast<std::size_t>(a));
}
void* operator new[](std::size_t size, std::align_val_t a) {
  return counted_allocation(size, static_cast<std::size_t>(a));
}
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  try {
    return counted_allocation(size, 0);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  try {
    return counted_allocation(size, 0);
  } catch (...) {
    return nullptr;
  }
}
void operator delete(void* p) noexcept {
  counted_free(p);
}
void operator delete[](void* p) noexcept {
  counted_free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  counted_free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  counted_free(p);
}
void operator delete(void* p, std::align_val_t) noexcept {
  counted_free(p);
}
void operator delete[](void* p, std::align_val_t) noexcept {
  counted_free(p);
}
void operator delete(void* p, std::size_t, std::align_val_t) noexcept {
  counted_free(p);
}
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept {
  counted_free(p);
}

namespace swarm::core {
namespace {

TEST(XcsAllocation, CountingHookSeesAllocations) {
  const long before = heap_operations.load();
  auto probe = std::make_unique<int>(3);
  EXPECT_EQ(*probe, 3);
  probe.reset();
  EXPECT_EQ(heap_operations.load() - before, 2);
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
  const long before = heap_operations.load();
  for (int i = 0; i < 5000; ++i)  // 10,000 steps: 5,000 explore + 5,000 exploit
    problem();
  const long after = heap_operations.load();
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
  const long before = heap_operations.load();
  run_steps(10000);
  EXPECT_GT(xcs->counters().ga_runs, 0U);
  return heap_operations.load() - before;
}

TEST(XcsAllocation, MultistepCorridorAllocatesNothing) {
  EXPECT_EQ(corridor_heap_operations(false), 0);
}

TEST(XcsAllocation, MultistepCorridorWithExploitLearningAllocatesNothing) {
  EXPECT_EQ(corridor_heap_operations(true), 0);
}

}  // namespace
}  // namespace swarm::core
