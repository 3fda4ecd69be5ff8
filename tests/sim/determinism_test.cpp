// Same seed, same trajectories: a shipped scenario run twice (noisy sensors,
// dropout, jittered starts) gives bit-identical traces, and a different seed
// a different one. Also: the dynamic-disc grid (used with many robots) sees
// exactly what testing every robot and obstacle sees.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

#include "swarm/core/random.hpp"
#include "swarm/sim/controller_catalogue.hpp"
#include "swarm/sim/episode_runner.hpp"
#include "swarm/sim/scenario.hpp"

namespace swarm::sim {
namespace {

std::vector<TracePoint> run_u_trap(std::uint64_t seed) {
  auto loaded = load_scenario_file(SWARM_SCENARIOS_DIR "/u_trap.yaml");
  EXPECT_TRUE(loaded.scenario.has_value()) << loaded.error;
  Scenario scenario = *loaded.scenario;
  scenario.world.sensor.noise_std = 0.02;
  scenario.world.sensor.dropout = 0.05;
  core::Random placement(seed);
  const auto placed = place_episode_robots(scenario, scenario.robots.size(), placement);
  EXPECT_TRUE(placed.error.empty()) << placed.error;
  WorldSetup setup = scenario.world;
  setup.seed = seed + 1000;
  std::vector<MovingObstacle> moving;
  for (const auto& m : scenario.moving_obstacles)
    moving.push_back(m.obstacle);
  auto built = World::build(setup, static_scene_of(scenario), moving, placed.robots);
  EXPECT_TRUE(built.world.has_value()) << built.error;
  std::vector<std::unique_ptr<RobotController>> owned;
  std::vector<RobotController*> controllers;
  for (std::size_t i = 0; i < placed.robots.size(); ++i) {
    owned.push_back(make_controller(i % 2 == 0 ? "apf" : "bug2", seed, i));
    controllers.push_back(owned.back().get());
  }
  EpisodeRunSettings settings;
  settings.step_limit = 600;
  settings.record_trace = true;
  EpisodeRunner runner(settings);
  const EpisodeOutcome outcome = runner.run(*built.world, controllers);
  return {outcome.trace.begin(), outcome.trace.end()};
}

bool same_bytes(const std::vector<TracePoint>& a, const std::vector<TracePoint>& b) {
  if (a.size() != b.size())
    return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i].step != b[i].step || a[i].robot != b[i].robot ||
        std::bit_cast<std::uint64_t>(a[i].x) != std::bit_cast<std::uint64_t>(b[i].x) ||
        std::bit_cast<std::uint64_t>(a[i].y) != std::bit_cast<std::uint64_t>(b[i].y) ||
        std::bit_cast<std::uint64_t>(a[i].theta) != std::bit_cast<std::uint64_t>(b[i].theta))
      return false;
  }
  return true;
}

TEST(Determinism, SameSeedGivesBitIdenticalTrajectories) {
  const auto first = run_u_trap(7);
  const auto again = run_u_trap(7);
  ASSERT_GT(first.size(), 4U * 600U);
  EXPECT_TRUE(same_bytes(first, again));
  EXPECT_FALSE(same_bytes(first, run_u_trap(8)));
}

// 48 robots (over the grid threshold) scattered among moving obstacles: each
// robot's scan equals a brute-force cast against every shape and disc.
TEST(Determinism, DynamicGridSeesWhatTestingEverythingSees) {
  WorldSetup setup;
  setup.width = 16.0;
  setup.height = 16.0;
  setup.sensor = RangeSensorModel::evenly_spaced(16, 2.5);
  StaticScene scene;
  scene.add(Circle{{8.0, 8.0}, 1.0});
  std::vector<MovingObstacle> moving(6);
  core::Random rng(3);
  for (auto& m : moving) {
    const PathPoint points[2] = {{rng.uniform(1.0, 15.0), rng.uniform(1.0, 15.0)},
                                 {rng.uniform(1.0, 15.0), rng.uniform(1.0, 15.0)}};
    m.path = WaypointPath::make(points, 2, 0.4, PathMode::kBackAndForth).path.value();
    m.radius = 0.3;
  }
  std::vector<RobotSetup> robots;
  for (int row = 0; row < 6; ++row) {
    for (int column = 0; column < 8; ++column) {
      RobotSetup r;
      r.start = {1.0 + 1.9 * column + 0.3 * (row % 2), 1.2 + 2.4 * row, 0.7 * (row + column), 0.0,
                 0.0};
      r.radius = 0.15 + 0.01 * column;
      r.goal = {15.0, 15.0};
      robots.push_back(r);
    }
  }
  auto built = World::build(setup, scene, moving, robots);
  ASSERT_TRUE(built.world.has_value()) << built.error;
  World& world = *built.world;
  std::vector<MotionCommand> commands(robots.size(), MotionCommand{0.3, 0.4});
  for (int step = 0; step < 40; ++step)
    world.step(commands);
  RangeScan scan;
  std::size_t hits_on_discs = 0;
  for (std::size_t i = 0; i < world.robot_count(); ++i) {
    world.sense(i, scan);
    const UnicycleState& s = world.robot(i).state;
    for (std::size_t k = 0; k < setup.sensor.rays; ++k) {
      const Vec2 direction{std::cos(s.theta) * std::cos(setup.sensor.angles[k]) -
                               std::sin(s.theta) * std::sin(setup.sensor.angles[k]),
                           std::sin(s.theta) * std::cos(setup.sensor.angles[k]) +
                               std::cos(s.theta) * std::sin(setup.sensor.angles[k])};
      const Ray ray{Vec2{s.x, s.y} + world.robot_setup(i).radius * direction, direction,
                    setup.sensor.max_range};
      double expected = setup.sensor.max_range;
      for (ShapeId id = 0; id < scene.size(); ++id) {
        if (const auto t = scene.ray_hit(id, ray))
          expected = std::min(expected, *t);
      }
      // The arena walls.
      const Vec2 corners[4] = {{0, 0}, {16, 0}, {16, 16}, {0, 16}};
      for (int c = 0; c < 4; ++c) {
        if (const auto t = ray_hit(ray, Segment{corners[c], corners[(c + 1) % 4]}))
          expected = std::min(expected, *t);
      }
      double discs = setup.sensor.max_range;
      for (std::size_t m = 0; m < world.moving_obstacle_count(); ++m) {
        if (const auto t = ray_hit(ray, world.moving_obstacle(m)))
          discs = std::min(discs, *t);
      }
      for (std::size_t j = 0; j < world.robot_count(); ++j) {
        if (j == i)
          continue;
        const auto& o = world.robot(j).state;
        if (const auto t = ray_hit(ray, Circle{{o.x, o.y}, world.robot_setup(j).radius}))
          discs = std::min(discs, *t);
      }
      if (discs < expected)
        ++hits_on_discs;
      expected = std::min(expected, discs);
      EXPECT_EQ(scan.distance[k], expected) << "robot " << i << " ray " << k;
    }
  }
  EXPECT_GT(hits_on_discs, 20U);  // the case exercises robot and obstacle discs
}

}  // namespace
}  // namespace swarm::sim
