// A test world for scans: one wall x = wall_x (facing the robot) and one
// disc; 24 rays from the robot's centre, readings from its rim, capped at
// max_range (scan_motion_test, mover_tracker_test).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <optional>

#include "swarm/core/navigation_encoding.hpp"

namespace swarm::core::test {

constexpr double kPi = std::numbers::pi;
constexpr double kRadius = 0.2;

struct TestWorld {
  double wall_x = 3.0;
  std::optional<std::array<double, 3>> disc;  // x, y, radius

  NavigationObservation scan(double x, double y, double heading, double time) const {
    NavigationObservation o;
    o.rays = 24;
    o.max_range = 2.0;
    o.x = x;
    o.y = y;
    o.heading = heading;
    o.time = time;
    o.robot_radius = kRadius;
    for (std::size_t k = 0; k < o.rays; ++k) {
      o.angle[k] = 2.0 * kPi * static_cast<double>(k) / 24.0;
      const double dx = std::cos(heading + o.angle[k]);
      const double dy = std::sin(heading + o.angle[k]);
      double t = 1e9;
      if (dx > 1e-9)
        t = (wall_x - x) / dx;
      if (disc) {
        const auto [cx, cy, r] = *disc;
        const double ax = x - cx;
        const double ay = y - cy;
        const double b = ax * dx + ay * dy;
        const double c = ax * ax + ay * ay - r * r;
        const double disc_root = b * b - c;
        if (disc_root >= 0.0) {
          const double hit = -b - std::sqrt(disc_root);
          if (hit >= 0.0)
            t = std::min(t, hit);
        }
      }
      o.range[k] = std::min(o.max_range, t - kRadius);
    }
    return o;
  }
};

// A robot driving towards the wall for `driving_steps` steps of 0.1 s,
// then standing, turning to and fro all along (as a robot does), and kept
// 0.3 m short of the wall.
struct WallApproach {
  double x = 1.0;
  double y = 5.0;
  double heading = 0.3;

  void step(int step, int driving_steps, double wall_x) {
    const double v = step < driving_steps ? 0.5 : 0.0;
    const double omega = step % 20 < 10 ? 1.5 : -1.5;
    heading += omega * 0.1;
    x += v * 0.1 * std::cos(heading);
    y += v * 0.1 * std::sin(heading);
    x = std::min(x, wall_x - kRadius - 0.3);
  }
};

}  // namespace swarm::core::test
