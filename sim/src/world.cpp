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

// Above this many robots and moving obstacles the dynamic grid beats
// testing them all (measured with bench/sim_bench).
constexpr std::size_t kDynamicGridThreshold = 32;
// Most cells of the dynamic grid per disc in it (its rebuild clears every
// cell each step).
constexpr std::size_t kDynamicGridCellsPerDisc = 8;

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

  for (std::size_t k = 0; k < setup.sensor.rays; ++k) {
    world.ray_cos_[k] = std::cos(setup.sensor.angles[k]);
    world.ray_sin_[k] = std::sin(setup.sensor.angles[k]);
  }
  for (const RobotSetup& r : robots) {
    world.largest_dynamic_radius_ = std::max(world.largest_dynamic_radius_, r.radius);
    world.largest_robot_step_ =
        std::max(world.largest_robot_step_, std::abs(r.limits.max_speed) * setup.time_step);
  }
  for (const MovingObstacle& m : moving)
    world.largest_dynamic_radius_ = std::max(world.largest_dynamic_radius_, m.radius);
  DynamicGrid& grid = world.grid_;
  grid.enabled = robots.size() + moving.size() > kDynamicGridThreshold;
  if (grid.enabled) {
    // Cells of about a sensing reach, fewer when the arena is large.
    grid.cell_size = std::max(1.0, 0.5 * setup.sensor.max_range);
    const auto most_cells =
        static_cast<double>(kDynamicGridCellsPerDisc * (robots.size() + moving.size()));
    while (std::ceil(setup.width / grid.cell_size) * std::ceil(setup.height / grid.cell_size) >
           most_cells)
      grid.cell_size *= 1.5;
    grid.columns = static_cast<std::size_t>(std::ceil(setup.width / grid.cell_size));
    grid.rows = static_cast<std::size_t>(std::ceil(setup.height / grid.cell_size));
    grid.cell_start.assign(grid.columns * grid.rows + 1, 0);
    world.index_dynamic_discs();
  }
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

Circle World::dynamic_disc(std::size_t item) const noexcept {
  if (item < kMaxRobots) {
    const UnicycleState& s = records_[item].state;
    return {{s.x, s.y}, setups_[item].radius};
  }
  return moving_obstacle(item - kMaxRobots);
}

void World::index_dynamic_discs() noexcept {
  DynamicGrid& g = grid_;
  const auto cell_of = [&g](Vec2 p) {
    const auto clamp_cell = [&g](double v, std::size_t cells) {
      const double c = std::floor(v / g.cell_size);
      if (!(c >= 0.0))
        return std::size_t{0};
      return std::min(static_cast<std::size_t>(c), cells - 1);
    };
    return static_cast<std::uint32_t>(clamp_cell(p.y, g.rows) * g.columns +
                                      clamp_cell(p.x, g.columns));
  };
  // Counting sort by cell: items are robots 0.. and moving obstacles
  // kMaxRobots + m.
  std::fill(g.cell_start.begin(), g.cell_start.end(), 0U);
  const std::size_t total = robot_count_ + moving_count_;
  for (std::size_t n = 0; n < total; ++n) {
    const std::size_t item = n < robot_count_ ? n : kMaxRobots + (n - robot_count_);
    g.cell_of[n] = cell_of(dynamic_disc(item).center);
    ++g.cell_start[g.cell_of[n] + 1];
  }
  for (std::size_t c = 1; c < g.cell_start.size(); ++c)
    g.cell_start[c] += g.cell_start[c - 1];
  // Fill back to front so that each cell keeps item order.
  for (std::size_t n = total; n-- > 0;) {
    const std::size_t item = n < robot_count_ ? n : kMaxRobots + (n - robot_count_);
    // cell_start[c + 1] counts down to cell_start[c] as the cell fills.
    g.items[--g.cell_start[g.cell_of[n] + 1]] = static_cast<std::uint16_t>(item);
  }
  // Now cell_start[c + 1] is the first item of cell c: shift back by one.
  for (std::size_t c = 0; c + 1 < g.cell_start.size(); ++c)
    g.cell_start[c] = g.cell_start[c + 1];
  g.cell_start.back() = static_cast<std::uint32_t>(total);
}

std::size_t World::dynamic_discs_near(Vec2 centre, double reach, std::size_t skip) noexcept {
  std::size_t found = 0;
  const auto consider = [&](std::size_t item) {
    if (item == skip)
      return;
    const Circle disc = dynamic_disc(item);
    const Vec2 d = disc.center - centre;
    const double limit = reach + disc.radius;
    if (dot(d, d) <= limit * limit) {
      candidate_items_[found] = static_cast<std::uint16_t>(item);
      candidates_[found++] = disc;
    }
  };
  if (!grid_.enabled) {
    for (std::size_t m = 0; m < moving_count_; ++m)
      consider(kMaxRobots + m);
    for (std::size_t other = 0; other < robot_count_; ++other)
      consider(other);
    return found;
  }
  const DynamicGrid& g = grid_;
  const double widen = reach + largest_dynamic_radius_ + largest_robot_step_;
  const auto cell_range = [&g](double low, double high, std::size_t cells) {
    const auto to_cell = [&g, cells](double v) {
      const double c = std::floor(v / g.cell_size);
      if (!(c >= 0.0))
        return std::size_t{0};
      return std::min(static_cast<std::size_t>(c), cells - 1);
    };
    return std::pair{to_cell(low), to_cell(high)};
  };
  const auto [first_column, last_column] =
      cell_range(centre.x - widen, centre.x + widen, g.columns);
  const auto [first_row, last_row] = cell_range(centre.y - widen, centre.y + widen, g.rows);
  for (std::size_t row = first_row; row <= last_row; ++row) {
    for (std::size_t column = first_column; column <= last_column; ++column) {
      const std::size_t cell = row * g.columns + column;
      for (std::uint32_t k = g.cell_start[cell]; k < g.cell_start[cell + 1]; ++k)
        consider(g.items[k]);
    }
  }
  return found;
}

std::optional<ContactKind> World::touches_anything(std::size_t robot,
                                                   const UnicycleState& state) noexcept {
  const Circle disc{{state.x, state.y}, setups_[robot].radius};
  if (index_.deepest_contact(disc, scratch_))
    return ContactKind::kStatic;
  const std::size_t near = dynamic_discs_near(disc.center, disc.radius, robot);
  for (std::size_t n = 0; n < near; ++n) {
    if (!disc_contact(disc, candidates_[n]))
      continue;
    const std::size_t item = candidate_items_[n];
    if (item >= kMaxRobots)
      return ContactKind::kMovingObstacle;
    return records_[item].reached_goal ? ContactKind::kRobotAtGoal : ContactKind::kRobot;
  }
  return std::nullopt;
}

void World::step(std::span<const MotionCommand> commands) noexcept {
  const double dt = setup_.time_step;
  time_ += dt;
  ++steps_;
  for (std::size_t m = 0; m < moving_count_; ++m) {
    const PathPoint p = moving_[m].path.position_at(time_);
    moving_position_[m] = {p.x, p.y};
  }
  if (grid_.enabled)
    index_dynamic_discs();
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
    if (const std::optional<ContactKind> touched = touches_anything(i, after)) {
      if (!record.in_contact) {
        ++record.contacts;
        ++record.contacts_by_kind[static_cast<std::size_t>(*touched)];
      }
      record.in_contact = true;
      // Blocked: back to the position before the step, speed zero; the
      // turn is kept (a disc turning on the spot cannot touch anything new).
      after.x = before.x;
      after.y = before.y;
      after.v = 0.0;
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

void World::sense(std::size_t robot, RangeScan& scan) noexcept {
  const RangeSensorModel& model = setup_.sensor;
  const UnicycleState& s = records_[robot].state;
  const double rim = setups_[robot].radius;
  // Only the robots and moving obstacles within reach can be seen.
  const Vec2 centre{s.x, s.y};
  const std::size_t near = dynamic_discs_near(centre, rim + model.max_range, robot);
  const double heading_cos = std::cos(s.theta);
  const double heading_sin = std::sin(s.theta);
  scan.rays = model.rays;
  for (std::size_t k = 0; k < model.rays; ++k) {
    // Rays start on the robot's rim, as a sensor mounted on its body would.
    const Vec2 direction{heading_cos * ray_cos_[k] - heading_sin * ray_sin_[k],
                         heading_sin * ray_cos_[k] + heading_cos * ray_sin_[k]};
    const Ray ray{centre + rim * direction, direction, model.max_range};
    double d = model.max_range;
    if (const auto hit = index_.cast(ray, scratch_))
      d = std::min(d, hit->distance);
    for (std::size_t n = 0; n < near; ++n) {
      if (const auto t = ray_hit(ray, candidates_[n]))
        d = std::min(d, *t);
    }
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
