// Micro-benchmarks of core building blocks: the generator and bit-parallel
// matching of a population-sized array of conditions against one input.
#include <benchmark/benchmark.h>

#include <vector>

#include "swarm/core/random.hpp"
#include "swarm/core/ternary.hpp"

namespace {

using swarm::core::BitString;
using swarm::core::Random;
using swarm::core::TernaryCondition;

void BM_RandomNext(benchmark::State& state) {
  Random rng(1);
  for (auto _ : state)
    benchmark::DoNotOptimize(rng());
}
BENCHMARK(BM_RandomNext);

void BM_RandomBelow(benchmark::State& state) {
  Random rng(1);
  for (auto _ : state)
    benchmark::DoNotOptimize(rng.below(2000));
}
BENCHMARK(BM_RandomBelow);

// Matches N random conditions (P# = 0.33 specified per bit, 16 bits) against
// random inputs; reports conditions matched per second.
void BM_MatchPopulation(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  Random rng(2);
  std::vector<TernaryCondition<1>> conditions(n);
  for (auto& c : conditions) {
    c.care[0] = rng.bits_with_probability(0.33) & 0xffffU;
    c.value[0] = rng() & c.care[0];
  }
  BitString<1> input;
  std::size_t matched = 0;
  for (auto _ : state) {
    input.words[0] = rng() & 0xffffU;
    for (const auto& c : conditions)
      matched += c.matches(input) ? 1U : 0U;
    benchmark::DoNotOptimize(matched);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<benchmark::IterationCount>(n));
}
BENCHMARK(BM_MatchPopulation)->Arg(400)->Arg(2000);

}  // namespace
