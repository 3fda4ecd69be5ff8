#include "swarm/core/scan_motion.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <optional>

#include "scan_test_world.hpp"

namespace swarm::core {
namespace {

using test::kPi;
using test::TestWorld;

TEST(ScanMotion, AStaticWallNeverComesCloserWhateverTheRobotDoes) {
  const TestWorld world;  // wall at x = 3
  ScanMotionDetector detector;
  const ScanMotionSettings settings;
  test::WallApproach robot;
  for (int step = 0; step < 60; ++step) {
    robot.step(step, 30, world.wall_x);
    EXPECT_EQ(detector.update(world.scan(robot.x, robot.y, robot.heading, 0.1 * step), settings),
              0U)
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
