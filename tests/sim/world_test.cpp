#include "swarm/sim/world.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace swarm::sim {
namespace {

RobotSetup robot_at(double x, double y, double theta, Vec2 goal) {
  RobotSetup r;
  r.start = {x, y, theta, 0.0, 0.0};
  r.radius = 0.2;
  r.limits.max_speed = 0.5;
  r.limits.max_acceleration = 100.0;
  r.limits.max_angular_acceleration = 100.0;
  r.goal = goal;
  r.goal_radius = 0.3;
  return r;
}

World make_world(const std::vector<RobotSetup>& robots,
                 const std::vector<MovingObstacle>& moving = {}, WorldSetup setup = {},
                 const StaticScene& scene = {}) {
  auto built = World::build(setup, scene, moving, robots);
  EXPECT_TRUE(built.world.has_value()) << built.error;
  return std::move(*built.world);
}

TEST(World, RobotDrivesStraightToItsGoalAndStops) {
  World world = make_world({robot_at(1.0, 5.0, 0.0, {6.02, 5.0})});
  const MotionCommand forward{0.5, 0.0};
  int steps = 0;
  while (!world.all_at_goal() && steps < 1000) {
    world.step(std::span(&forward, 1));
    ++steps;
  }
  ASSERT_TRUE(world.robot(0).reached_goal);
  // 0.05 m per step: after 95 steps x = 5.75, 0.27 m from the goal (radius 0.3).
  EXPECT_EQ(world.robot(0).steps, 95U);
  EXPECT_NEAR(world.robot(0).path_length, 4.75, 1e-9);
  EXPECT_EQ(world.robot(0).contacts, 0U);
  const double x = world.robot(0).state.x;
  world.step(std::span(&forward, 1));  // at the goal: it no longer moves
  EXPECT_EQ(world.robot(0).state.x, x);
}

TEST(World, WallContactPutsTheRobotBackAndCountsOncePerEpisode) {
  World world = make_world({robot_at(9.5, 5.0, 0.0, {1.0, 1.0})});
  const MotionCommand forward{0.5, 0.0};
  for (int i = 0; i < 20; ++i)
    world.step(std::span(&forward, 1));
  const auto& r = world.robot(0);
  EXPECT_EQ(r.contacts, 1U);  // pushing on for many steps is one contact
  EXPECT_TRUE(r.in_contact);
  EXPECT_LE(r.state.x + 0.2, 10.0);  // never inside the wall
  EXPECT_EQ(r.state.v, 0.0);
  const MotionCommand back{-0.5, 0.0};
  world.step(std::span(&back, 1));
  EXPECT_FALSE(world.robot(0).in_contact);
  for (int i = 0; i < 5; ++i)
    world.step(std::span(&forward, 1));
  EXPECT_EQ(world.robot(0).contacts, 2U);  // a new episode
}

TEST(World, ABlockedRobotKeepsItsTurnButNotItsMove) {
  World world = make_world({robot_at(9.52, 5.0, 0.0, {1.0, 1.0})});
  const MotionCommand forward{0.5, 0.0};
  for (int i = 0; i < 20; ++i)
    world.step(std::span(&forward, 1));
  ASSERT_TRUE(world.robot(0).in_contact);
  const double x = world.robot(0).state.x;
  const MotionCommand forward_turning{0.5, 1.0};
  world.step(std::span(&forward_turning, 1));
  const auto& r = world.robot(0);
  EXPECT_TRUE(r.in_contact);  // still pushing into the wall: no move
  EXPECT_EQ(r.state.x, x);
  EXPECT_EQ(r.state.v, 0.0);
  EXPECT_GT(r.state.theta, 0.0);  // but it turned
  EXPECT_GT(r.state.omega, 0.0);
}

TEST(World, RangeRaysStartAtTheRimAndSeeTheWalls) {
  WorldSetup setup;
  setup.sensor = RangeSensorModel::evenly_spaced(4, 10.0);
  World world = make_world({robot_at(3.0, 4.0, 0.0, {9.0, 9.0})}, {}, setup);
  RangeScan scan;
  world.sense(0, scan);
  ASSERT_EQ(scan.rays, 4U);
  EXPECT_NEAR(scan.distance[0], 7.0 - 0.2, 1e-9);  // east wall at x = 10
  EXPECT_NEAR(scan.distance[1], 6.0 - 0.2, 1e-9);  // north wall at y = 10
  EXPECT_NEAR(scan.distance[2], 3.0 - 0.2, 1e-9);  // west
  EXPECT_NEAR(scan.distance[3], 4.0 - 0.2, 1e-9);  // south
}

TEST(World, SensorsSeeObstaclesMovingObstaclesAndOtherRobots) {
  WorldSetup setup;
  setup.sensor = RangeSensorModel::evenly_spaced(4, 3.0);
  StaticScene scene;
  scene.add(Circle{{5.0, 7.0}, 0.5});  // north of the robot
  const PathPoint path[2] = {{7.0, 5.0}, {7.0, 9.0}};
  MovingObstacle mover;
  mover.path = WaypointPath::make(path, 2, 1.0, PathMode::kBackAndForth).path.value();
  mover.radius = 0.5;
  World world =
      make_world({robot_at(5.0, 5.0, 0.0, {1.0, 1.0}), robot_at(3.0, 5.0, 0.0, {1.0, 9.0})},
                 {mover}, setup, scene);
  RangeScan scan;
  world.sense(0, scan);
  EXPECT_NEAR(scan.distance[0], 2.0 - 0.5 - 0.2, 1e-9);  // mover at (7, 5)
  EXPECT_NEAR(scan.distance[1], 2.0 - 0.5 - 0.2, 1e-9);  // static circle at (5, 7)
  EXPECT_NEAR(scan.distance[2], 2.0 - 0.2 - 0.2, 1e-9);  // the other robot at (3, 5)
  EXPECT_NEAR(scan.distance[3], 3.0, 1e-9);              // nothing within range
  const MotionCommand stay[2] = {};
  for (int i = 0; i < 20; ++i)
    world.step(stay);  // 2 s: the mover is at (7, 7)
  world.sense(0, scan);
  EXPECT_NEAR(scan.distance[0], 3.0, 1e-9);
  EXPECT_NEAR(world.moving_obstacle(0).center.y, 7.0, 1e-9);
}

TEST(World, ARobotAtItsGoalIsAnObstacleForTheOthers) {
  World world =
      make_world({robot_at(5.0, 5.0, 0.0, {5.0, 5.0}), robot_at(3.0, 5.0, 0.0, {8.0, 5.0})});
  const MotionCommand commands[2] = {{0.0, 0.0}, {0.5, 0.0}};
  for (int i = 0; i < 60; ++i)
    world.step(commands);
  EXPECT_TRUE(world.robot(0).reached_goal);
  EXPECT_FALSE(world.robot(1).reached_goal);
  EXPECT_EQ(world.robot(1).contacts, 1U);
  EXPECT_EQ(world.robot(1).contacts_by_kind[static_cast<std::size_t>(ContactKind::kRobotAtGoal)],
            1U);
  EXPECT_LE(world.robot(1).state.x, 5.0 - 0.4 + 1e-9);
}

TEST(World, ContactsAreCountedByWhatWasTouched) {
  // Robot 0 stands still while a mover comes down onto it; robot 1 drives
  // into the wall; robot 2 drives into robot 3, which is still driving.
  const PathPoint path[2] = {{2.0, 8.0}, {2.0, 2.0}};
  MovingObstacle mover;
  mover.path = WaypointPath::make(path, 2, 1.0, PathMode::kBackAndForth).path.value();
  mover.radius = 0.3;
  World world =
      make_world({robot_at(2.0, 5.0, 0.0, {9.0, 1.0}), robot_at(9.5, 8.0, 0.0, {1.0, 1.0}),
                  robot_at(5.0, 2.0, 0.0, {9.0, 2.0}), robot_at(5.6, 2.0, 0.0, {9.0, 9.0})},
                 {mover});
  const MotionCommand commands[4] = {{0.0, 0.0}, {0.5, 0.0}, {0.5, 0.0}, {0.05, 0.0}};
  for (int i = 0; i < 30; ++i)
    world.step(commands);
  const auto kind = [](ContactKind k) { return static_cast<std::size_t>(k); };
  EXPECT_EQ(world.robot(0).contacts_by_kind[kind(ContactKind::kMovingObstacle)], 1U);
  EXPECT_EQ(world.robot(1).contacts_by_kind[kind(ContactKind::kStatic)], 1U);
  // (robot 3 creeps away, so robot 2 touches it again and again)
  EXPECT_GE(world.robot(2).contacts_by_kind[kind(ContactKind::kRobot)], 1U);
  EXPECT_EQ(world.robot(2).contacts_by_kind[kind(ContactKind::kRobot)], world.robot(2).contacts);
  for (std::size_t r = 0; r < 3; ++r) {
    std::uint32_t total = 0;
    for (const std::uint32_t c : world.robot(r).contacts_by_kind)
      total += c;
    EXPECT_EQ(total, world.robot(r).contacts) << "robot " << r;
  }
}

TEST(World, NoiseAndDropoutComeFromTheSeed) {
  WorldSetup setup;
  setup.sensor = RangeSensorModel::evenly_spaced(8, 3.0);
  setup.sensor.noise_std = 0.05;
  setup.sensor.dropout = 0.2;
  setup.seed = 42;
  World a = make_world({robot_at(2.0, 2.0, 0.3, {9.0, 9.0})}, {}, setup);
  World b = make_world({robot_at(2.0, 2.0, 0.3, {9.0, 9.0})}, {}, setup);
  setup.seed = 43;
  World c = make_world({robot_at(2.0, 2.0, 0.3, {9.0, 9.0})}, {}, setup);
  RangeScan sa;
  RangeScan sb;
  RangeScan sc;
  int dropped = 0;
  int differ = 0;
  for (int i = 0; i < 200; ++i) {
    a.sense(0, sa);
    b.sense(0, sb);
    c.sense(0, sc);
    for (std::size_t k = 0; k < 8; ++k) {
      ASSERT_EQ(sa.distance[k], sb.distance[k]);
      ASSERT_GE(sa.distance[k], 0.0);
      ASSERT_LE(sa.distance[k], 3.0);
      dropped += sa.dropped[k] ? 1 : 0;
      differ += sa.distance[k] != sc.distance[k] ? 1 : 0;
    }
  }
  EXPECT_NEAR(dropped / 1600.0, 0.2, 0.04);
  EXPECT_GT(differ, 1000);
}

TEST(World, BuildNamesWhatIsWrong) {
  const std::vector<RobotSetup> one = {robot_at(1.0, 1.0, 0.0, {2.0, 2.0})};
  WorldSetup setup;
  setup.width = 0.0;
  EXPECT_EQ(World::build(setup, {}, {}, one).error,
            "arena width and height must be finite and > 0");
  setup = {};
  setup.time_step = -1.0;
  EXPECT_EQ(World::build(setup, {}, {}, one).error, "time step must be finite and > 0");
  setup = {};
  setup.sensor.rays = 33;
  EXPECT_EQ(World::build(setup, {}, {}, one).error, "sensor rays must be in [1, 32]");
  EXPECT_EQ(World::build({}, {}, {}, {}).error, "a world needs 1 to 256 robots");
  auto bad = one;
  bad[0].radius = 0.0;
  EXPECT_EQ(World::build({}, {}, {}, bad).error,
            "robot 1: radius, goal radius and start pose must be finite, radii > 0");
}

}  // namespace
}  // namespace swarm::sim
