// Differential-drive (unicycle) robot kinematics with speed, turn-rate and
// acceleration limits, integrated exactly along the arc of one fixed time
// step; and the conversion between (v, omega) and two wheel speeds.
#pragma once

namespace swarm::sim {

struct UnicycleLimits {
  double max_speed = 0.5;                 // |v| in m/s
  double max_turn_rate = 2.0;             // |omega| in rad/s
  double max_acceleration = 1.0;          // |dv/dt| in m/s^2
  double max_angular_acceleration = 6.0;  // |domega/dt| in rad/s^2
};

struct UnicycleState {
  double x = 0.0;      // m
  double y = 0.0;      // m
  double theta = 0.0;  // rad, in (-pi, pi]
  double v = 0.0;      // m/s, along the heading
  double omega = 0.0;  // rad/s, counter-clockwise positive
};

struct MotionCommand {
  double v = 0.0;      // wanted speed, m/s
  double omega = 0.0;  // wanted turn rate, rad/s
};

// Angle wrapped to (-pi, pi].
double wrap_angle(double angle) noexcept;

// One step of dt seconds: the speeds move towards the command by at most
// the acceleration limits times dt and stay within the speed limits; the
// pose then follows the exact arc for the new (v, omega).
UnicycleState step_unicycle(const UnicycleState& state, const MotionCommand& command,
                            const UnicycleLimits& limits, double dt) noexcept;

struct WheelSpeeds {
  double left = 0.0;   // m/s at the wheel rim
  double right = 0.0;  // m/s
};

// v = (right + left) / 2, omega = (right - left) / wheel_base.
WheelSpeeds wheel_speeds_from(const MotionCommand& command, double wheel_base) noexcept;
MotionCommand motion_from(const WheelSpeeds& wheels, double wheel_base) noexcept;

}  // namespace swarm::sim
