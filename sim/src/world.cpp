#include "swarm/sim/world.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace swarm::sim {
namespace {

// Standard normal draw (Box-Muller) from the world's generator: the same on
// every platform, unlike std::normal_distribution.
double standard_normal(core::Random& rng) noexcept {
  const double u1 = 1.0 - rng.uniform01();  // (0, 1]
  const double u2 = rng.uniform01();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

bool finite_state(const UnicycleState& s) noexcept {
  return std::isfinite(s.x) && std::isfinite(s.y) && std::isfinite(s.theta);
}

}  // namespace

RangeSensorModel RangeSensorModel::evenly_spaced(std::size_t rays, double max_range) {
  RangeSensorModel model;
  model.rays = std::min(rays, kMaxRangeRays);
  model.max_range = max_range;
  for (std::size_t k = 0; k < model.rays; ++k) {
    model.angles[k] =
        2.0 * std::numbers::pi * static_cast<double>(k) / static_cast<double>(model.rays);
  }
  return model;
}

World::World(const WorldSetup& setup, SceneIndex index)
    : setup_(setup), index_(std::move(index)), rng_(setup.seed) {
  scratch_ = index_.make_scratch();
}

WorldBuildResult World::build(const WorldSetup& setup, const StaticScene& obstacles,
                              std::span<const MovingObstacle> moving,
                              std::span<const RobotSetup> robots) {
  WorldBuildResult result;
  if (!(setup.width > 0.0) || !(setup.height > 0.0) || !std::isfinite(setup.width) ||
      !std::isfinite(setup.height)) {
    result.error = "arena width and height must be finite and > 0";
    return result;
  }
  if (!(setup.time_step > 0.0) || !std::isfinite(setup.time_step)) {
    result.error = "time step must be finite and > 0";
    return result;
  }
  if (setup.sensor.rays == 0 || setup.sensor.rays > kMaxRangeRays) {
    result.error = "sensor rays must be in [1, " + std::to_string(kMaxRangeRays) + "]";
    return result;
  }
  if (!(setup.sensor.max_range > 0.0) || !(setup.sensor.noise_std >= 0.0) ||
      !(setup.sensor.dropout >= 0.0 && setup.sensor.dropout <= 1.0)) {
    result.error = "sensor needs max_range > 0, noise_std >= 0 and dropout in [0, 1]";
    return result;
  }
  if (robots.empty() || robots.size() > kMaxRobots) {
    result.error = "a world needs 1 to " + std::to_string(kMaxRobots) + " robots";
    return result;
  }
  if (moving.size() > kMaxMovingObstacles) {
    result.error = "at most " + std::to_string(kMaxMovingObstacles) + " moving obstacles";
    return result;
  }
  StaticScene scene = obstacles;
  const Vec2 corners[4] = {
      {0.0, 0.0}, {setup.width, 0.0}, {setup.width, setup.height}, {0.0, setup.height}};
  for (int k = 0; k < 4; ++k)
    scene.add(Segment{corners[k], corners[(k + 1) % 4]});
  // Cells of about a robot sensor's range keep ray casts to a few cells.
  const double cell = std::max(0.25, std::min(setup.sensor.max_range, 2.0));
  auto built = SceneIndex::build(std::move(scene), cell);
  if (!built.index) {
    result.error = built.error;
    return result;
  }
  World world(setup, std::move(*built.index));
  for (std::size_t i = 0; i < moving.size(); ++i) {
    if (!(moving[i].radius > 0.0)) {
      result.error = "moving obstacle " + std::to_string(i + 1) + ": radius must be > 0";
      return result;
    }
    world.moving_[i] = moving[i];
    const PathPoint p = moving[i].path.position_at(0.0);
    world.moving_position_[i] = {p.x, p.y};
  }
  world.moving_count_ = moving.size();
  for (std::size_t i = 0; i < robots.size(); ++i) {
    const RobotSetup& r = robots[i];
    if (!(r.radius > 0.0) || !(r.goal_radius > 0.0) || !finite_state(r.start)) {
      result.error = "robot " + std::to_string(i + 1) + ": radius, goal radius and start pose";
      result.error += " must be finite, radii > 0";
      return result;
    }
    world.setups_[i] = r;
    world.records_[i].state = r.start;
    world.records_[i].state.v = 0.0;
    world.records_[i].state.omega = 0.0;
  }
  world.robot_count_ = robots.size();
  result.world = std::move(world);
  return result;
}

Circle World::moving_obstacle(std::size_t i) const noexcept {
  return {moving_position_[i], moving_[i].radius};
}

bool World::all_at_goal() const noexcept {
  for (std::size_t i = 0; i < robot_count_; ++i) {
    if (!records_[i].reached_goal)
      return false;
  }
  return true;
}

bool World::touches_anything(std::size_t robot, const UnicycleState& state) noexcept {
  const Circle disc{{state.x, state.y}, setups_[robot].radius};
  if (index_.deepest_contact(disc, scratch_))
    return true;
  for (std::size_t m = 0; m < moving_count_; ++m) {
    if (disc_contact(disc, moving_obstacle(m)))
      return true;
  }
  for (std::size_t other = 0; other < robot_count_; ++other) {
    if (other == robot)
      continue;
    const auto& s = records_[other].state;
    if (disc_contact(disc, Circle{{s.x, s.y}, setups_[other].radius}))
      return true;
  }
  return false;
}

void World::step(std::span<const MotionCommand> commands) noexcept {
  const double dt = setup_.time_step;
  time_ += dt;
  ++steps_;
  for (std::size_t m = 0; m < moving_count_; ++m) {
    const PathPoint p = moving_[m].path.position_at(time_);
    moving_position_[m] = {p.x, p.y};
  }
  // Robots move one after the other in index order (deterministic); each
  // checks contacts against the others' latest poses.
  for (std::size_t i = 0; i < robot_count_; ++i) {
    RobotRecord& record = records_[i];
    if (record.reached_goal)
      continue;
    const MotionCommand command = i < commands.size() ? commands[i] : MotionCommand{};
    const UnicycleState before = record.state;
    UnicycleState after = step_unicycle(before, command, setups_[i].limits, dt);
    ++record.steps;
    if (touches_anything(i, after)) {
      if (!record.in_contact)
        ++record.contacts;
      record.in_contact = true;
      after = before;
      after.v = 0.0;
      after.omega = 0.0;
    } else {
      record.in_contact = false;
      record.path_length += std::hypot(after.x - before.x, after.y - before.y);
    }
    record.state = after;
    const Vec2 to_goal{setups_[i].goal.x - after.x, setups_[i].goal.y - after.y};
    if (length(to_goal) <= setups_[i].goal_radius) {
      record.reached_goal = true;
      record.state.v = 0.0;
      record.state.omega = 0.0;
    }
  }
}

double World::cast_from(std::size_t robot, const Ray& ray) noexcept {
  double nearest = ray.max_range;
  if (const auto hit = index_.cast(ray, scratch_))
    nearest = std::min(nearest, hit->distance);
  for (std::size_t m = 0; m < moving_count_; ++m) {
    if (const auto t = ray_hit(ray, moving_obstacle(m)))
      nearest = std::min(nearest, *t);
  }
  for (std::size_t other = 0; other < robot_count_; ++other) {
    if (other == robot)
      continue;
    const auto& s = records_[other].state;
    if (const auto t = ray_hit(ray, Circle{{s.x, s.y}, setups_[other].radius})) {
      nearest = std::min(nearest, *t);
    }
  }
  return nearest;
}

void World::sense(std::size_t robot, RangeScan& scan) noexcept {
  const RangeSensorModel& model = setup_.sensor;
  const UnicycleState& s = records_[robot].state;
  scan.rays = model.rays;
  for (std::size_t k = 0; k < model.rays; ++k) {
    // Rays start on the robot's rim, as a sensor mounted on its body would.
    const Vec2 direction = unit_from_angle(s.theta + model.angles[k]);
    const double rim = setups_[robot].radius;
    const Ray ray{Vec2{s.x, s.y} + rim * direction, direction, model.max_range};
    double d = cast_from(robot, ray);
    scan.dropped[k] = model.dropout > 0.0 && rng_.chance(model.dropout);
    if (scan.dropped[k]) {
      d = model.max_range;
    } else if (model.noise_std > 0.0) {
      d = std::clamp(d + model.noise_std * standard_normal(rng_), 0.0, model.max_range);
    }
    scan.distance[k] = d;
  }
}

}  // namespace swarm::sim
