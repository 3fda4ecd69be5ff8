// The simulator's per-step queries allocate nothing once built: ray casts
// and disc contacts against an indexed scene, unicycle steps and moving
// obstacle positions (counting operator new/delete of tests/support).
#include <gtest/gtest.h>

#include <array>
#include <memory>
#include <span>
#include <vector>

#include "allocation_counter.hpp"
#include "swarm/core/random.hpp"
#include "swarm/sim/kinematics.hpp"
#include "swarm/sim/scene_index.hpp"
#include "swarm/sim/waypoint_path.hpp"
#include "swarm/sim/world.hpp"

namespace swarm::sim {
namespace {

TEST(SimAllocation, SceneQueriesKinematicsAndPathsAllocateNothing) {
  core::Random rng(8);
  StaticScene scene;
  for (int i = 0; i < 300; ++i) {
    const Vec2 c{rng.uniform(0.0, 50.0), rng.uniform(0.0, 50.0)};
    if (i % 2 == 0) {
      scene.add(Circle{c, rng.uniform(0.1, 1.0)});
    } else {
      scene.add(Segment{c, Vec2{c.x + rng.uniform(-2.0, 2.0), c.y + rng.uniform(-2.0, 2.0)}});
    }
  }
  auto built = SceneIndex::build(scene, 2.0);
  ASSERT_TRUE(built.index.has_value()) << built.error;
  const SceneIndex& index = *built.index;
  auto scratch = index.make_scratch();
  const PathPoint points[2] = {{1.0, 1.0}, {1.0, 9.0}};
  const auto path = WaypointPath::make(points, 2, 0.5, PathMode::kBackAndForth).path.value();
  std::array<SceneContact, 8> contacts{};
  UnicycleState robot{25.0, 25.0, 0.0, 0.0, 0.0};

  const long before = swarm::testing::heap_operations();
  double sum = 0.0;
  for (int step = 0; step < 10000; ++step) {
    for (int k = 0; k < 8; ++k) {
      const Ray ray{Vec2{robot.x, robot.y}, unit_from_angle(robot.theta + k * 0.785398), 5.0};
      if (const auto hit = index.cast(ray, scratch))
        sum += hit->distance;
    }
    sum +=
        static_cast<double>(index.contacts(Circle{Vec2{robot.x, robot.y}, 0.3}, contacts, scratch));
    robot = step_unicycle(robot, {0.3, 0.5}, UnicycleLimits{}, 0.05);
    sum += path.position_at(step * 0.05).y;
  }
  EXPECT_EQ(swarm::testing::heap_operations() - before, 0);
  EXPECT_GT(sum, 0.0);
}

}  // namespace
}  // namespace swarm::sim

namespace swarm::sim {
namespace {

TEST(SimAllocation, WorldStepsAndSensingAllocateNothing) {
  WorldSetup setup;
  setup.width = 20.0;
  setup.height = 12.0;
  setup.sensor = RangeSensorModel::evenly_spaced(8, 2.0);
  setup.sensor.noise_std = 0.01;
  setup.sensor.dropout = 0.05;
  StaticScene scene;
  scene.add(Circle{{10.0, 6.0}, 1.0});
  const PathPoint path[2] = {{5.0, 2.0}, {5.0, 10.0}};
  MovingObstacle mover;
  mover.path = WaypointPath::make(path, 2, 0.3, PathMode::kBackAndForth).path.value();
  std::vector<RobotSetup> robots(4);
  for (std::size_t i = 0; i < robots.size(); ++i) {
    robots[i].start = {1.0, 2.0 + 2.0 * static_cast<double>(i), 0.0, 0.0, 0.0};
    robots[i].goal = {18.0, 6.0};
  }
  auto built = World::build(setup, scene, std::span(&mover, 1), robots);
  ASSERT_TRUE(built.world.has_value()) << built.error;
  World& world = *built.world;
  std::array<MotionCommand, 4> commands{};
  RangeScan scan;
  const long before = swarm::testing::heap_operations();
  for (int step = 0; step < 10000; ++step) {
    for (std::size_t i = 0; i < 4; ++i) {
      world.sense(i, scan);
      // Turn away from whatever is closest ahead, else drive on.
      commands[i] = scan.distance[0] < 0.5 ? MotionCommand{0.0, 1.5} : MotionCommand{0.4, 0.0};
    }
    world.step(commands);
  }
  EXPECT_EQ(swarm::testing::heap_operations() - before, 0);
  EXPECT_GT(world.robot(0).path_length, 1.0);
}

}  // namespace
}  // namespace swarm::sim

#include "swarm/sim/baselines.hpp"
#include "swarm/sim/controller_catalogue.hpp"
#include "swarm/sim/episode_runner.hpp"
#include "swarm/sim/shared_rule_board.hpp"

namespace swarm::sim {
namespace {

// The control loop of the simulator: 40 robots (the dynamic-disc grid is
// on), moving obstacles, noisy sensors, neighbour messages and a recorded
// trace; the second episode of a runner allocates nothing.
TEST(SimAllocation, AnEpisodeOfManyRobotsAllocatesNothingAfterTheFirst) {
  WorldSetup setup;
  setup.width = 30.0;
  setup.height = 30.0;
  setup.sensor = RangeSensorModel::evenly_spaced(8, 2.0);
  setup.sensor.noise_std = 0.01;
  setup.sensor.dropout = 0.02;
  StaticScene scene;
  scene.add(Circle{{15.0, 15.0}, 2.0});
  const PathPoint path[2] = {{8.0, 4.0}, {8.0, 26.0}};
  std::array<MovingObstacle, 3> movers{};
  for (std::size_t m = 0; m < movers.size(); ++m) {
    const PathPoint shifted[2] = {{path[0].x + 6.0 * static_cast<double>(m), path[0].y},
                                  {path[1].x + 6.0 * static_cast<double>(m), path[1].y}};
    movers[m].path = WaypointPath::make(shifted, 2, 0.3, PathMode::kBackAndForth).path.value();
  }
  std::vector<RobotSetup> robots(40);
  for (std::size_t i = 0; i < robots.size(); ++i) {
    robots[i].start = {1.0, 0.7 * static_cast<double>(i) + 1.0, 0.0, 0.0, 0.0};
    robots[i].goal = {28.0, 30.0 - robots[i].start.y};
  }
  std::vector<PotentialFieldController> fields(20);
  std::vector<Bug2Controller> bugs(20);
  std::vector<RobotController*> controllers;
  for (std::size_t i = 0; i < 20; ++i) {
    controllers.push_back(&fields[i]);
    controllers.push_back(&bugs[i]);
  }
  EpisodeRunSettings settings;
  settings.step_limit = 400;
  settings.max_robots = robots.size();
  settings.record_trace = true;
  settings.trace_every = 3;
  settings.communication_range = 3.0;
  EpisodeRunner runner(settings);

  auto first = World::build(setup, scene, movers, robots);
  ASSERT_TRUE(first.world.has_value()) << first.error;
  auto second = World::build(setup, scene, movers, robots);
  ASSERT_TRUE(second.world.has_value()) << second.error;
  runner.run(*first.world, controllers);

  const long before = swarm::testing::heap_operations();
  const EpisodeOutcome outcome = runner.run(*second.world, controllers);
  EXPECT_EQ(swarm::testing::heap_operations() - before, 0);
  EXPECT_EQ(outcome.robots.size(), 40U);
  EXPECT_GT(outcome.trace.size(), 40U * 100U);
}

// The learning controllers in the control loop: after their first episode
// (where each makes its learner), whole episodes of XCS-GD robots that
// share rules and publish arrival estimates on the board, beside the LCS
// and Q-learning robots, allocate nothing: every decision (encode, reward,
// learn, fitness, leader estimate, pick and take shared rules) included.
TEST(SimAllocation, LearningRobotsSharingRulesAllocateNothingAfterTheirFirstEpisode) {
  WorldSetup setup;
  setup.sensor = RangeSensorModel::evenly_spaced(24, 2.0);
  StaticScene scene;
  scene.add(Circle{{5.0, 5.0}, 1.0});
  std::vector<RobotSetup> robots(8);
  for (std::size_t i = 0; i < robots.size(); ++i) {
    robots[i].start = {1.0, 1.0 + static_cast<double>(i), 0.0, 0.0, 0.0};
    robots[i].goal = {9.0, 9.0 - static_cast<double>(i)};
  }
  auto board = std::make_unique<SharedRuleBoard>();
  ControllerContext context;
  context.board = board.get();
  context.share_rules = true;
  std::vector<std::unique_ptr<RobotController>> owned;
  std::vector<RobotController*> controllers;
  const char* kinds[] = {"xcsgd", "xcsgd", "xcsgd", "xcs", "lcs", "lcs", "qlearn", "qlearn"};
  for (std::size_t i = 0; i < robots.size(); ++i) {
    owned.push_back(make_controller(kinds[i], 7, i, context));
    controllers.push_back(owned.back().get());
  }
  EpisodeRunSettings settings;
  settings.step_limit = 1500;
  settings.max_robots = robots.size();
  EpisodeRunner runner(settings);
  std::vector<World> worlds;
  for (int e = 0; e < 4; ++e) {
    auto built = World::build(setup, scene, {}, robots);
    ASSERT_TRUE(built.world.has_value()) << built.error;
    worlds.push_back(std::move(*built.world));
  }
  runner.run(worlds[0], controllers);
  const std::uint64_t published_before = board->published();
  const long before = swarm::testing::heap_operations();
  for (std::size_t e = 1; e < worlds.size(); ++e) {
    board->clear_estimates();
    runner.run(worlds[e], controllers);
  }
  EXPECT_EQ(swarm::testing::heap_operations() - before, 0);
  EXPECT_GT(board->published(), published_before);  // rules were shared meanwhile
}

}  // namespace
}  // namespace swarm::sim
