// A scenario: everything a simulator run needs besides the controller, read
// from a YAML file (schema in sim/scenarios/README.md): the arena, static
// obstacles (circles, convex and concave polygons, rectangles, walls),
// moving obstacles on waypoint paths, robots with start poses, optional
// start jitter and goals, an optional spawn region for extra robots, the
// range sensor model, the time step and the step limit of an episode.
//
// Loading is the only place that allocates; a malformed file is rejected
// with "file:line: what is wrong" and nothing else happens.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "swarm/core/random.hpp"
#include "swarm/sim/geometry.hpp"
#include "swarm/sim/scene_index.hpp"
#include "swarm/sim/world.hpp"

namespace swarm::sim {

using StaticShape = std::variant<Segment, Circle, Polygon>;

struct ScenarioMovingObstacle {
  std::string name;  // "O1", "O2", ... unless the file names it
  MovingObstacle obstacle;
};

// Uniform start jitter of one robot, drawn each episode.
struct StartJitter {
  double position = 0.0;  // m: x and y each within +-position
  double heading = 0.0;   // rad: theta within +-heading
};

struct ScenarioRobot {
  std::string name;  // "R1", "R2", ... unless the file names it
  RobotSetup setup;
  StartJitter jitter;
};

// Where robots beyond the listed ones start (swarm_sim --robots N).
struct RobotSpawn {
  Aabb start_region;
  Aabb goal_region;               // a point when min == max
  std::optional<double> heading;  // rad; uniform in (-pi, pi] when absent
  RobotSetup prototype;           // radius, limits, goal radius
};

struct Scenario {
  std::string name;
  std::string description;
  WorldSetup world;  // world.seed is set per episode by the runner
  std::vector<StaticShape> obstacles;
  std::vector<ScenarioMovingObstacle> moving_obstacles;
  std::vector<ScenarioRobot> robots;
  std::optional<RobotSpawn> spawn;
  std::uint32_t step_limit = 1000;
};

struct ScenarioLoadResult {
  std::optional<Scenario> scenario;
  std::string error;  // "file:line: what is wrong" otherwise
};

// Parses YAML text; `file_name` prefixes error messages.
ScenarioLoadResult parse_scenario(std::string_view yaml_text, std::string_view file_name);
// Reads and parses a file.
ScenarioLoadResult load_scenario_file(const std::string& path);

// The scenario's static obstacles as a scene (arena walls excluded: World
// adds them).
StaticScene static_scene_of(const Scenario& scenario);

struct EpisodeRobotsResult {
  std::vector<RobotSetup> robots;
  std::string error;  // set when the robots cannot be placed
};

// The robots of one episode: the first `count` listed robots, each start
// moved by its jitter, then robots from the spawn region until there are
// `count`. A start that overlaps an obstacle (static, or moving at t = 0),
// the arena border or an earlier robot is drawn again (up to 1000 times;
// then an error). Every draw comes from `rng`.
EpisodeRobotsResult place_episode_robots(const Scenario& scenario, std::size_t count,
                                         core::Random& rng);

}  // namespace swarm::sim
