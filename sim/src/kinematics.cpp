#include "swarm/sim/kinematics.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace swarm::sim {
namespace {

// Moves `current` towards `target` by at most `max_change`.
double approach(double current, double target, double max_change) noexcept {
  return current + std::clamp(target - current, -max_change, max_change);
}

}  // namespace

double wrap_angle(double angle) noexcept {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  double wrapped = std::fmod(angle + std::numbers::pi, kTwoPi);
  if (wrapped <= 0.0)
    wrapped += kTwoPi;
  return wrapped - std::numbers::pi;
}

UnicycleState step_unicycle(const UnicycleState& state, const MotionCommand& command,
                            const UnicycleLimits& limits, double dt) noexcept {
  UnicycleState next = state;
  const double v_target = std::clamp(command.v, -limits.max_speed, limits.max_speed);
  const double omega_target =
      std::clamp(command.omega, -limits.max_turn_rate, limits.max_turn_rate);
  next.v = approach(state.v, v_target, limits.max_acceleration * dt);
  next.omega = approach(state.omega, omega_target, limits.max_angular_acceleration * dt);
  const double turn = next.omega * dt;
  if (std::fabs(turn) < 1e-9) {
    // Straight line (the arc formula's limit as omega -> 0).
    next.x += next.v * dt * std::cos(state.theta + 0.5 * turn);
    next.y += next.v * dt * std::sin(state.theta + 0.5 * turn);
  } else {
    const double radius = next.v / next.omega;
    next.x += radius * (std::sin(state.theta + turn) - std::sin(state.theta));
    next.y -= radius * (std::cos(state.theta + turn) - std::cos(state.theta));
  }
  next.theta = wrap_angle(state.theta + turn);
  return next;
}

WheelSpeeds wheel_speeds_from(const MotionCommand& command, double wheel_base) noexcept {
  const double half = 0.5 * command.omega * wheel_base;
  return {command.v - half, command.v + half};
}

MotionCommand motion_from(const WheelSpeeds& wheels, double wheel_base) noexcept {
  return {0.5 * (wheels.right + wheels.left), (wheels.right - wheels.left) / wheel_base};
}

}  // namespace swarm::sim
