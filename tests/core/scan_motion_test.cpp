#include "swarm/core/scan_motion.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <optional>

namespace swarm::core {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kRadius = 0.2;

// A world of one wall x = wall_x (facing the robot) and one disc; rays from
// the robot's centre, readings from its rim, capped at max_range.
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

TEST(ScanMotion, AStaticWallNeverComesCloserWhateverTheRobotDoes) {
  const TestWorld world;  // wall at x = 3
  ScanMotionDetector detector;
  const ScanMotionSettings settings;
  double x = 1.0;
  double y = 5.0;
  double heading = 0.3;
  for (int step = 0; step < 60; ++step) {
    // Drive towards the wall and turn, as a robot does, 0.1 s a step.
    const double v = step < 30 ? 0.5 : 0.0;
    const double omega = step % 20 < 10 ? 1.5 : -1.5;
    heading += omega * 0.1;
    x += v * 0.1 * std::cos(heading);
    y += v * 0.1 * std::sin(heading);
    if (x > world.wall_x - kRadius - 0.3)
      x = world.wall_x - kRadius - 0.3;
    EXPECT_EQ(detector.update(world.scan(x, y, heading, 0.1 * step), settings), 0U)
        << "step " << step;
  }
}

TEST(ScanMotion, ADiscComingAtAStandingRobotIsSeenInItsSector) {
  TestWorld world;
  world.wall_x = 20.0;  // out of range
  ScanMotionDetector detector;
  const ScanMotionSettings settings;
  std::uint32_t seen = 0;
  for (int step = 0; step < 20; ++step) {
    // A disc of radius 0.3 comes from the robot's left (+y) at 0.3 m/s.
    world.disc = std::array<double, 3>{5.0, 7.0 - 0.03 * step, 0.3};
    seen |= detector.update(world.scan(5.0, 5.0, 0.0, 0.1 * step), settings);
  }
  EXPECT_EQ(seen, 1U << 2);  // sector 2: 90 degrees to the left
  // Standing still while it comes: only primitives that translate, and not
  // the ones into it (none of them drives to the left side here).
  const std::uint64_t all = (1U << kMotionPrimitives) - 1;
  const std::uint64_t evasive = evasive_actions(all, seen);
  EXPECT_EQ(evasive & (1U << static_cast<unsigned>(MotionPrimitive::kTurnLeft)), 0U);
  EXPECT_EQ(evasive & (1U << static_cast<unsigned>(MotionPrimitive::kTurnRight)), 0U);
  EXPECT_NE(evasive & (1U << static_cast<unsigned>(MotionPrimitive::kForward)), 0U);
}

TEST(ScanMotion, EvasionKeepsToTheShieldAndFallsBackToIt) {
  const auto bit = [](MotionPrimitive p) { return std::uint64_t{1} << static_cast<unsigned>(p); };
  // Something comes from ahead: nothing of the forward family; backing off.
  const std::uint64_t all = (1U << kMotionPrimitives) - 1;
  EXPECT_EQ(evasive_actions(all, 1U << 0), bit(MotionPrimitive::kBackOff));
  // From ahead while the shield allows only the turns: the turns stay.
  const std::uint64_t turns = bit(MotionPrimitive::kTurnLeft) | bit(MotionPrimitive::kTurnRight);
  EXPECT_EQ(evasive_actions(turns, 1U << 0), turns);
  // From the left: only the fast ones that do not head into it (no
  // creeping, no arc to the left); creeping when the shield allows nothing
  // faster.
  EXPECT_EQ(evasive_actions(all, 1U << 2),
            bit(MotionPrimitive::kForward) | bit(MotionPrimitive::kForwardRight));
  const std::uint64_t creeping =
      turns | bit(MotionPrimitive::kSlowForward) | bit(MotionPrimitive::kBackOff);
  EXPECT_EQ(evasive_actions(creeping, 1U << 2),
            bit(MotionPrimitive::kSlowForward) | bit(MotionPrimitive::kBackOff));
  // Nothing comes: the shield's set unchanged.
  EXPECT_EQ(evasive_actions(all, 0), all);
}

TEST(ScanMotion, ASecondUpdateAtTheSameTimeChangesNothing) {
  TestWorld world;
  world.wall_x = 20.0;
  ScanMotionDetector detector;
  const ScanMotionSettings settings;
  for (int step = 0; step < 10; ++step) {
    world.disc = std::array<double, 3>{6.5 - 0.05 * step, 5.0, 0.3};
    detector.update(world.scan(5.0, 5.0, 0.0, 0.1 * step), settings);
  }
  const std::uint32_t now = detector.approaching();
  EXPECT_EQ(now, 1U);  // ahead
  world.disc = std::array<double, 3>{5.6, 5.0, 0.3};
  EXPECT_EQ(detector.update(world.scan(5.0, 5.0, 0.0, 0.9), settings), now);
}

}  // namespace
}  // namespace swarm::core
