#include "swarm/sim/episode_runner.hpp"

#include <algorithm>
#include <cmath>

namespace swarm::sim {

namespace {

// Trace capacity reserved up front; a longer trace grows the buffer.
constexpr std::size_t kMaxReservedTracePoints = std::size_t{1} << 22;

}  // namespace

void observe(World& world, std::size_t robot, Observation& observation) noexcept {
  observation.robot = static_cast<std::uint32_t>(robot);
  observation.time = world.time();
  world.sense(robot, observation.scan);
  observation.sensor = &world.setup().sensor;
  observation.self = world.robot(robot).state;
  observation.goal = world.robot_setup(robot).goal;
  observation.goal_radius = world.robot_setup(robot).goal_radius;
  observation.radius = world.robot_setup(robot).radius;
  observation.max_speed = world.robot_setup(robot).limits.max_speed;
  observation.max_turn_rate = world.robot_setup(robot).limits.max_turn_rate;
  observation.contacts = world.robot(robot).contacts;
  observation.in_contact = world.robot(robot).in_contact;
  observation.reached_goal = world.robot(robot).reached_goal;
}

std::size_t gather_neighbours(const World& world, std::size_t robot, double range,
                              std::span<NeighbourMessage> out) noexcept {
  std::size_t written = 0;
  const UnicycleState& self = world.robot(robot).state;
  const double range_squared = range * range;
  for (std::size_t other = 0; other < world.robot_count() && written < out.size(); ++other) {
    if (other == robot)
      continue;
    const RobotRecord& r = world.robot(other);
    const double dx = r.state.x - self.x;
    const double dy = r.state.y - self.y;
    if (dx * dx + dy * dy > range_squared)
      continue;
    out[written++] = {static_cast<std::uint32_t>(other),
                      {r.state.x, r.state.y},
                      r.state.theta,
                      r.state.v,
                      r.reached_goal};
  }
  return written;
}

EpisodeRunner::EpisodeRunner(const EpisodeRunSettings& settings) : settings_(settings) {
  settings_.max_robots = std::clamp<std::size_t>(settings_.max_robots, 1, kMaxRobots);
  settings_.trace_every = std::max<std::uint32_t>(settings_.trace_every, 1);
  commands_.resize(settings_.max_robots);
  results_.resize(settings_.max_robots);
  if (settings_.record_trace) {
    const std::size_t points =
        (std::size_t{settings_.step_limit} / settings_.trace_every + 2) * settings_.max_robots;
    trace_.reserve(std::min(points, kMaxReservedTracePoints));
  }
}

void EpisodeRunner::record(const World& world, std::uint32_t step) {
  for (std::size_t i = 0; i < world.robot_count(); ++i) {
    const UnicycleState& s = world.robot(i).state;
    trace_.push_back({step, static_cast<std::uint32_t>(i), s.x, s.y, s.theta});
  }
}

EpisodeOutcome EpisodeRunner::run(World& world, std::span<RobotController* const> controllers) {
  const std::size_t robots =
      std::min({world.robot_count(), controllers.size(), settings_.max_robots});
  trace_.clear();
  const bool hearing = settings_.communication_range > 0.0;
  observation_.neighbours = {};
  for (std::size_t i = 0; i < robots; ++i) {
    observe(world, i, observation_);
    if (hearing) {
      const std::size_t heard =
          gather_neighbours(world, i, settings_.communication_range, neighbours_);
      observation_.neighbours = {neighbours_.data(), heard};
    }
    controllers[i]->start_episode(observation_);
  }
  if (settings_.record_trace)
    record(world, 0);

  std::uint32_t step = 0;
  bool last_recorded = true;
  std::fill(finished_.begin(), finished_.end(), false);
  const auto finish = [&](std::size_t i) {
    finished_[i] = true;
    observation_.neighbours = {};
    observe(world, i, observation_);
    controllers[i]->finish_episode(observation_);
  };
  while (step < settings_.step_limit && !world.all_at_goal()) {
    for (std::size_t i = 0; i < robots; ++i) {
      if (world.robot(i).reached_goal) {
        if (!finished_[i])
          finish(i);
        commands_[i] = {};
        continue;
      }
      observe(world, i, observation_);
      if (hearing) {
        const std::size_t heard =
            gather_neighbours(world, i, settings_.communication_range, neighbours_);
        observation_.neighbours = {neighbours_.data(), heard};
      }
      commands_[i] = controllers[i]->decide(observation_);
    }
    world.step({commands_.data(), robots});
    ++step;
    record_step(world, step, last_recorded);
  }
  for (std::size_t i = 0; i < robots; ++i) {
    if (!finished_[i])
      finish(i);
  }
  return finish_run(world, robots, step, last_recorded, false);
}

void EpisodeRunner::record_step(const World& world, std::uint32_t step, bool& last_recorded) {
  last_recorded = false;
  if (settings_.record_trace && step % settings_.trace_every == 0) {
    record(world, step);
    last_recorded = true;
  }
}

EpisodeOutcome EpisodeRunner::finish_run(const World& world, std::size_t robots, std::uint32_t step,
                                         bool last_recorded, bool failed) {
  if (settings_.record_trace && !last_recorded)
    record(world, step);
  for (std::size_t i = 0; i < robots; ++i) {
    const RobotRecord& r = world.robot(i);
    results_[i] = {r.steps, r.reached_goal, r.contacts, r.path_length, r.contacts_by_kind};
  }
  return {step, world.all_at_goal(), failed, {results_.data(), robots}, trace_};
}

EpisodeOutcome EpisodeRunner::run(World& world, RemoteSwarm& remote) {
  const std::size_t robots = std::min(world.robot_count(), settings_.max_robots);
  if (observations_.size() < robots)
    observations_.resize(settings_.max_robots);
  trace_.clear();
  const auto observe_all = [&] {
    for (std::size_t i = 0; i < robots; ++i) {
      observations_[i].neighbours = {};
      observe(world, i, observations_[i]);
    }
  };
  observe_all();
  bool failed = !remote.start_episode({observations_.data(), robots}, settings_.record_trace);
  if (settings_.record_trace)
    record(world, 0);
  std::uint32_t step = 0;
  bool last_recorded = true;
  while (!failed && step < settings_.step_limit && !world.all_at_goal()) {
    if (step > 0)
      observe_all();
    if (!remote.exchange({observations_.data(), robots}, {commands_.data(), robots})) {
      failed = true;
      break;
    }
    world.step({commands_.data(), robots});
    ++step;
    record_step(world, step, last_recorded);
  }
  return finish_run(world, robots, step, last_recorded, failed);
}

}  // namespace swarm::sim
