// Benchmarks of the simulator's world step: sensing (ray casting) for every
// robot, a trivial controller, kinematics and contacts. Reports robot-steps/s.
#include <benchmark/benchmark.h>

#include <array>
#include <span>
#include <vector>

#include "swarm/core/random.hpp"
#include "swarm/sim/world.hpp"

namespace {

using namespace swarm::sim;

// 4 robots with 8 rays in a 20 x 12 arena with a U-shaped trap (3 walls),
// three obstacles moving up and down inside it, and `extra` random circles.
void BM_WorldStep(benchmark::State& state) {
  const auto robots_count = static_cast<std::size_t>(state.range(0));
  const auto extra = static_cast<int>(state.range(1));
  WorldSetup setup;
  setup.width = 20.0;
  setup.height = 12.0;
  setup.sensor = RangeSensorModel::evenly_spaced(8, 2.0);
  StaticScene scene;
  scene.add(Segment{{8.0, 3.0}, {12.0, 3.0}});
  scene.add(Segment{{12.0, 3.0}, {12.0, 9.0}});
  scene.add(Segment{{8.0, 9.0}, {12.0, 9.0}});
  swarm::core::Random rng(5);
  for (int i = 0; i < extra; ++i) {
    scene.add(Circle{{rng.uniform(0.5, 19.5), rng.uniform(0.5, 11.5)}, rng.uniform(0.05, 0.2)});
  }
  std::vector<MovingObstacle> moving(3);
  for (int k = 0; k < 3; ++k) {
    const PathPoint path[2] = {{9.0 + k, 4.0}, {9.0 + k, 8.0}};
    moving[static_cast<std::size_t>(k)].path =
        WaypointPath::make(path, 2, 0.2, PathMode::kBackAndForth).path.value();
    moving[static_cast<std::size_t>(k)].radius = 0.25;
  }
  std::vector<RobotSetup> robots(robots_count);
  for (std::size_t i = 0; i < robots_count; ++i) {
    const std::size_t column = i % 6;
    const std::size_t row = i / 6;  // six robots to a row
    robots[i].start = {0.5 + 0.6 * static_cast<double>(column),
                       0.5 + 0.6 * static_cast<double>(row), 0.0, 0.0, 0.0};
    robots[i].goal = {18.0, 6.0};
    robots[i].radius = 0.15;
  }
  auto built = World::build(setup, scene, moving, robots);
  if (!built.world) {
    state.SkipWithError(built.error.c_str());
    return;
  }
  World& world = *built.world;
  std::vector<MotionCommand> commands(robots_count);
  RangeScan scan;
  for (auto _ : state) {
    for (std::size_t i = 0; i < robots_count; ++i) {
      world.sense(i, scan);
      commands[i] = scan.distance[0] < 0.4 ? MotionCommand{0.0, 1.5} : MotionCommand{0.4, 0.2};
    }
    world.step(commands);
  }
  state.counters["robot_steps_per_s"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * static_cast<double>(robots_count),
      benchmark::Counter::kIsRate);
}
BENCHMARK(BM_WorldStep)
    ->ArgNames({"robots", "obstacles"})
    ->Args({4, 0})
    ->Args({16, 100})
    ->Args({64, 1000})
    ->Args({256, 1000});

}  // namespace
