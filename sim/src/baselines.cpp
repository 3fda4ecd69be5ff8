#include "swarm/sim/baselines.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace swarm::sim {

namespace {

// Turn towards a wanted heading; drive slower the larger the error.
MotionCommand steer(double heading_error, double max_speed, double heading_gain) noexcept {
  return {max_speed * std::max(0.0, std::cos(heading_error)), heading_gain * heading_error};
}

}  // namespace

MotionCommand PotentialFieldController::decide(const Observation& o) {
  const Vec2 position{o.self.x, o.self.y};
  const Vec2 to_goal = o.goal - position;
  const double goal_distance = length(to_goal);
  Vec2 force{0.0, 0.0};
  if (goal_distance > 0.0)
    force = (gains_.attraction / goal_distance) * to_goal;
  for (std::size_t k = 0; k < o.scan.rays; ++k) {
    const double r = std::max(o.scan.distance[k], 0.05);
    if (r >= gains_.influence || o.scan.dropped[k])
      continue;
    const double push = gains_.repulsion * (1.0 / r - 1.0 / gains_.influence) / (r * r);
    force = force - push * unit_from_angle(o.self.theta + o.sensor->angles[k]);
  }
  const double error = wrap_angle(std::atan2(force.y, force.x) - o.self.theta);
  MotionCommand command = steer(error, gains_.max_speed, gains_.heading_gain);
  command.v *= std::min(1.0, goal_distance);  // slow down near the goal
  return command;
}

void Bug2Controller::start_episode(const Observation& first) {
  start_ = {first.self.x, first.self.y};
  following_ = false;
  hit_distance_ = 0.0;
  followed_for_ = 0.0;
}

double Bug2Controller::reading_towards(const Observation& o, double relative_angle) const noexcept {
  double best = std::numeric_limits<double>::infinity();
  double reading = o.sensor->max_range;
  for (std::size_t k = 0; k < o.scan.rays; ++k) {
    const double gap = std::fabs(wrap_angle(o.sensor->angles[k] - relative_angle));
    if (gap < best) {
      best = gap;
      reading = o.scan.distance[k];
    }
  }
  return reading;
}

MotionCommand Bug2Controller::decide(const Observation& o) {
  const Vec2 position{o.self.x, o.self.y};
  const Vec2 to_goal = o.goal - position;
  const double goal_distance = length(to_goal);
  const double goal_bearing = wrap_angle(std::atan2(to_goal.y, to_goal.x) - o.self.theta);
  // Ahead: the front ray, and the two rays beside it where a reading this
  // close is on the disc's way (sparse rays miss corners between them).
  const double front =
      std::min({reading_towards(o, 0.0), reading_towards(o, std::numbers::pi / 4.0) * 0.8,
                reading_towards(o, -std::numbers::pi / 4.0) * 0.8});
  if (!following_) {
    if (front < settings_.obstacle_ahead) {
      following_ = true;
      hit_distance_ = goal_distance;
      followed_for_ = 0.0;
      last_time_ = o.time;
    } else {
      return steer(goal_bearing, settings_.max_speed, settings_.heading_gain);
    }
  }
  followed_for_ += o.time - last_time_;
  last_time_ = o.time;
  // Leave the wall on the M-line, closer to the goal than the hit point,
  // with the way to the goal free.
  const Vec2 m_line = o.goal - start_;
  const double m_length = length(m_line);
  const double off_line =
      m_length > 0.0 ? std::fabs(cross(m_line, position - start_)) / m_length : 0.0;
  if (followed_for_ > 1.0 && off_line < settings_.m_line_tolerance &&
      goal_distance < hit_distance_ - 0.2 &&
      reading_towards(o, goal_bearing) > 2.0 * settings_.obstacle_ahead) {
    following_ = false;
    return steer(goal_bearing, settings_.max_speed, settings_.heading_gain);
  }
  if (followed_for_ > settings_.give_up_after &&
      reading_towards(o, goal_bearing) > 2.0 * settings_.obstacle_ahead) {
    following_ = false;
    start_ = position;  // a new M-line from here
    return steer(goal_bearing, settings_.max_speed, settings_.heading_gain);
  }
  // Follow the boundary with the obstacle on the right.
  if (front < settings_.obstacle_ahead)
    return {0.0, settings_.heading_gain * 0.5};
  const double right = reading_towards(o, -std::numbers::pi / 2.0);
  const double front_right = reading_towards(o, -std::numbers::pi / 4.0);
  const double wall = std::min(right, front_right / std::sqrt(2.0));
  if (wall >= o.sensor->max_range * 0.95) {
    return {0.5 * settings_.max_speed, -1.0};  // lost the wall: turn right to find it
  }
  const double error = settings_.wall_distance - wall;  // > 0: too close, turn left
  return {0.6 * settings_.max_speed, std::clamp(4.0 * error, -1.5, 1.5)};
}

}  // namespace swarm::sim
