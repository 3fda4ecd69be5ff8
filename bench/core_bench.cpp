// Micro-benchmarks of core building blocks: the generator and bit-parallel
// matching of a population-sized array of conditions against one input.
#include <benchmark/benchmark.h>

#include <array>
#include <cmath>
#include <memory>
#include <numbers>
#include <vector>

#include "swarm/core/random.hpp"
#include "swarm/core/ternary.hpp"
#include "swarm/core/xcs.hpp"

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

namespace {

// One XCS-GD decide-and-update step (explore decide + multistep reinforce)
// with N = 2000 and a robot-like 20-bit input: states recur (a robot sees
// the same sensor patterns again and again) and 8 actions. Measured after a
// warm-up that fills the population, i.e. in steady state with GA and
// deletion running.
void BM_XcsRobotLikeStep(benchmark::State& state) {
  using Learner = swarm::core::TernaryXcs<1, 2048>;
  swarm::core::XcsParameters p;
  p.population_size = 2000;
  p.condition_length = 20;
  p.number_of_actions = 8;
  p.seed = 7;
  auto learner = std::make_unique<Learner>(p);
  Random rng(3);
  std::vector<BitString<1>> states(256);
  for (auto& s : states)
    s.words[0] = rng() & 0xfffffU;
  auto reward_of = [](const BitString<1>& s, int action) {
    return ((s.words[0] >> static_cast<unsigned>(action)) & 3U) == 3U ? 1000.0 : 0.0;
  };
  std::size_t step = 0;
  auto one_step = [&] {
    const auto& s = states[rng.index(states.size())];
    const int action = learner->decide(s, swarm::core::XcsMode::kExplore);
    const double r = reward_of(s, action);
    learner->reinforce(r, r > 0.0 || ++step % 20 == 0);
  };
  for (int i = 0; i < 50000; ++i)
    one_step();
  for (auto _ : state)
    one_step();
  state.counters["macro_classifiers"] = static_cast<double>(learner->counters().macro_classifiers);
}
BENCHMARK(BM_XcsRobotLikeStep);

}  // namespace

#include "swarm/core/learning_navigator.hpp"
#include "swarm/core/rule_sharing.hpp"

namespace {

// One full robot decision of the learning navigator (encode the scan of 24
// rays, reward the previous decision, learn, decide with the shield and
// evasion), with changing readings, in steady state after a warm-up: the
// XCS-GD navigator (N = 4000, GA gated by eq. 16), the strength LCS and
// tabular Q-learning on the same encoding. With `sharing`, also what a
// robot does for the public rule set at each decision: pick rules to
// publish (eq. 16's gate) and take up to 4 received ones. The navigator
// steers by its own map (guidance_map.hpp; the random readings change the
// map at every decision, so it plans as often as it may) unless `guidance`
// is false (the goal's bearing and the escape memory). With `movers`, the
// mover tracker's update and prediction too (mover_tracker.hpp; readings
// that come closer start tracks).
template <class Navigator, class AfterDecision>
void run_navigator_decisions(benchmark::State& state, AfterDecision after_decision,
                             bool guidance = true, bool movers = false) {
  using swarm::core::NavigationObservation;
  swarm::core::NavigatorSettings settings = swarm::core::default_navigator_settings();
  settings.guidance.enabled = guidance;
  settings.movers.enabled = movers;
  swarm::core::learner_parameters<typename Navigator::LearnerParameters>(settings).seed = 9;
  auto navigator = std::make_unique<Navigator>(settings);
  NavigationObservation o;
  o.rays = 24;
  for (std::size_t k = 0; k < o.rays; ++k) {
    o.angle[k] = 0.261799 * static_cast<double>(k);
    o.range[k] = 2.0;
  }
  o.goal_x = 5.0;
  navigator->start_episode(o);
  Random rng(5);
  auto one_decision = [&] {
    o.time += 0.5;
    for (int k = 0; k < 3; ++k)
      o.range[rng.index(o.rays)] = rng.uniform(0.1, 2.0);
    o.x += rng.uniform(-0.1, 0.1);
    o.heading = rng.uniform(-3.1, 3.1);
    o.contact = rng.chance(0.02);
    benchmark::DoNotOptimize(navigator->decide(o, swarm::core::XcsMode::kExplore));
    after_decision(*navigator, o.time, rng);
  };
  for (int i = 0; i < 50000; ++i)
    one_decision();
  for (auto _ : state)
    one_decision();
  state.counters["rules"] = static_cast<double>(navigator->learner().counters().macro_classifiers);
}

constexpr auto kNothingElse = [](auto&, double, Random&) {};

void BM_XcsNavigatorDecision(benchmark::State& state) {
  run_navigator_decisions<swarm::core::XcsNavigator<4096>>(state, kNothingElse);
}
BENCHMARK(BM_XcsNavigatorDecision);

void BM_XcsNavigatorDecisionByGoalBearing(benchmark::State& state) {
  run_navigator_decisions<swarm::core::XcsNavigator<4096>>(state, kNothingElse, false);
}
BENCHMARK(BM_XcsNavigatorDecisionByGoalBearing);

void BM_XcsNavigatorDecisionWithMovers(benchmark::State& state) {
  run_navigator_decisions<swarm::core::XcsNavigator<4096>>(state, kNothingElse, true, true);
}
BENCHMARK(BM_XcsNavigatorDecisionWithMovers);

void BM_XcsNavigatorDecisionWithRuleSharing(benchmark::State& state) {
  using Navigator = swarm::core::XcsNavigator<4096>;
  swarm::core::RuleSharer<Navigator::Learner> sharer;
  std::array<Navigator::Learner::Init, swarm::core::kMaxRulesPerPublication> out{};
  std::array<Navigator::Learner::Init, 4> received{};
  run_navigator_decisions<Navigator>(state, [&](Navigator& navigator, double now, Random& rng) {
    benchmark::DoNotOptimize(sharer.pick(navigator.learner(), now, 1.0, out));
    for (std::size_t k = 0; k < received.size(); ++k) {
      received[k] = out[k];
      BitString<1> input;
      input.words[0] = rng() & ((std::uint64_t{1} << 22) - 1);
      received[k].condition = TernaryCondition<1>::exactly(input, 22);
    }
    benchmark::DoNotOptimize(sharer.take(navigator.learner(), received));
  });
}
BENCHMARK(BM_XcsNavigatorDecisionWithRuleSharing);

void BM_StrengthLcsNavigatorDecision(benchmark::State& state) {
  run_navigator_decisions<swarm::core::StrengthLcsNavigator<4096>>(state, kNothingElse);
}
BENCHMARK(BM_StrengthLcsNavigatorDecision);

void BM_QLearningNavigatorDecision(benchmark::State& state) {
  run_navigator_decisions<swarm::core::QLearningNavigator<16384>>(state, kNothingElse);
}
BENCHMARK(BM_QLearningNavigatorDecision);

}  // namespace

#include "scan_test_world.hpp"  // tests/core: the scan world of the gate's tests
#include "swarm/core/crossing_gate.hpp"

namespace {

// The gate's benchmarks: a robot standing at (x, y, heading) while the disc
// (radius 0.25) goes to and fro across the x axis at x = 1.5 on 1.2 m at
// 0.2 m/s (a 12 s period, from y = -0.6 upwards at time 0); the tracker's
// state and the scan at every `every`-th 0.1 s step from `first` to `last`.
struct GateMoment {
  swarm::core::MoverTracker tracker;
  swarm::core::NavigationObservation observation;
};

swarm::core::MoverTrackerSettings gate_bench_movers() {
  swarm::core::MoverTrackerSettings movers;
  movers.enabled = true;
  movers.patrol = true;
  return movers;
}

std::vector<GateMoment> gate_moments(double x, double y, double heading, int first, int last,
                                     int every) {
  const swarm::core::MoverTrackerSettings movers = gate_bench_movers();
  swarm::core::test::TestWorld world;
  world.wall_x = 20.0;  // out of range
  std::vector<GateMoment> moments;
  swarm::core::MoverTracker tracker;
  for (int step = 0; step <= last; ++step) {
    const double time = 0.1 * step;
    const double phase = std::fmod(0.2 * time, 2.4);
    world.disc = std::array<double, 3>{1.5, -0.6 + (phase <= 1.2 ? phase : 2.4 - phase), 0.25};
    const swarm::core::NavigationObservation o = world.scan(x, y, heading, time);
    tracker.update(o, movers);
    if (step >= first && (step - first) % every == 0)
      moments.push_back({tracker, o});
  }
  return moments;
}

// The gate's choice at each moment in turn, its way leading to (way_x,
// way_y); the "engaged" counter is the share of choices the gate made.
void run_gate_choices(benchmark::State& state, const std::vector<GateMoment>& moments, double way_x,
                      double way_y, const swarm::core::CrossingGateSettings& gate_settings) {
  const swarm::core::MoverTrackerSettings movers = gate_bench_movers();
  constexpr std::uint64_t kAll = (std::uint64_t{1} << swarm::core::kMotionPrimitives) - 1;
  swarm::core::CrossingGate gate;
  std::size_t next = 0;
  double engaged = 0.0;
  double choices = 0.0;
  for (auto _ : state) {
    const GateMoment& m = moments[next];
    next = (next + 1) % moments.size();
    const swarm::core::GateChoice choice = gate.decide(m.observation, way_x, way_y, m.tracker,
                                                       movers, kAll, 0.5, 2.0, 0.5, gate_settings);
    benchmark::DoNotOptimize(choice);
    engaged += choice.engaged ? 1.0 : 0.0;
    choices += 1.0;
  }
  state.counters["engaged"] = choices > 0.0 ? engaged / choices : 0.0;
  // Patrollers the tracker knows at the moments (the patrol model's).
  double patrollers = 0.0;
  for (const GateMoment& m : moments) {
    for (const auto& track : m.tracker.tracks())
      patrollers += track.live && swarm::core::MoverTracker::patrols(track, movers) ? 1.0 : 0.0;
  }
  state.counters["patrollers"] = patrollers / static_cast<double>(moments.size());
}

// The crossing gate's choice (crossing_gate.hpp) for a robot standing 1.5 m
// before the patroller's lane at the origin, heading across it for (4, 0),
// at every 0.5 s of one period after the tracker knows the patrol, so the
// plan search (12 places x up to 21 waits) meets every phase. Arg 0: the
// gate as configured. Arg 1: with a clearance of 1 m (the configured one
// is 0), which no plan meets, so every wait of every place is checked;
// since session 23 the gate widens the lane by its clearance too, so each
// plan's legs are about 2 m longer than the configured gate's: the search's
// worst case for a far wider lane than the configured one, not the
// configured gate's (which this file does not measure: a lane of 9 m has
// 64 places). The "patrollers" counter says the tracker knows the patrol.
void BM_CrossingGateDecision(benchmark::State& state) {
  swarm::core::CrossingGateSettings gate_settings;
  gate_settings.enabled = true;
  if (state.range(0) == 1)
    gate_settings.clearance = 1.0;
  run_gate_choices(state, gate_moments(0.0, 0.0, 0.0, 260, 380, 5), 4.0, 0.0, gate_settings);
}
BENCHMARK(BM_CrossingGateDecision)->Arg(0)->Arg(1);

// The gate's escape in the pocket of its test (crossing_gate_test.cpp,
// NextToALaneWithNoPlanItEscapesClearOfThePatroller): a robot standing at
// (1.9, 1.0) facing +y, 0.56 m from the patroller's top turn, its way
// leading off at 50 degrees to the lane, so no plan; at every 0.1 s of the
// 2 s before the turn, when standing is not clear.
void BM_CrossingGateEscape(benchmark::State& state) {
  swarm::core::CrossingGateSettings gate_settings;
  gate_settings.enabled = true;
  const double off = 50.0 * std::numbers::pi / 180.0;
  run_gate_choices(state, gate_moments(1.9, 1.0, 0.5 * std::numbers::pi, 280, 300, 1),
                   1.9 - 4.0 * std::sin(off), 1.0 + 4.0 * std::cos(off), gate_settings);
}
BENCHMARK(BM_CrossingGateEscape);

// MoverTracker::keep_lanes_off as LearningNavigator calls it with the gate
// (the robot's map, lane_wall_clearance 0.1 m, half-cell steps), for the
// gate benchmarks' tracker once it knows the patrol (the patroller's line
// and its known lane), on a map without a wall near them: every step of
// both lines is checked, the most it does for them.
void BM_KeepLanesOff(benchmark::State& state) {
  std::vector<GateMoment> moments = gate_moments(0.0, 0.0, 0.0, 380, 380, 1);
  swarm::core::MoverTracker& tracker = moments.front().tracker;
  auto map = std::make_unique<swarm::core::GuidanceMap<>>();
  map->reset(0.0, 0.0, 4.0, 0.0, 0.2, swarm::core::GuidanceSettings{});
  map->integrate(moments.front().observation);
  const swarm::core::MoverTrackerSettings movers = gate_bench_movers();
  const swarm::core::GuidanceMap<>& walls = *map;
  for (auto _ : state) {
    tracker.keep_lanes_off([&walls](double x, double y) { return walls.lasting_within(x, y, 0.1); },
                           0.5 * walls.cell_size(), movers);
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_KeepLanesOff);

}  // namespace
