#include "swarm/sim/scenario.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <span>
#include <string>
#include <variant>
#include <vector>

#include "swarm/core/random.hpp"
#include "swarm/sim/geometry.hpp"
#include "swarm/sim/kinematics.hpp"
#include "swarm/sim/scene_index.hpp"
#include "swarm/sim/waypoint_path.hpp"
#include "swarm/sim/world.hpp"

namespace swarm::sim {
namespace {

const std::string kScenarios = SWARM_SCENARIOS_DIR;
constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

Scenario must_load(const std::string& name) {
  auto result = load_scenario_file(kScenarios + "/" + name);
  EXPECT_TRUE(result.scenario.has_value()) << result.error;
  EXPECT_TRUE(result.error.empty()) << result.error;
  return result.scenario ? std::move(*result.scenario) : Scenario{};
}

Scenario must_parse(const std::string& text, const std::string& file = "test.yaml") {
  auto result = parse_scenario(text, file);
  EXPECT_TRUE(result.scenario.has_value()) << result.error;
  return result.scenario ? std::move(*result.scenario) : Scenario{};
}

std::vector<std::string> robot_names(const Scenario& s) {
  std::vector<std::string> names;
  for (const ScenarioRobot& r : s.robots)
    names.push_back(r.name);
  return names;
}

std::vector<std::string> moving_names(const Scenario& s) {
  std::vector<std::string> names;
  for (const ScenarioMovingObstacle& m : s.moving_obstacles)
    names.push_back(m.name);
  return names;
}

// True when the polygon has a reflex vertex (turns both ways).
bool is_concave(const Polygon& p) {
  bool left = false;
  bool right = false;
  for (std::size_t i = 0; i < p.vertex_count; ++i) {
    const Segment e = p.edge(i);
    const Segment f = p.edge((i + 1) % p.vertex_count);
    const double turn = cross(e.b - e.a, f.b - f.a);
    left = left || turn > 0.0;
    right = right || turn < 0.0;
  }
  return left && right;
}

std::vector<MovingObstacle> moving_of(const Scenario& s) {
  std::vector<MovingObstacle> moving;
  for (const ScenarioMovingObstacle& m : s.moving_obstacles)
    moving.push_back(m.obstacle);
  return moving;
}

// ---------------------------------------------------------------------------
// 1. The shipped scenarios.

TEST(Scenario, EveryShippedScenarioLoadsAndBuildsAWorld) {
  std::vector<std::string> stems;
  for (const auto& entry : std::filesystem::directory_iterator(kScenarios)) {
    if (entry.path().extension() != ".yaml")
      continue;
    SCOPED_TRACE(entry.path().string());
    const auto loaded = load_scenario_file(entry.path().string());
    ASSERT_TRUE(loaded.scenario.has_value()) << loaded.error;
    EXPECT_TRUE(loaded.error.empty());
    const Scenario& s = *loaded.scenario;
    stems.push_back(entry.path().stem().string());
    EXPECT_EQ(s.name, entry.path().stem().string());
    EXPECT_FALSE(s.description.empty());
    EXPECT_FALSE(s.robots.empty());

    // The listed robots and a few spawned ones can be placed, and the world
    // accepts what the loader accepted.
    const std::size_t count = s.robots.size() + (s.spawn ? 3U : 0U);
    core::Random rng(11);
    const auto placed = place_episode_robots(s, count, rng);
    ASSERT_EQ(placed.robots.size(), count) << placed.error;
    const auto moving = moving_of(s);
    const auto world = World::build(s.world, static_scene_of(s), moving, placed.robots);
    EXPECT_TRUE(world.world.has_value()) << world.error;
  }
  for (const char* name : {"static", "dynamic", "u_trap", "narrow_channel", "concave_narrow"})
    EXPECT_NE(std::find(stems.begin(), stems.end(), name), stems.end()) << name;
}

TEST(Scenario, UTrapHasFourRobotsThreeMovingObstaclesAndAConcaveU) {
  const Scenario s = must_load("u_trap.yaml");
  EXPECT_EQ(s.name, "u_trap");
  EXPECT_EQ(robot_names(s), (std::vector<std::string>{"R1", "R2", "R3", "R4"}));
  EXPECT_EQ(moving_names(s), (std::vector<std::string>{"O1", "O2", "O3"}));
  for (const ScenarioMovingObstacle& m : s.moving_obstacles) {
    EXPECT_EQ(m.obstacle.path.mode(), PathMode::kBackAndForth) << m.name;
    EXPECT_EQ(m.obstacle.path.waypoint_count(), 2U) << m.name;
  }
  EXPECT_DOUBLE_EQ(s.moving_obstacles[1].obstacle.path.speed(), 0.35);
  ASSERT_EQ(s.obstacles.size(), 1U);
  const auto* u = std::get_if<Polygon>(&s.obstacles[0]);
  ASSERT_NE(u, nullptr);
  EXPECT_EQ(u->vertex_count, 8U);
  EXPECT_TRUE(is_concave(*u));
  EXPECT_EQ(s.step_limit, 1500U);
  EXPECT_EQ(s.world.sensor.rays, 24U);
  EXPECT_DOUBLE_EQ(s.world.sensor.max_range, 2.0);
  EXPECT_DOUBLE_EQ(s.world.width, 12.0);
  EXPECT_DOUBLE_EQ(s.world.height, 8.0);
  EXPECT_DOUBLE_EQ(s.robots[3].setup.start.y, 4.9);
  EXPECT_DOUBLE_EQ(s.robots[0].setup.goal_radius, 1.0);  // from robot_defaults
  EXPECT_DOUBLE_EQ(s.robots[0].jitter.heading, 10.0 * kDeg);
  ASSERT_TRUE(s.spawn.has_value());
  ASSERT_TRUE(s.spawn->heading.has_value());
  EXPECT_DOUBLE_EQ(*s.spawn->heading, 0.0);
}

TEST(Scenario, DynamicHasThreeMovingObstaclesOneInALoop) {
  const Scenario s = must_load("dynamic.yaml");
  EXPECT_EQ(moving_names(s), (std::vector<std::string>{"O1", "O2", "O3"}));
  EXPECT_EQ(s.moving_obstacles[0].obstacle.path.mode(), PathMode::kBackAndForth);
  EXPECT_EQ(s.moving_obstacles[2].obstacle.path.mode(), PathMode::kLoop);
  EXPECT_EQ(s.moving_obstacles[2].obstacle.path.waypoint_count(), 4U);
  EXPECT_EQ(s.obstacles.size(), 7U);
  EXPECT_EQ(s.step_limit, 1200U);
  ASSERT_TRUE(s.spawn.has_value());
  EXPECT_FALSE(s.spawn->heading.has_value());
}

TEST(Scenario, ConcaveNarrowHasRobotsR1ToR3) {
  const Scenario s = must_load("concave_narrow.yaml");
  EXPECT_EQ(robot_names(s), (std::vector<std::string>{"R1", "R2", "R3"}));
  EXPECT_TRUE(s.moving_obstacles.empty());
  EXPECT_EQ(s.obstacles.size(), 7U);
  EXPECT_NEAR(s.robots[0].setup.start.theta, 0.0, 1e-15);
}

// ---------------------------------------------------------------------------
// 2. Every key of the schema.

const char* const kFull = R"(# every key
name: full
description: every key of the schema
arena: {width: 20, height: 10}
time_step: 0.05
step_limit: 321
sensor:
  rays: 4
  angles_deg: [0, 90, 180, -90]
  max_range: 3.5
  noise_std: 0.01
  dropout: 0.05
robot_defaults:
  radius: 0.25
  goal_radius: 0.4
  max_speed: 0.6
  max_turn_rate: 1.5
  max_acceleration: 2.0
  max_angular_acceleration: 5.0
obstacles:
  - circle: {center: [5, 5], radius: 1}
  - polygon: [[8, 1], [10, 1], [10, 3], [9, 2], [8, 3]]
  - rectangle: {min: [12, 6], max: [14, 8]}
  - wall: [[16, 0], [16, 4]]
moving_obstacles:
  - {name: Loop, radius: 0.3, speed: 0.5, mode: loop, path: [[2, 8], [4, 8], [4, 9]]}
  - {radius: 0.2, speed: 0.25, mode: back_and_forth, path: [[18, 2], [18, 8]]}
  - {radius: 0.1, speed: 0, path: [[11, 9]]}
robots:
  - {name: A, start: [1, 1, 90], goal: [19, 9], jitter: {position: 0.1, heading_deg: 10}}
  - {start: [1, 3, 270], goal: [19, 7], radius: 0.3, max_speed: 0.8}
  - start: [1, 5]
    goal: [19, 5]
    goal_radius: 0.5
    max_turn_rate: 3
    max_acceleration: 1.5
    max_angular_acceleration: 4
    jitter: {position: 0.2}
  - {start: [3, 1, -180], goal: [19, 3], jitter: {heading_deg: 45}}
spawn:
  start_region: {min: [0.5, 6], max: [2.5, 9.5]}
  goal: [19, 1]
  heading_deg: 540
  radius: 0.15
  max_speed: 0.7
)";

TEST(Scenario, ParsesEveryKeyOfTheSchema) {
  const Scenario s = must_parse(kFull);
  EXPECT_EQ(s.name, "full");
  EXPECT_EQ(s.description, "every key of the schema");
  EXPECT_DOUBLE_EQ(s.world.width, 20.0);
  EXPECT_DOUBLE_EQ(s.world.height, 10.0);
  EXPECT_DOUBLE_EQ(s.world.time_step, 0.05);
  EXPECT_EQ(s.step_limit, 321U);

  const RangeSensorModel& sensor = s.world.sensor;
  EXPECT_EQ(sensor.rays, 4U);
  EXPECT_DOUBLE_EQ(sensor.angles[0], 0.0);
  EXPECT_DOUBLE_EQ(sensor.angles[1], kPi / 2.0);
  EXPECT_DOUBLE_EQ(sensor.angles[2], kPi);
  EXPECT_DOUBLE_EQ(sensor.angles[3], -kPi / 2.0);
  EXPECT_DOUBLE_EQ(sensor.max_range, 3.5);
  EXPECT_DOUBLE_EQ(sensor.noise_std, 0.01);
  EXPECT_DOUBLE_EQ(sensor.dropout, 0.05);

  ASSERT_EQ(s.obstacles.size(), 4U);
  const auto* circle = std::get_if<Circle>(&s.obstacles[0]);
  ASSERT_NE(circle, nullptr);
  EXPECT_EQ(circle->center, (Vec2{5.0, 5.0}));
  EXPECT_DOUBLE_EQ(circle->radius, 1.0);
  const auto* concave = std::get_if<Polygon>(&s.obstacles[1]);
  ASSERT_NE(concave, nullptr);
  ASSERT_EQ(concave->vertex_count, 5U);
  EXPECT_EQ(concave->vertices[3], (Vec2{9.0, 2.0}));
  EXPECT_TRUE(is_concave(*concave));
  const auto* rectangle = std::get_if<Polygon>(&s.obstacles[2]);
  ASSERT_NE(rectangle, nullptr);
  ASSERT_EQ(rectangle->vertex_count, 4U);
  const std::vector<Vec2> corners(rectangle->points().begin(), rectangle->points().end());
  EXPECT_EQ(corners, (std::vector<Vec2>{{12.0, 6.0}, {14.0, 6.0}, {14.0, 8.0}, {12.0, 8.0}}));
  const auto* wall = std::get_if<Segment>(&s.obstacles[3]);
  ASSERT_NE(wall, nullptr);
  EXPECT_EQ(wall->a, (Vec2{16.0, 0.0}));
  EXPECT_EQ(wall->b, (Vec2{16.0, 4.0}));

  ASSERT_EQ(s.moving_obstacles.size(), 3U);
  EXPECT_EQ(moving_names(s), (std::vector<std::string>{"Loop", "O2", "O3"}));
  const WaypointPath& loop = s.moving_obstacles[0].obstacle.path;
  EXPECT_EQ(loop.mode(), PathMode::kLoop);
  EXPECT_EQ(loop.waypoint_count(), 3U);
  EXPECT_EQ(loop.waypoint(2), (PathPoint{4.0, 9.0}));
  EXPECT_DOUBLE_EQ(loop.speed(), 0.5);
  EXPECT_DOUBLE_EQ(s.moving_obstacles[0].obstacle.radius, 0.3);
  EXPECT_EQ(s.moving_obstacles[1].obstacle.path.mode(), PathMode::kBackAndForth);
  EXPECT_EQ(s.moving_obstacles[2].obstacle.path.mode(), PathMode::kBackAndForth);  // default
  EXPECT_EQ(s.moving_obstacles[2].obstacle.path.waypoint_count(), 1U);
  EXPECT_DOUBLE_EQ(s.moving_obstacles[2].obstacle.path.speed(), 0.0);

  ASSERT_EQ(s.robots.size(), 4U);
  EXPECT_EQ(robot_names(s), (std::vector<std::string>{"A", "R2", "R3", "R4"}));
  const ScenarioRobot& a = s.robots[0];
  EXPECT_DOUBLE_EQ(a.setup.start.x, 1.0);
  EXPECT_DOUBLE_EQ(a.setup.start.y, 1.0);
  EXPECT_DOUBLE_EQ(a.setup.start.theta, kPi / 2.0);
  EXPECT_EQ(a.setup.goal, (Vec2{19.0, 9.0}));
  EXPECT_DOUBLE_EQ(a.jitter.position, 0.1);
  EXPECT_DOUBLE_EQ(a.jitter.heading, 10.0 * kDeg);
  // robot_defaults, all of them.
  EXPECT_DOUBLE_EQ(a.setup.radius, 0.25);
  EXPECT_DOUBLE_EQ(a.setup.goal_radius, 0.4);
  EXPECT_DOUBLE_EQ(a.setup.limits.max_speed, 0.6);
  EXPECT_DOUBLE_EQ(a.setup.limits.max_turn_rate, 1.5);
  EXPECT_DOUBLE_EQ(a.setup.limits.max_acceleration, 2.0);
  EXPECT_DOUBLE_EQ(a.setup.limits.max_angular_acceleration, 5.0);

  const ScenarioRobot& r2 = s.robots[1];
  EXPECT_NEAR(r2.setup.start.theta, -kPi / 2.0, 1e-12);  // 270 deg wrapped
  EXPECT_DOUBLE_EQ(r2.setup.radius, 0.3);                // override
  EXPECT_DOUBLE_EQ(r2.setup.limits.max_speed, 0.8);      // override
  EXPECT_DOUBLE_EQ(r2.setup.goal_radius, 0.4);           // default
  EXPECT_DOUBLE_EQ(r2.setup.limits.max_turn_rate, 1.5);  // default
  EXPECT_DOUBLE_EQ(r2.jitter.position, 0.0);
  EXPECT_DOUBLE_EQ(r2.jitter.heading, 0.0);

  const ScenarioRobot& r3 = s.robots[2];
  EXPECT_DOUBLE_EQ(r3.setup.start.theta, 0.0);  // [x, y] without heading
  EXPECT_DOUBLE_EQ(r3.setup.radius, 0.25);
  EXPECT_DOUBLE_EQ(r3.setup.goal_radius, 0.5);
  EXPECT_DOUBLE_EQ(r3.setup.limits.max_speed, 0.6);
  EXPECT_DOUBLE_EQ(r3.setup.limits.max_turn_rate, 3.0);
  EXPECT_DOUBLE_EQ(r3.setup.limits.max_acceleration, 1.5);
  EXPECT_DOUBLE_EQ(r3.setup.limits.max_angular_acceleration, 4.0);
  EXPECT_DOUBLE_EQ(r3.jitter.position, 0.2);
  EXPECT_DOUBLE_EQ(r3.jitter.heading, 0.0);

  const ScenarioRobot& r4 = s.robots[3];
  EXPECT_DOUBLE_EQ(r4.setup.start.theta, kPi);  // -180 deg is pi in (-pi, pi]
  EXPECT_DOUBLE_EQ(r4.jitter.position, 0.0);
  EXPECT_DOUBLE_EQ(r4.jitter.heading, kPi / 4.0);

  ASSERT_TRUE(s.spawn.has_value());
  const RobotSpawn& sp = *s.spawn;
  EXPECT_EQ(sp.start_region.min, (Vec2{0.5, 6.0}));
  EXPECT_EQ(sp.start_region.max, (Vec2{2.5, 9.5}));
  EXPECT_EQ(sp.goal_region.min, (Vec2{19.0, 1.0}));  // a goal is a point region
  EXPECT_EQ(sp.goal_region.max, (Vec2{19.0, 1.0}));
  ASSERT_TRUE(sp.heading.has_value());
  EXPECT_NEAR(*sp.heading, kPi, 1e-12);  // 540 deg wrapped
  EXPECT_GT(*sp.heading, -kPi);
  EXPECT_DOUBLE_EQ(sp.prototype.radius, 0.15);           // override
  EXPECT_DOUBLE_EQ(sp.prototype.limits.max_speed, 0.7);  // override
  EXPECT_DOUBLE_EQ(sp.prototype.goal_radius, 0.4);       // default
  EXPECT_DOUBLE_EQ(sp.prototype.limits.max_turn_rate, 1.5);
}

TEST(Scenario, AppliesBuiltInDefaultsAndNamesTheScenarioAfterTheFile) {
  const Scenario s = must_parse(R"(arena: {width: 6, height: 4}
step_limit: 7
robots:
  - {start: [1, 1], goal: [5, 3]}
spawn:
  start_region: {min: [0.5, 0.5], max: [2, 3.5]}
  goal_region: {min: [4, 0.5], max: [5.5, 3.5]}
)",
                                "some/dir.d/my_scenario.yaml");
  EXPECT_EQ(s.name, "my_scenario");
  EXPECT_TRUE(s.description.empty());
  EXPECT_DOUBLE_EQ(s.world.time_step, 0.1);
  EXPECT_EQ(s.world.sensor.rays, 8U);
  EXPECT_DOUBLE_EQ(s.world.sensor.max_range, 2.0);
  EXPECT_DOUBLE_EQ(s.world.sensor.angles[2], kPi / 2.0);  // evenly spaced
  EXPECT_DOUBLE_EQ(s.world.sensor.noise_std, 0.0);
  EXPECT_DOUBLE_EQ(s.world.sensor.dropout, 0.0);
  EXPECT_TRUE(s.obstacles.empty());
  EXPECT_TRUE(s.moving_obstacles.empty());
  ASSERT_EQ(s.robots.size(), 1U);
  const RobotSetup defaults;
  EXPECT_DOUBLE_EQ(s.robots[0].setup.radius, defaults.radius);
  EXPECT_DOUBLE_EQ(s.robots[0].setup.goal_radius, defaults.goal_radius);
  EXPECT_DOUBLE_EQ(s.robots[0].setup.limits.max_speed, defaults.limits.max_speed);
  ASSERT_TRUE(s.spawn.has_value());
  EXPECT_FALSE(s.spawn->heading.has_value());
  EXPECT_EQ(s.spawn->goal_region.min, (Vec2{4.0, 0.5}));
  EXPECT_EQ(s.spawn->goal_region.max, (Vec2{5.5, 3.5}));
}

TEST(Scenario, AcceptsQuotedNumbersAPlusSignAndBorderTouchingObstacles) {
  const Scenario s = must_parse(R"(arena: {width: "6", height: +4}
step_limit: 7
obstacles:
  - rectangle: {min: [0, 0], max: [1, 4]}
  - circle: {center: [6, 2], radius: 0.5}
robots:
  - {start: [3, 2], goal: [5, 3]}
)");
  EXPECT_DOUBLE_EQ(s.world.width, 6.0);
  EXPECT_DOUBLE_EQ(s.world.height, 4.0);
  EXPECT_EQ(s.obstacles.size(), 2U);
}

// ---------------------------------------------------------------------------
// 3. Malformed files: "<file>:<line>: ..." naming the problem, no scenario.

struct BadCase {
  const char* label;
  std::string yaml;
  int line;
  std::vector<std::string> words;
};

// Lines 1 to 3.
const std::string kHead = "name: t\narena: {width: 10, height: 8}\nstep_limit: 100\n";
// Two lines: "robots:" and one robot at (1, 1).
const std::string kRobot = "robots:\n  - {start: [1, 1, 0], goal: [9, 7]}\n";

std::string polygon_of(std::size_t n) {
  std::string list = "[";
  for (std::size_t k = 0; k < n; ++k) {
    const double a = 2.0 * kPi * static_cast<double>(k) / static_cast<double>(n);
    list += (k ? ", [" : "[") + std::to_string(5.0 + 2.0 * std::cos(a)) + ", " +
            std::to_string(4.0 + 2.0 * std::sin(a)) + "]";
  }
  return list + "]";
}

std::string many_moving(std::size_t n) {
  std::string list = "moving_obstacles:\n";
  for (std::size_t k = 0; k < n; ++k)
    list += "  - {radius: 0.1, speed: 0.1, path: [[5, 5]]}\n";
  return list;
}

std::vector<BadCase> bad_cases() {
  const std::string spawn_ok_start = "spawn:\n  start_region: {min: [1, 2], max: [3, 4]}\n";
  return {
      {"yaml syntax",
       "name: t\narena: {width: 10, height: 8}\nstep_limit: 100: 5\n" + kRobot,
       3,
       {"YAML", "illegal map value"}},
      {"empty file", "", 1, {"empty"}},
      {"only a comment", "# nothing here\n", 1, {"empty"}},
      {"top level is a list", "- a\n- b\n", 1, {"scenario must be a map"}},
      {"top level is a scalar", "hello\n", 1, {"scenario must be a map"}},
      {"unknown top-level key",
       kHead + "step_limt: 5\n" + kRobot,
       4,
       {"unknown key 'step_limt'", "step_limit"}},
      {"duplicate top-level key",
       "name: t\nname: u\n" + kHead.substr(8) + kRobot,
       2,
       {"duplicate key 'name'"}},
      {"unknown key in a robot",
       kHead + kRobot + "  - {start: [3, 1, 0], goal: [9, 7], speed: 1}\n",
       6,
       {"robot 2", "unknown key 'speed'", "max_speed"}},
      {"missing arena", "name: t\nstep_limit: 100\n" + kRobot, 1, {"missing arena"}},
      {"arena without height",
       "name: t\narena: {width: 10}\nstep_limit: 100\n" + kRobot,
       2,
       {"arena needs width and height"}},
      {"missing step_limit",
       "name: t\narena: {width: 10, height: 8}\n" + kRobot,
       1,
       {"missing step_limit"}},
      {"missing robots", kHead, 1, {"missing robots"}},
      {"empty robots list", kHead + "robots: []\n", 4, {"robots must be a list of 1 to 256"}},
      {"robots not a list",
       kHead + "robots: {start: [1, 1], goal: [9, 7]}\n",
       4,
       {"robots must be a list"}},
      {"not a number",
       kHead + "time_step: abc\n" + kRobot,
       4,
       {"time_step must be a finite number", "'abc'"}},
      {"nan", kHead + "time_step: .nan\n" + kRobot, 4, {"time_step must be a finite number"}},
      {"plain nan",
       kHead + "time_step: nan\n" + kRobot,
       4,
       {"time_step must be a finite number", "'nan'"}},
      {"inf",
       "name: t\narena: {width: .inf, height: 8}\nstep_limit: 100\n" + kRobot,
       2,
       {"arena width must be a finite number", "'.inf'"}},
      {"minus inf",
       kHead + "robot_defaults: {radius: -.inf}\n" + kRobot,
       4,
       {"robot_defaults radius must be a finite number"}},
      {"out of double range",
       kHead + "time_step: 1e999\n" + kRobot,
       4,
       {"time_step must be a finite number"}},
      {"plus then minus",
       kHead + "time_step: +-0.1\n" + kRobot,
       4,
       {"time_step must be a finite number", "'+-0.1'"}},
      {"trailing junk",
       kHead + "robots:\n  - {start: [1.5m, 1, 0], goal: [9, 7]}\n",
       5,
       {"robot 1 start x must be a finite number", "'1.5m'"}},
      {"empty value", kHead + "time_step:\n" + kRobot, 4, {"time_step has no value"}},
      {"null value",
       kHead + "robots:\n  - {start: [1, 1], goal: ~}\n",
       5,
       {"robot 1: goal has no value"}},
      {"number is a list", kHead + "time_step: [1]\n" + kRobot, 4, {"time_step must be a number"}},
      {"negative circle radius",
       kHead + "obstacles:\n  - circle: {center: [5, 5], radius: -1}\n" + kRobot,
       5,
       {"obstacle 1 radius must be > 0"}},
      {"zero circle radius",
       kHead + "obstacles:\n  - circle: {center: [5, 5], radius: 0}\n" + kRobot,
       5,
       {"obstacle 1 radius must be > 0"}},
      {"zero robot radius",
       kHead + "robot_defaults: {radius: 0}\n" + kRobot,
       4,
       {"robot_defaults radius must be in"}},
      {"negative robot radius",
       kHead + "robots:\n  - {start: [1, 1], goal: [9, 7], radius: -0.2}\n",
       5,
       {"robot 1 radius must be in"}},
      {"arena width 0",
       "name: t\narena: {width: 0, height: 8}\nstep_limit: 100\n" + kRobot,
       2,
       {"arena width must be in", "not 0"}},
      {"rays 0", kHead + "sensor: {rays: 0}\n" + kRobot, 4, {"sensor rays must be in [1, 32]"}},
      {"rays 33",
       kHead + "sensor: {rays: 33}\n" + kRobot,
       4,
       {"sensor rays must be in [1, 32]", "33"}},
      {"angles count",
       kHead + "sensor:\n  rays: 3\n  angles_deg: [0, 90]\n" + kRobot,
       6,
       {"angles_deg must be a list of 3 angles"}},
      {"dropout 1.5",
       kHead + "sensor: {dropout: 1.5}\n" + kRobot,
       4,
       {"sensor dropout must be in [0, 1]", "1.5"}},
      {"unknown sensor key",
       kHead + "sensor:\n  rays: 4\n  range: 3\n" + kRobot,
       6,
       {"sensor: unknown key 'range'"}},
      {"polygon with 2 points",
       kHead + "obstacles:\n  - polygon: [[1, 1], [2, 2]]\n" + kRobot,
       5,
       {"obstacle 1 polygon needs 3 to 32 points, has 2"}},
      {"bow-tie polygon",
       kHead + "obstacles:\n  - circle: {center: [8, 2], radius: 0.5}\n" +
           "  - polygon: [[4, 4], [7, 7], [7, 4], [4, 6]]\n" + kRobot,
       6,
       {"obstacle 2 polygon", "edges 1 and 3 cross", "simple"}},
      {"polygon with 33 vertices",
       kHead + "obstacles:\n  - polygon: " + polygon_of(33) + "\n" + kRobot,
       5,
       {"needs 3 to 32 points, has 33"}},
      {"rectangle min above max",
       kHead + "obstacles:\n  - rectangle: {min: [5, 5], max: [4, 6]}\n" + kRobot,
       5,
       {"obstacle 1 rectangle", "min must not exceed max"}},
      {"flat rectangle",
       kHead + "obstacles:\n  - rectangle: {min: [4, 5], max: [6, 5]}\n" + kRobot,
       5,
       {"rectangle must have an area"}},
      {"wall with 3 points",
       kHead + "obstacles:\n  - wall: [[1, 1], [2, 2], [3, 3]]\n" + kRobot,
       5,
       {"obstacle 1 wall", "has 3"}},
      {"obstacle of two kinds",
       kHead + "obstacles:\n  - circle: {center: [5, 5], radius: 1}\n    wall: [[1, 1], [2, 2]]\n" +
           kRobot,
       5,
       {"exactly one of circle, polygon, rectangle, wall"}},
      {"unknown obstacle kind",
       kHead + "obstacles:\n  - square: {min: [1, 1], max: [2, 2]}\n" + kRobot,
       5,
       {"obstacle 1: unknown key 'square'"}},
      {"obstacle outside the arena",
       kHead + "obstacles:\n  - circle: {center: [50, 50], radius: 1}\n" + kRobot,
       5,
       {"obstacle 1 lies outside the arena"}},
      {"moving obstacle mode zigzag",
       kHead +
           "moving_obstacles:\n  - radius: 0.3\n    speed: 0.2\n    mode: zigzag\n"
           "    path: [[5, 5], [6, 5]]\n" +
           kRobot,
       7,
       {"moving obstacle 1 mode", "'zigzag'", "back_and_forth", "loop"}},
      {"moving obstacle without speed",
       kHead + "moving_obstacles:\n  - {radius: 0.3, path: [[5, 5], [6, 5]]}\n" + kRobot,
       5,
       {"moving obstacle 1 needs radius, speed and path"}},
      {"moving path leaves the arena",
       kHead +
           "moving_obstacles:\n  - radius: 0.3\n    speed: 0.2\n    path:\n      - [5, 5]\n"
           "      - [12, 5]\n" +
           kRobot,
       9,
       {"moving obstacle 1 path leaves the arena", "point 2"}},
      {"robot starts outside",
       kHead + "robots:\n  - {start: [11, 1, 0], goal: [9, 7]}\n",
       5,
       {"robot 1 starts outside the arena"}},
      {"goal outside",
       kHead + kRobot + "  - start: [3, 1, 0]\n    goal: [9, 9]\n",
       7,
       {"robot 2 goal is outside the arena"}},
      {"start on the border",
       kHead + "robots:\n  - {start: [0.1, 4], goal: [9, 7]}\n",
       5,
       {"robot 1 start overlaps the arena border"}},
      {"start overlaps an obstacle",
       kHead +
           "obstacles:\n  - wall: [[0, 5], [5, 5]]\n  - circle: {center: [1.5, 1], radius: 0.5}\n" +
           kRobot,
       8,
       {"robot 1 start overlaps obstacle 2"}},
      {"start overlaps a moving obstacle",
       kHead + "moving_obstacles:\n  - {name: Bob, radius: 0.3, speed: 0.2, path: [[1.3, 1.3]]}\n" +
           kRobot,
       7,
       {"robot 1 start overlaps moving obstacle Bob"}},
      {"two robots overlap",
       kHead + kRobot + "  - {name: B, start: [1.3, 1], goal: [9, 6]}\n",
       6,
       {"robot 2 start overlaps robot R1"}},
      {"spawn with goal and goal_region",
       kHead + kRobot + spawn_ok_start +
           "  goal: [9, 7]\n  goal_region: {min: [8, 6], max: [9, 7]}\n",
       9,
       {"spawn has both goal and goal_region"}},
      {"spawn without a goal",
       kHead + kRobot + spawn_ok_start,
       7,
       {"spawn needs one of goal", "goal_region"}},
      {"spawn start region outside the arena",
       kHead + kRobot + "spawn:\n  goal: [9, 7]\n  start_region: {min: [1, 2], max: [3, 9]}\n",
       8,
       {"spawn start_region must lie in the arena"}},
      {"spawn goal region outside the arena",
       kHead + kRobot + spawn_ok_start + "  goal_region: {min: [8, 6], max: [11, 7]}\n",
       8,
       {"spawn goal_region must lie in the arena"}},
      {"spawn goal outside the arena",
       kHead + kRobot + spawn_ok_start + "  goal: [9, -1]\n",
       8,
       {"spawn goal is outside the arena"}},
      {"spawn region min above max",
       kHead + kRobot + "spawn:\n  start_region: {min: [3, 2], max: [1, 4]}\n  goal: [9, 7]\n",
       7,
       {"spawn start_region: min must not exceed max"}},
      {"65 moving obstacles", kHead + many_moving(65) + kRobot, 5, {"at most 64 moving obstacles"}},
      {"step_limit 0",
       "name: t\narena: {width: 10, height: 8}\nstep_limit: 0\n" + kRobot,
       3,
       {"step_limit must be in [1, 100000000]", "not 0"}},
      {"step_limit -5 quoted",
       "name: t\narena: {width: 10, height: 8}\nstep_limit: \"-5\"\n" + kRobot,
       3,
       {"step_limit must be a whole number", "'-5'"}},
      {"step_limit -5",
       "name: t\narena: {width: 10, height: 8}\nstep_limit: -5\n" + kRobot,
       3,
       {"step_limit must be a whole number", "'-5'"}},
      {"step_limit 1.5",
       "name: t\narena: {width: 10, height: 8}\nstep_limit: 1.5\n" + kRobot,
       3,
       {"step_limit must be a whole number"}},
      {"arena too large for the scene grid",
       "name: t\narena: {width: 10000, height: 10000}\nstep_limit: 100\n" + kRobot,
       2,
       {"scene grid"}},
  };
}

TEST(Scenario, RejectsMalformedFilesNamingFileLineAndProblem) {
  for (const BadCase& c : bad_cases()) {
    SCOPED_TRACE(c.label);
    const auto result = parse_scenario(c.yaml, "bad.yaml");
    EXPECT_FALSE(result.scenario.has_value());
    const std::string prefix = "bad.yaml:" + std::to_string(c.line) + ": ";
    EXPECT_EQ(result.error.substr(0, prefix.size()), prefix) << result.error;
    for (const std::string& word : c.words)
      EXPECT_NE(result.error.find(word), std::string::npos) << result.error;
  }
}

TEST(Scenario, BoundsTheWorkOfIndexingTheObstacles) {
  // Each full-arena rectangle is in every one of the ~4 M cells of the scene
  // grid; the third makes too many entries for the scene index.
  const std::string robots = "robots:\n  - {start: [0.5, 0.5], goal: [3.5, 3.5]}\n";
  std::string yaml = "arena: {width: 4000, height: 4000}\nstep_limit: 10\nobstacles:\n";
  for (int k = 0; k < 5; ++k)
    yaml += "  - rectangle: {min: [1, 1], max: [3999, 3999]}\n";  // lines 4 to 8
  const auto five = parse_scenario(yaml + robots, "big.yaml");
  EXPECT_FALSE(five.scenario.has_value());
  EXPECT_EQ(five.error.rfind("big.yaml:6: obstacles 1 to 3 cover too much", 0), 0U) << five.error;
  // Many small obstacles are fine.
  std::string small = "arena: {width: 400, height: 400}\nstep_limit: 10\nobstacles:\n";
  for (int k = 0; k < 500; ++k) {
    const std::string x = std::to_string(10 + (k % 25) * 15);
    const std::string y = std::to_string(10 + (k / 25) * 15);
    small.append("  - rectangle: {min: [").append(x).append(", ").append(y);
    small.append("], max: [").append(x).append(".5, ").append(y).append(".5]}\n");
  }
  const auto many = parse_scenario(small + robots, "small.yaml");
  ASSERT_TRUE(many.scenario.has_value()) << many.error;
  EXPECT_EQ(many.scenario->obstacles.size(), 500U);
}

// ---------------------------------------------------------------------------
// 4. Files.

TEST(Scenario, MissingFileIsLineZero) {
  const std::string path = kScenarios + "/no-such-scenario.yaml";
  const auto result = load_scenario_file(path);
  EXPECT_FALSE(result.scenario.has_value());
  EXPECT_EQ(result.error, path + ":0: cannot open the file");
}

TEST(Scenario, FileErrorsCarryThePath) {
  const auto dir = std::filesystem::temp_directory_path() / "swarm_scenario_test";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "typo.yaml").string();
  {
    std::FILE* f = std::fopen(path.c_str(), "wb");
    ASSERT_NE(f, nullptr);
    const std::string text = kHead + "step_limt: 5\n" + kRobot;
    std::fwrite(text.data(), 1, text.size(), f);
    std::fclose(f);
  }
  const auto result = load_scenario_file(path);
  EXPECT_FALSE(result.scenario.has_value());
  EXPECT_EQ(result.error.rfind(path + ":4: scenario: unknown key 'step_limt'", 0), 0U)
      << result.error;
  std::filesystem::remove_all(dir);
}

// ---------------------------------------------------------------------------
// 5. Robots of an episode.

bool inside(const Aabb& box, Vec2 p) {
  return p.x >= box.min.x && p.x <= box.max.x && p.y >= box.min.y && p.y <= box.max.y;
}

// No start overlaps the border, an obstacle (static, or moving at t = 0) or
// another start.
void expect_free_starts(const Scenario& s, const std::vector<RobotSetup>& robots) {
  const StaticScene scene = static_scene_of(s);
  for (std::size_t i = 0; i < robots.size(); ++i) {
    SCOPED_TRACE("robot " + std::to_string(i + 1));
    const Circle disc{{robots[i].start.x, robots[i].start.y}, robots[i].radius};
    EXPECT_GE(disc.center.x - disc.radius, 0.0);
    EXPECT_GE(disc.center.y - disc.radius, 0.0);
    EXPECT_LE(disc.center.x + disc.radius, s.world.width);
    EXPECT_LE(disc.center.y + disc.radius, s.world.height);
    for (ShapeId id = 0; id < scene.size(); ++id)
      EXPECT_FALSE(scene.disc_contact(id, disc).has_value()) << "obstacle " << id + 1;
    for (const ScenarioMovingObstacle& m : s.moving_obstacles) {
      const PathPoint p = m.obstacle.path.position_at(0.0);
      EXPECT_FALSE(disc_contact(disc, Circle{{p.x, p.y}, m.obstacle.radius})) << m.name;
    }
    for (std::size_t j = 0; j < i; ++j) {
      const double gap = length(Vec2{robots[j].start.x, robots[j].start.y} - disc.center);
      EXPECT_GT(gap, robots[j].radius + disc.radius) << "robot " << j + 1;
    }
  }
}

TEST(Scenario, PlacementIsSeededAndJitterStaysInItsBounds) {
  const Scenario s = must_load("static.yaml");
  const std::size_t n = s.robots.size();
  core::Random a(7);
  core::Random b(7);
  const auto first = place_episode_robots(s, n, a);
  const auto again = place_episode_robots(s, n, b);
  ASSERT_EQ(first.robots.size(), n) << first.error;
  ASSERT_EQ(again.robots.size(), n) << again.error;
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT_EQ(first.robots[i].start.x, again.robots[i].start.x);
    EXPECT_EQ(first.robots[i].start.y, again.robots[i].start.y);
    EXPECT_EQ(first.robots[i].start.theta, again.robots[i].start.theta);
  }
  core::Random c(8);
  const auto other = place_episode_robots(s, n, c);
  ASSERT_EQ(other.robots.size(), n) << other.error;
  EXPECT_NE(first.robots[0].start.x, other.robots[0].start.x);
  EXPECT_NE(first.robots[1].start.theta, other.robots[1].start.theta);

  // Over many episodes every start stays within +-position and +-heading of
  // its nominal one, and the jitter is used (not always the nominal start).
  double largest_offset = 0.0;
  double largest_turn = 0.0;
  for (std::uint64_t seed = 1; seed <= 200; ++seed) {
    core::Random rng(seed);
    const auto placed = place_episode_robots(s, n, rng);
    ASSERT_EQ(placed.robots.size(), n) << placed.error;
    for (std::size_t i = 0; i < n; ++i) {
      const ScenarioRobot& listed = s.robots[i];
      const RobotSetup& r = placed.robots[i];
      const double dx = std::abs(r.start.x - listed.setup.start.x);
      const double dy = std::abs(r.start.y - listed.setup.start.y);
      const double turn = std::abs(wrap_angle(r.start.theta - listed.setup.start.theta));
      EXPECT_LE(dx, listed.jitter.position);
      EXPECT_LE(dy, listed.jitter.position);
      EXPECT_LE(turn, listed.jitter.heading + 1e-12);
      largest_offset = std::max({largest_offset, dx, dy});
      largest_turn = std::max(largest_turn, turn);
      EXPECT_EQ(r.goal, listed.setup.goal);
      EXPECT_EQ(r.radius, listed.setup.radius);
    }
    expect_free_starts(s, placed.robots);
  }
  EXPECT_GT(largest_offset, 0.09);
  EXPECT_GT(largest_turn, 9.0 * kDeg);
}

TEST(Scenario, RobotsWithoutJitterStartExactlyWhereListed) {
  const Scenario s = must_parse(kFull);
  core::Random rng(3);
  const auto placed = place_episode_robots(s, s.robots.size(), rng);
  ASSERT_EQ(placed.robots.size(), s.robots.size()) << placed.error;
  EXPECT_EQ(placed.robots[1].start.x, s.robots[1].setup.start.x);
  EXPECT_EQ(placed.robots[1].start.y, s.robots[1].setup.start.y);
  EXPECT_EQ(placed.robots[1].start.theta, s.robots[1].setup.start.theta);
  EXPECT_EQ(placed.robots[1].radius, 0.3);
  EXPECT_EQ(placed.robots[3].start.x, s.robots[3].setup.start.x);  // heading jitter only
}

TEST(Scenario, ExtraRobotsComeFromTheSpawnRegion) {
  for (const char* file : {"u_trap.yaml", "dynamic.yaml"}) {
    SCOPED_TRACE(file);
    const Scenario s = must_load(file);
    ASSERT_TRUE(s.spawn.has_value());
    const std::size_t count = std::string(file) == "u_trap.yaml" ? 30 : 10;
    for (std::uint64_t seed = 1; seed <= 5; ++seed) {
      core::Random rng(seed);
      const auto placed = place_episode_robots(s, count, rng);
      ASSERT_EQ(placed.robots.size(), count) << placed.error;
      EXPECT_TRUE(placed.error.empty());
      for (std::size_t i = s.robots.size(); i < count; ++i) {
        const RobotSetup& r = placed.robots[i];
        EXPECT_TRUE(inside(s.spawn->start_region, {r.start.x, r.start.y})) << i;
        EXPECT_TRUE(inside(s.spawn->goal_region, r.goal)) << i;
        EXPECT_EQ(r.radius, s.spawn->prototype.radius);
        if (s.spawn->heading) {
          EXPECT_EQ(r.start.theta, *s.spawn->heading);
        } else {
          EXPECT_GT(r.start.theta, -kPi);
          EXPECT_LE(r.start.theta, kPi);
        }
      }
      expect_free_starts(s, placed.robots);
    }
  }
  // Spawned goals differ from robot to robot inside a goal region.
  const Scenario s = must_load("dynamic.yaml");
  core::Random rng(5);
  const auto placed = place_episode_robots(s, 6, rng);
  ASSERT_EQ(placed.robots.size(), 6U) << placed.error;
  EXPECT_NE(placed.robots[4].goal, placed.robots[5].goal);
}

TEST(Scenario, MoreRobotsThanListedNeedASpawnRegion) {
  const Scenario s = must_parse(kHead + kRobot);
  core::Random rng(1);
  const auto one = place_episode_robots(s, 1, rng);
  EXPECT_EQ(one.robots.size(), 1U) << one.error;
  const auto two = place_episode_robots(s, 2, rng);
  EXPECT_TRUE(two.robots.empty());
  EXPECT_NE(two.error.find("scenario 't'"), std::string::npos) << two.error;
  EXPECT_NE(two.error.find("no spawn region"), std::string::npos) << two.error;
}

TEST(Scenario, ATooSmallSpawnRegionIsAnErrorNotAHang) {
  // A point region: the first spawned robot fits, the second cannot.
  const Scenario s = must_parse(kHead + kRobot +
                                "spawn:\n  start_region: {min: [5, 4], max: [5, 4]}\n"
                                "  goal: [9, 7]\n");
  core::Random rng(1);
  const auto two = place_episode_robots(s, 2, rng);
  ASSERT_EQ(two.robots.size(), 2U) << two.error;
  EXPECT_EQ(two.robots[1].start.x, 5.0);
  const auto three = place_episode_robots(s, 3, rng);
  EXPECT_TRUE(three.robots.empty());
  EXPECT_NE(three.error.find("scenario 't': no free start for spawned robot 3"), std::string::npos)
      << three.error;
  EXPECT_NE(three.error.find("overlaps spawned robot 2"), std::string::npos) << three.error;

  // A region inside an obstacle never yields a start.
  const Scenario blocked =
      must_parse(kHead + "obstacles:\n  - rectangle: {min: [4, 3], max: [6, 5]}\n" + kRobot +
                 "spawn:\n  start_region: {min: [4.5, 3.5], max: [5.5, 4.5]}\n"
                 "  goal: [9, 7]\n");
  const auto none = place_episode_robots(blocked, 2, rng);
  EXPECT_TRUE(none.robots.empty());
  EXPECT_NE(none.error.find("overlaps obstacle 1"), std::string::npos) << none.error;
}

TEST(Scenario, RobotCountMustBeOneTo256) {
  const Scenario s = must_load("u_trap.yaml");
  core::Random rng(1);
  for (std::size_t count : {std::size_t{0}, kMaxRobots + 1}) {
    const auto placed = place_episode_robots(s, count, rng);
    EXPECT_TRUE(placed.robots.empty()) << count;
    EXPECT_NE(placed.error.find("robot count must be in [1, 256]"), std::string::npos)
        << placed.error;
  }
}

// ---------------------------------------------------------------------------
// 6. The static scene.

TEST(Scenario, StaticSceneHasOneShapePerObstacleInOrder) {
  const Scenario full = must_parse(kFull);
  const StaticScene scene = static_scene_of(full);
  ASSERT_EQ(scene.size(), 4U);
  EXPECT_EQ(scene.kind(0), ShapeKind::kCircle);
  EXPECT_EQ(scene.kind(1), ShapeKind::kPolygon);
  EXPECT_EQ(scene.kind(2), ShapeKind::kPolygon);
  EXPECT_EQ(scene.kind(3), ShapeKind::kSegment);
  const Aabb rectangle = scene.bounding_box(2);
  EXPECT_EQ(rectangle.min, (Vec2{12.0, 6.0}));
  EXPECT_EQ(rectangle.max, (Vec2{14.0, 8.0}));

  const Scenario narrow = must_load("concave_narrow.yaml");
  const StaticScene shapes = static_scene_of(narrow);
  ASSERT_EQ(shapes.size(), 7U);
  const ShapeKind expected[] = {ShapeKind::kPolygon, ShapeKind::kPolygon, ShapeKind::kPolygon,
                                ShapeKind::kCircle,  ShapeKind::kPolygon, ShapeKind::kPolygon,
                                ShapeKind::kCircle};
  for (ShapeId id = 0; id < shapes.size(); ++id)
    EXPECT_EQ(shapes.kind(id), expected[id]) << id;
  // Arena walls are not part of it.
  EXPECT_EQ(static_scene_of(must_parse(kHead + kRobot)).size(), 0U);
}

}  // namespace
}  // namespace swarm::sim
