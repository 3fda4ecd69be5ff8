// Scenario files: YAML (yaml-cpp) to a checked Scenario. Every rejection
// names the file, the line of the offending node and what is wrong; unknown
// keys are rejected so that a misspelt key does not silently fall back to a
// default.
#include "swarm/sim/scenario.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <initializer_list>
#include <numbers>
#include <span>
#include <sstream>
#include <string>
#include <utility>

#include "whole_file.hpp"

namespace swarm::sim {
namespace {

constexpr double kDegree = std::numbers::pi / 180.0;
constexpr int kPlacementAttempts = 1000;
// Most (shape, grid cell) pairs the static obstacles may give the scene
// index, counted a little more generously than SceneIndex::build does, so
// that the loader refuses (with a line) what the index would refuse.
constexpr auto kMaxIndexEntries = static_cast<double>(kMaxSceneIndexEntries) / 2.0;

// An error at a node, turned into "file:line: message" at the top.
struct ScenarioError {
  int line;  // 1-based; 0 when unknown
  std::string message;
};

int line_of(const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  return mark.line >= 0 ? mark.line + 1 : 0;
}

[[noreturn]] void fail(const YAML::Node& at, std::string message) {
  throw ScenarioError{line_of(at), std::move(message)};
}

// Keys of a robot's body, limits and goal radius (robot_defaults, each
// robot, the spawn prototype).
constexpr std::array<std::string_view, 6> kRobotBodyKeys{
    "radius",        "goal_radius",      "max_speed",
    "max_turn_rate", "max_acceleration", "max_angular_acceleration"};

// A map's keys must all be in `allowed` or `more_allowed`.
void require_map(const YAML::Node& node, std::string_view what,
                 std::initializer_list<std::string_view> allowed,
                 std::span<const std::string_view> more_allowed = {}) {
  if (!node.IsMap())
    fail(node, std::string(what) + " must be a map");
  for (auto it = node.begin(); it != node.end(); ++it) {
    if (!it->first.IsScalar())
      fail(it->first, std::string(what) + ": keys must be plain names");
    const std::string& key = it->first.Scalar();
    // yaml-cpp keeps both entries of a repeated key and node[key] returns
    // the first, so the later value would be ignored without a word.
    for (auto earlier = node.begin(); earlier != it; ++earlier) {
      if (earlier->first.Scalar() == key)
        fail(it->first, std::string(what) + ": duplicate key '" + key + "'");
    }
    if (std::find(allowed.begin(), allowed.end(), key) == allowed.end() &&
        std::find(more_allowed.begin(), more_allowed.end(), key) == more_allowed.end()) {
      std::string message = std::string(what) + ": unknown key '" + key + "' (known:";
      for (std::string_view k : allowed) {
        message += ' ';
        message += k;
      }
      for (std::string_view k : more_allowed) {
        message += ' ';
        message += k;
      }
      message += ')';
      fail(it->first, message);
    }
    // An empty value's mark is that of the next token, often a later line.
    if (it->second.IsNull())
      fail(it->first, std::string(what) + ": " + key + " has no value");
  }
}

double number(const YAML::Node& node, std::string_view what) {
  if (!node.IsScalar())
    fail(node, std::string(what) + " must be a number");
  const std::string& text = node.Scalar();
  double value = 0.0;
  const char* first = text.data();
  const char* last = text.data() + text.size();
  if (first != last && *first == '+') {
    ++first;
    if (first != last && *first == '-')
      fail(node, std::string(what) + " must be a finite number, not '" + text + "'");
  }
  const auto [end, error] = std::from_chars(first, last, value);
  if (error != std::errc{} || end != last || first == last || !std::isfinite(value))
    fail(node, std::string(what) + " must be a finite number, not '" + text + "'");
  return value;
}

double number_in(const YAML::Node& node, std::string_view what, double low, double high) {
  const double value = number(node, what);
  if (value < low || value > high) {
    std::ostringstream message;
    message << what << " must be in [" << low << ", " << high << "], not " << value;
    fail(node, message.str());
  }
  return value;
}

double positive(const YAML::Node& node, std::string_view what) {
  const double value = number(node, what);
  if (!(value > 0.0))
    fail(node, std::string(what) + " must be > 0");
  return value;
}

std::uint64_t whole_number(const YAML::Node& node, std::string_view what, std::uint64_t low,
                           std::uint64_t high) {
  if (!node.IsScalar())
    fail(node, std::string(what) + " must be a whole number");
  const std::string& text = node.Scalar();
  std::uint64_t value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error != std::errc{} || end != text.data() + text.size() || text.empty())
    fail(node, std::string(what) + " must be a whole number, not '" + text + "'");
  if (value < low || value > high) {
    fail(node, std::string(what) + " must be in [" + std::to_string(low) + ", " +
                   std::to_string(high) + "], not " + text);
  }
  return value;
}

std::string text(const YAML::Node& node, std::string_view what) {
  if (!node.IsScalar())
    fail(node, std::string(what) + " must be text");
  return node.Scalar();
}

Vec2 point(const YAML::Node& node, std::string_view what) {
  if (!node.IsSequence() || node.size() != 2)
    fail(node, std::string(what) + " must be a point [x, y]");
  return {number(node[0], std::string(what) + " x"), number(node[1], std::string(what) + " y")};
}

std::vector<Vec2> points(const YAML::Node& node, std::string_view what, std::size_t min_count,
                         std::size_t max_count) {
  if (!node.IsSequence())
    fail(node, std::string(what) + " must be a list of points [[x, y], ...]");
  if (node.size() < min_count || node.size() > max_count) {
    const std::string wanted = min_count == max_count
                                   ? std::to_string(min_count)
                                   : std::to_string(min_count) + " to " + std::to_string(max_count);
    fail(node,
         std::string(what) + " needs " + wanted + " points, has " + std::to_string(node.size()));
  }
  std::vector<Vec2> result;
  result.reserve(node.size());
  for (std::size_t i = 0; i < node.size(); ++i)
    result.push_back(point(node[i], std::string(what) + " point " + std::to_string(i + 1)));
  return result;
}

Aabb region(const YAML::Node& node, std::string_view what) {
  require_map(node, what, {"min", "max"});
  if (!node["min"] || !node["max"])
    fail(node, std::string(what) + " needs min and max");
  const Aabb box{point(node["min"], std::string(what) + " min"),
                 point(node["max"], std::string(what) + " max")};
  if (box.min.x > box.max.x || box.min.y > box.max.y)
    fail(node, std::string(what) + ": min must not exceed max");
  return box;
}

// True when the segments ab and cd cross at a point inside both (touching
// at shared end points of neighbouring edges does not count).
bool segments_cross(Vec2 a, Vec2 b, Vec2 c, Vec2 d) {
  const double d1 = cross(b - a, c - a);
  const double d2 = cross(b - a, d - a);
  const double d3 = cross(d - c, a - c);
  const double d4 = cross(d - c, b - c);
  return ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0)) &&
         ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0));
}

Polygon simple_polygon(const YAML::Node& node, const std::vector<Vec2>& vertices,
                       std::string_view what) {
  const auto polygon = make_polygon(vertices);
  if (!polygon)
    fail(node, std::string(what) + ": not a polygon (3 to " + std::to_string(kMaxPolygonVertices) +
                   " distinct vertices with an area)");
  const std::size_t n = polygon->vertex_count;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      const Segment e = polygon->edge(i);
      const Segment f = polygon->edge(j);
      if (segments_cross(e.a, e.b, f.a, f.b)) {
        fail(node, std::string(what) + ": edges " + std::to_string(i + 1) + " and " +
                       std::to_string(j + 1) + " cross (the polygon must be simple)");
      }
    }
  }
  return *polygon;
}

StaticShape obstacle(const YAML::Node& node, std::size_t index) {
  const std::string what = "obstacle " + std::to_string(index + 1);
  require_map(node, what, {"circle", "polygon", "rectangle", "wall"});
  if (node.size() != 1)
    fail(node, what + " must have exactly one of circle, polygon, rectangle, wall");
  const auto entry = node.begin();
  const std::string kind = entry->first.Scalar();
  const YAML::Node body = entry->second;
  if (kind == "circle") {
    require_map(body, what + " circle", {"center", "radius"});
    if (!body["center"] || !body["radius"])
      fail(body, what + " circle needs center and radius");
    return Circle{point(body["center"], what + " center"),
                  positive(body["radius"], what + " radius")};
  }
  if (kind == "wall") {
    const std::vector<Vec2> ends = points(body, what + " wall", 2, 2);
    return Segment{ends[0], ends[1]};
  }
  if (kind == "rectangle") {
    const Aabb box = region(body, what + " rectangle");
    if (!(box.max.x > box.min.x) || !(box.max.y > box.min.y))
      fail(body, what + " rectangle must have an area");
    const std::vector<Vec2> corners{
        box.min, {box.max.x, box.min.y}, box.max, {box.min.x, box.max.y}};
    return simple_polygon(body, corners, what + " rectangle");
  }
  const std::vector<Vec2> vertices = points(body, what + " polygon", 3, kMaxPolygonVertices);
  return simple_polygon(body, vertices, what + " polygon");
}

ScenarioMovingObstacle moving_obstacle(const YAML::Node& node, std::size_t index) {
  const std::string what = "moving obstacle " + std::to_string(index + 1);
  require_map(node, what, {"name", "radius", "speed", "mode", "path"});
  if (!node["radius"] || !node["speed"] || !node["path"])
    fail(node, what + " needs radius, speed and path");
  ScenarioMovingObstacle result;
  result.name = node["name"] ? text(node["name"], what + " name") : "O" + std::to_string(index + 1);
  result.obstacle.radius = positive(node["radius"], what + " radius");
  const double speed = number_in(node["speed"], what + " speed", 0.0, 100.0);
  PathMode mode = PathMode::kBackAndForth;
  if (node["mode"]) {
    const std::string m = text(node["mode"], what + " mode");
    if (m == "loop")
      mode = PathMode::kLoop;
    else if (m != "back_and_forth")
      fail(node["mode"], what + " mode must be back_and_forth or loop, not '" + m + "'");
  }
  const std::vector<Vec2> way =
      points(node["path"], what + " path", 1, WaypointPath::kMaxWaypoints);
  std::vector<PathPoint> path_points;
  path_points.reserve(way.size());
  for (const Vec2& p : way)
    path_points.push_back({p.x, p.y});
  auto path = WaypointPath::make(path_points.data(), path_points.size(), speed, mode);
  if (!path.path)
    fail(node["path"], what + " path: " + path.error);
  result.obstacle.path = *path.path;
  return result;
}

// Robot body, limits and goal radius keys, shared by robot_defaults, each
// robot and the spawn prototype.
void read_robot_body(const YAML::Node& node, const std::string& what, RobotSetup& setup) {
  if (node["radius"])
    setup.radius = number_in(node["radius"], what + " radius", 1e-3, 10.0);
  if (node["goal_radius"])
    setup.goal_radius = number_in(node["goal_radius"], what + " goal_radius", 1e-3, 100.0);
  if (node["max_speed"])
    setup.limits.max_speed = number_in(node["max_speed"], what + " max_speed", 1e-3, 100.0);
  if (node["max_turn_rate"])
    setup.limits.max_turn_rate =
        number_in(node["max_turn_rate"], what + " max_turn_rate", 1e-3, 100.0);
  if (node["max_acceleration"])
    setup.limits.max_acceleration =
        number_in(node["max_acceleration"], what + " max_acceleration", 1e-3, 1000.0);
  if (node["max_angular_acceleration"])
    setup.limits.max_angular_acceleration = number_in(
        node["max_angular_acceleration"], what + " max_angular_acceleration", 1e-3, 1000.0);
}

ScenarioRobot robot(const YAML::Node& node, std::size_t index, const RobotSetup& defaults) {
  const std::string what = "robot " + std::to_string(index + 1);
  require_map(node, what, {"name", "start", "goal", "jitter"}, kRobotBodyKeys);
  if (!node["start"] || !node["goal"])
    fail(node, what + " needs start [x, y, heading_deg] and goal [x, y]");
  ScenarioRobot result;
  result.name = node["name"] ? text(node["name"], what + " name") : "R" + std::to_string(index + 1);
  result.setup = defaults;
  read_robot_body(node, what, result.setup);
  const YAML::Node start = node["start"];
  if (!start.IsSequence() || (start.size() != 2 && start.size() != 3))
    fail(start, what + " start must be [x, y] or [x, y, heading_deg]");
  result.setup.start.x = number(start[0], what + " start x");
  result.setup.start.y = number(start[1], what + " start y");
  result.setup.start.theta =
      start.size() == 3 ? wrap_angle(number(start[2], what + " heading_deg") * kDegree) : 0.0;
  result.setup.goal = point(node["goal"], what + " goal");
  if (const YAML::Node jitter = node["jitter"]) {
    require_map(jitter, what + " jitter", {"position", "heading_deg"});
    if (jitter["position"])
      result.jitter.position = number_in(jitter["position"], what + " jitter position", 0.0, 100.0);
    if (jitter["heading_deg"])
      result.jitter.heading =
          number_in(jitter["heading_deg"], what + " jitter heading_deg", 0.0, 180.0) * kDegree;
  }
  return result;
}

RangeSensorModel sensor(const YAML::Node& node) {
  require_map(node, "sensor", {"rays", "angles_deg", "max_range", "noise_std", "dropout"});
  const std::size_t rays =
      node["rays"]
          ? static_cast<std::size_t>(whole_number(node["rays"], "sensor rays", 1, kMaxRangeRays))
          : std::size_t{8};
  const double max_range =
      node["max_range"] ? number_in(node["max_range"], "sensor max_range", 0.01, 1000.0) : 2.0;
  RangeSensorModel model = RangeSensorModel::evenly_spaced(rays, max_range);
  if (const YAML::Node angles = node["angles_deg"]) {
    if (!angles.IsSequence() || angles.size() != rays) {
      fail(angles,
           "sensor angles_deg must be a list of " + std::to_string(rays) + " angles (one per ray)");
    }
    for (std::size_t k = 0; k < rays; ++k) {
      model.angles[k] =
          number_in(angles[k], "sensor angle " + std::to_string(k + 1), -360.0, 360.0) * kDegree;
    }
  }
  if (node["noise_std"])
    model.noise_std = number_in(node["noise_std"], "sensor noise_std", 0.0, 100.0);
  if (node["dropout"])
    model.dropout = number_in(node["dropout"], "sensor dropout", 0.0, 1.0);
  return model;
}

RobotSpawn spawn(const YAML::Node& node, const RobotSetup& defaults) {
  require_map(node, "spawn", {"start_region", "goal", "goal_region", "heading_deg"},
              kRobotBodyKeys);
  if (!node["start_region"])
    fail(node, "spawn needs start_region {min: [x, y], max: [x, y]}");
  if (node["goal"] && node["goal_region"])
    fail(node["goal_region"], "spawn has both goal and goal_region (give exactly one)");
  if (!node["goal"] && !node["goal_region"])
    fail(node, "spawn needs one of goal [x, y] or goal_region");
  RobotSpawn result;
  result.prototype = defaults;
  read_robot_body(node, "spawn", result.prototype);
  result.start_region = region(node["start_region"], "spawn start_region");
  if (node["goal"]) {
    const Vec2 goal = point(node["goal"], "spawn goal");
    result.goal_region = {goal, goal};
  } else {
    result.goal_region = region(node["goal_region"], "spawn goal_region");
  }
  if (node["heading_deg"])
    result.heading = wrap_angle(number(node["heading_deg"], "spawn heading_deg") * kDegree);
  return result;
}

bool inside(const Aabb& box, Vec2 p) {
  return p.x >= box.min.x && p.x <= box.max.x && p.y >= box.min.y && p.y <= box.max.y;
}

// The static obstacle (0-based, in file order) that holds point p, if any.
std::optional<std::size_t> index_of_obstacle_at(Vec2 p, const SceneIndex& index,
                                                SceneQueryScratch& scratch) {
  if (const auto contact = index.deepest_contact(Circle{p, 1e-9}, scratch))
    return contact->shape;
  return std::nullopt;
}

double placement_cell_size(const Scenario& s) {
  return std::max(0.25, std::min(s.world.sensor.max_range, 2.0));
}

Aabb box_of(const StaticShape& shape) {
  return std::visit([](const auto& s) { return bounding_box(s); }, shape);
}

// What a start disc overlaps, if anything.
struct StartConflict {
  enum class Kind { kNone, kBorder, kObstacle, kMovingObstacle, kRobot };
  Kind kind = Kind::kNone;
  std::size_t index = 0;  // of the obstacle, moving obstacle or placed robot
};

StartConflict start_conflict(const Circle& disc, const Scenario& scenario, const SceneIndex& index,
                             SceneQueryScratch& scratch, const std::vector<RobotSetup>& placed) {
  using Kind = StartConflict::Kind;
  if (disc.center.x - disc.radius < 0.0 || disc.center.y - disc.radius < 0.0 ||
      disc.center.x + disc.radius > scenario.world.width ||
      disc.center.y + disc.radius > scenario.world.height)
    return {Kind::kBorder, 0};
  if (const auto contact = index.deepest_contact(disc, scratch))
    return {Kind::kObstacle, contact->shape};  // shapes are the obstacles in order
  for (std::size_t m = 0; m < scenario.moving_obstacles.size(); ++m) {
    const MovingObstacle& o = scenario.moving_obstacles[m].obstacle;
    const PathPoint p = o.path.position_at(0.0);
    if (disc_contact(disc, Circle{{p.x, p.y}, o.radius}))
      return {Kind::kMovingObstacle, m};
  }
  for (std::size_t r = 0; r < placed.size(); ++r) {
    const RobotSetup& other = placed[r];
    if (disc_contact(disc, Circle{{other.start.x, other.start.y}, other.radius}))
      return {Kind::kRobot, r};
  }
  return {};
}

std::string robot_name(const Scenario& scenario, std::size_t i) {
  return i < scenario.robots.size() ? scenario.robots[i].name
                                    : "spawned robot " + std::to_string(i + 1);
}

std::string describe(const StartConflict& conflict, const Scenario& scenario) {
  switch (conflict.kind) {
    case StartConflict::Kind::kNone:
      break;
    case StartConflict::Kind::kBorder:
      return "the arena border";
    case StartConflict::Kind::kObstacle:
      return "obstacle " + std::to_string(conflict.index + 1);
    case StartConflict::Kind::kMovingObstacle:
      return "moving obstacle " + scenario.moving_obstacles[conflict.index].name + " (at t = 0)";
    case StartConflict::Kind::kRobot:
      return conflict.index < scenario.robots.size()
                 ? "robot " + robot_name(scenario, conflict.index)
                 : robot_name(scenario, conflict.index);
  }
  return "nothing";
}

Scenario scenario_from(const YAML::Node& root, std::string_view file_name) {
  require_map(root, "scenario",
              {"name", "description", "arena", "time_step", "step_limit", "sensor",
               "robot_defaults", "obstacles", "moving_obstacles", "robots", "spawn"});
  Scenario s;
  if (root["name"]) {
    s.name = text(root["name"], "name");
  } else {
    std::string stem(file_name);
    if (const auto slash = stem.find_last_of('/'); slash != std::string::npos)
      stem.erase(0, slash + 1);
    if (const auto dot = stem.find_last_of('.'); dot != std::string::npos && dot > 0)
      stem.erase(dot);
    s.name = stem;
  }
  if (root["description"])
    s.description = text(root["description"], "description");

  const YAML::Node arena = root["arena"];
  if (!arena)
    fail(root, "missing arena {width, height}");
  require_map(arena, "arena", {"width", "height"});
  if (!arena["width"] || !arena["height"])
    fail(arena, "arena needs width and height");
  s.world.width = number_in(arena["width"], "arena width", 0.1, 10000.0);
  s.world.height = number_in(arena["height"], "arena height", 0.1, 10000.0);
  if (root["time_step"])
    s.world.time_step = number_in(root["time_step"], "time_step", 1e-4, 10.0);
  if (!root["step_limit"])
    fail(root, "missing step_limit (steps per episode)");
  s.step_limit =
      static_cast<std::uint32_t>(whole_number(root["step_limit"], "step_limit", 1, 100000000));
  if (root["sensor"])
    s.world.sensor = sensor(root["sensor"]);

  RobotSetup defaults;
  if (const YAML::Node d = root["robot_defaults"]) {
    require_map(d, "robot_defaults", {}, kRobotBodyKeys);
    read_robot_body(d, "robot_defaults", defaults);
  }

  if (const YAML::Node list = root["obstacles"]) {
    if (!list.IsSequence())
      fail(list, "obstacles must be a list");
    for (std::size_t i = 0; i < list.size(); ++i)
      s.obstacles.push_back(obstacle(list[i], i));
  }
  if (const YAML::Node list = root["moving_obstacles"]) {
    if (!list.IsSequence())
      fail(list, "moving_obstacles must be a list");
    if (list.size() > kMaxMovingObstacles)
      fail(list, "at most " + std::to_string(kMaxMovingObstacles) + " moving obstacles");
    for (std::size_t i = 0; i < list.size(); ++i)
      s.moving_obstacles.push_back(moving_obstacle(list[i], i));
  }
  const YAML::Node robots = root["robots"];
  if (!robots)
    fail(root, "missing robots (a list of {start, goal})");
  if (!robots.IsSequence() || robots.size() == 0 || robots.size() > kMaxRobots)
    fail(robots, "robots must be a list of 1 to " + std::to_string(kMaxRobots) + " robots");
  for (std::size_t i = 0; i < robots.size(); ++i)
    s.robots.push_back(robot(robots[i], i, defaults));
  if (root["spawn"])
    s.spawn = spawn(root["spawn"], defaults);

  // Everything must lie in the arena.
  const Aabb arena_box{{0.0, 0.0}, {s.world.width, s.world.height}};
  for (std::size_t i = 0; i < robots.size(); ++i) {
    const RobotSetup& r = s.robots[i].setup;
    if (!inside(arena_box, {r.start.x, r.start.y}))
      fail(robots[i]["start"], "robot " + std::to_string(i + 1) + " starts outside the arena");
    if (!inside(arena_box, r.goal))
      fail(robots[i]["goal"], "robot " + std::to_string(i + 1) + " goal is outside the arena");
  }
  if (s.spawn) {
    const YAML::Node at = root["spawn"];
    const RobotSpawn& sp = *s.spawn;
    if (!inside(arena_box, sp.start_region.min) || !inside(arena_box, sp.start_region.max))
      fail(at["start_region"], "spawn start_region must lie in the arena");
    if (!inside(arena_box, sp.goal_region.min) || !inside(arena_box, sp.goal_region.max)) {
      if (at["goal"])
        fail(at["goal"], "spawn goal is outside the arena");
      fail(at["goal_region"], "spawn goal_region must lie in the arena");
    }
  }
  for (std::size_t i = 0; i < s.moving_obstacles.size(); ++i) {
    const WaypointPath& path = s.moving_obstacles[i].obstacle.path;
    for (std::size_t k = 0; k < path.waypoint_count(); ++k) {
      if (!inside(arena_box, {path.waypoint(k).x, path.waypoint(k).y})) {
        fail(root["moving_obstacles"][i]["path"][k], "moving obstacle " + std::to_string(i + 1) +
                                                         " path leaves the arena at point " +
                                                         std::to_string(k + 1));
      }
    }
  }
  // World::build indexes the obstacles and the arena walls on a grid of
  // placement_cell_size cells; refuse here, with a line, what it would
  // refuse, and obstacles that would fill the grid with too many entries.
  const double cell = placement_cell_size(s);
  const auto cells_of = [cell](const Aabb& box) {
    return (std::floor((box.max.x - box.min.x) / cell) + 2.0) *
           (std::floor((box.max.y - box.min.y) / cell) + 2.0);
  };
  Aabb span = arena_box;
  double entries = 0.0;
  for (std::size_t i = 0; i < s.obstacles.size(); ++i) {
    const Aabb box = box_of(s.obstacles[i]);
    if (!overlaps(box, arena_box))
      fail(root["obstacles"][i], "obstacle " + std::to_string(i + 1) + " lies outside the arena");
    span = merge(span, box);
    entries += cells_of(box);
    if (const auto* polygon = std::get_if<Polygon>(&s.obstacles[i])) {
      for (std::size_t e = 0; e < polygon->vertex_count; ++e)
        entries += cells_of(bounding_box(polygon->edge(e)));
    }
    if (!(entries <= kMaxIndexEntries)) {
      std::ostringstream message;
      message << "obstacles 1 to " << i + 1 << " cover too much of the scene grid (cells of "
              << cell << " m); use fewer or smaller obstacles";
      fail(root["obstacles"][i], message.str());
    }
  }
  const double columns = std::floor((span.max.x - span.min.x) / cell) + 1.0;
  const double rows = std::floor((span.max.y - span.min.y) / cell) + 1.0;
  if (!(columns * rows <= static_cast<double>(kMaxSceneGridCells))) {
    std::ostringstream message;
    message << "the arena and its obstacles span " << span.max.x - span.min.x << " x "
            << span.max.y - span.min.y << " m, more than a scene grid of " << kMaxSceneGridCells
            << " cells of " << cell << " m holds (the cell is the sensor max_range, 0.25 to 2 m)";
    fail(arena, message.str());
  }
  // The static obstacles must index, and each listed robot's start (before
  // jitter) must be free of obstacles, the border and the robots before it.
  auto built = SceneIndex::build(static_scene_of(s), placement_cell_size(s));
  if (!built.index)
    fail(root, built.error);
  SceneQueryScratch scratch = built.index->make_scratch();
  std::vector<RobotSetup> placed;
  for (std::size_t i = 0; i < s.robots.size(); ++i) {
    const RobotSetup& r = s.robots[i].setup;
    const StartConflict conflict =
        start_conflict({{r.start.x, r.start.y}, r.radius}, s, *built.index, scratch, placed);
    if (conflict.kind != StartConflict::Kind::kNone) {
      fail(robots[i]["start"],
           "robot " + std::to_string(i + 1) + " start overlaps " + describe(conflict, s));
    }
    placed.push_back(r);
    if (index_of_obstacle_at(r.goal, *built.index, scratch)) {
      fail(robots[i]["goal"],
           "robot " + std::to_string(i + 1) + " goal lies inside obstacle " +
               std::to_string(*index_of_obstacle_at(r.goal, *built.index, scratch) + 1));
    }
  }
  return s;
}

}  // namespace

ScenarioLoadResult parse_scenario(std::string_view yaml_text, std::string_view file_name) {
  ScenarioLoadResult result;
  const std::string prefix = std::string(file_name) + ":";
  try {
    const YAML::Node root = YAML::Load(std::string(yaml_text));
    if (!root || root.IsNull()) {
      result.error = prefix + "1: empty scenario file";
      return result;
    }
    result.scenario = scenario_from(root, file_name);
  } catch (const ScenarioError& e) {
    result.error = prefix + std::to_string(e.line) + ": " + e.message;
  } catch (const YAML::Exception& e) {
    // Syntax errors (and yaml-cpp's own conversion errors) carry a mark.
    const int line = e.mark.line >= 0 ? e.mark.line + 1 : 0;
    result.error = prefix + std::to_string(line) + ": YAML: " + e.msg;
  }
  return result;
}

ScenarioLoadResult load_scenario_file(const std::string& path) {
  const std::optional<std::string> text = read_whole_file(path);
  if (!text) {
    ScenarioLoadResult result;
    result.error = path + ":0: cannot open the file";
    return result;
  }
  return parse_scenario(*text, path);
}

StaticScene static_scene_of(const Scenario& scenario) {
  StaticScene scene;
  for (const StaticShape& shape : scenario.obstacles)
    std::visit([&scene](const auto& s) { scene.add(s); }, shape);
  return scene;
}

EpisodeRobotsResult place_episode_robots(const Scenario& scenario, std::size_t count,
                                         core::Random& rng) {
  EpisodeRobotsResult result;
  if (count == 0 || count > kMaxRobots) {
    result.error = "robot count must be in [1, " + std::to_string(kMaxRobots) + "]";
    return result;
  }
  if (count > scenario.robots.size() && !scenario.spawn) {
    result.error = "scenario '" + scenario.name + "' lists " +
                   std::to_string(scenario.robots.size()) +
                   " robots and has no spawn region for more";
    return result;
  }
  auto built = SceneIndex::build(static_scene_of(scenario), placement_cell_size(scenario));
  if (!built.index) {
    result.error = built.error;
    return result;
  }
  SceneQueryScratch scratch = built.index->make_scratch();
  for (std::size_t i = 0; i < count; ++i) {
    bool placed = false;
    StartConflict conflict;
    for (int attempt = 0; attempt < kPlacementAttempts && !placed; ++attempt) {
      RobotSetup candidate;
      if (i < scenario.robots.size()) {
        const ScenarioRobot& listed = scenario.robots[i];
        candidate = listed.setup;
        const StartJitter& j = listed.jitter;
        if (j.position > 0.0) {
          candidate.start.x += rng.uniform(-j.position, j.position);
          candidate.start.y += rng.uniform(-j.position, j.position);
        }
        if (j.heading > 0.0)
          candidate.start.theta =
              wrap_angle(candidate.start.theta + rng.uniform(-j.heading, j.heading));
      } else {
        const RobotSpawn& sp = *scenario.spawn;
        candidate = sp.prototype;
        candidate.start.x = rng.uniform(sp.start_region.min.x, sp.start_region.max.x);
        candidate.start.y = rng.uniform(sp.start_region.min.y, sp.start_region.max.y);
        candidate.start.theta =
            sp.heading ? *sp.heading : wrap_angle(rng.uniform(-std::numbers::pi, std::numbers::pi));
        candidate.goal = {rng.uniform(sp.goal_region.min.x, sp.goal_region.max.x),
                          rng.uniform(sp.goal_region.min.y, sp.goal_region.max.y)};
      }
      const Circle disc{{candidate.start.x, candidate.start.y}, candidate.radius};
      conflict = start_conflict(disc, scenario, *built.index, scratch, result.robots);
      if (conflict.kind == StartConflict::Kind::kNone && i >= scenario.robots.size()) {
        // A spawned goal inside an obstacle is drawn again too.
        if (const auto inside = index_of_obstacle_at(candidate.goal, *built.index, scratch))
          conflict = {StartConflict::Kind::kObstacle, *inside};
      }
      if (conflict.kind == StartConflict::Kind::kNone) {
        result.robots.push_back(candidate);
        placed = true;
      } else if (i < scenario.robots.size() && scenario.robots[i].jitter.position == 0.0 &&
                 scenario.robots[i].jitter.heading == 0.0) {
        break;  // a fixed start either fits or never will
      }
    }
    if (!placed) {
      result.robots.clear();
      result.error = "scenario '" + scenario.name + "': no free start for " +
                     robot_name(scenario, i) + " (the last one tried overlaps " +
                     describe(conflict, scenario) + ")";
      return result;
    }
  }
  return result;
}

}  // namespace swarm::sim
