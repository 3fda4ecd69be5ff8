// Fuzzes the YAML scenario loader: any text gives a scenario or a
// "fuzz.yaml:<line>:" error, never a crash; an accepted scenario places its
// listed robots (or says why not) and, once placed, builds a world.
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

#include "swarm/core/random.hpp"
#include "swarm/sim/scenario.hpp"
#include "swarm/sim/world.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 64 * 1024)
    return 0;  // yaml-cpp guards its depth, but huge inputs only slow the search
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const auto loaded = swarm::sim::parse_scenario(text, "fuzz.yaml");
  if (loaded.scenario.has_value() == !loaded.error.empty())
    __builtin_trap();
  if (!loaded.scenario) {
    if (loaded.error.rfind("fuzz.yaml:", 0) != 0)
      __builtin_trap();
    return 0;
  }
  const swarm::sim::Scenario& scenario = *loaded.scenario;
  if (scenario.robots.empty() || scenario.robots.size() > swarm::sim::kMaxRobots ||
      scenario.step_limit == 0)
    __builtin_trap();
  swarm::core::Random rng(12345);
  const auto placed = swarm::sim::place_episode_robots(scenario, scenario.robots.size(), rng);
  if (placed.robots.empty() == placed.error.empty())
    __builtin_trap();
  if (placed.robots.empty())
    return 0;  // jitter can make a listed start unplaceable; that is reported
  if (placed.robots.size() != scenario.robots.size())
    __builtin_trap();
  // What the loader accepts, the world must accept too.
  std::vector<swarm::sim::MovingObstacle> moving;
  for (const auto& m : scenario.moving_obstacles)
    moving.push_back(m.obstacle);
  const auto world = swarm::sim::World::build(scenario.world, swarm::sim::static_scene_of(scenario),
                                              moving, placed.robots);
  if (!world.world)
    __builtin_trap();
  return 0;
}
