#include "swarm/core/mover_tracker.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <optional>

#include "scan_test_world.hpp"

namespace swarm::core {
namespace {

using test::TestWorld;

constexpr std::uint64_t bit(MotionPrimitive p) {
  return std::uint64_t{1} << static_cast<unsigned>(p);
}
constexpr std::uint64_t kAll = (std::uint64_t{1} << kMotionPrimitives) - 1;

bool any_moving(const MoverTracker& tracker) {
  for (const auto& t : tracker.tracks()) {
    if (t.live && t.mover)
      return true;
  }
  return false;
}

TEST(MoverTracker, AStaticWallNeverMovesInWhateverTheRobotDoes) {
  const TestWorld world;  // wall at x = 3
  MoverTracker tracker;
  const MoverTrackerSettings settings;
  test::WallApproach robot;
  for (int step = 0; step < 80; ++step) {
    robot.step(step, 40, world.wall_x);
    const NavigationObservation o = world.scan(robot.x, robot.y, robot.heading, 0.1 * step);
    EXPECT_EQ(tracker.update(o, settings), 0U) << "step " << step;
    EXPECT_FALSE(any_moving(tracker)) << "step " << step;
    EXPECT_EQ(tracker.clear_actions(kAll, o, 0.5, 2.0, 0.5, settings), kAll) << "step " << step;
  }
}

// A disc of radius 0.25 crossing the x axis at x = 1.2, at 0.2 m/s, in front
// of a robot standing at (robot_x, 0) facing +x.
struct Crossing {
  TestWorld world;
  MoverTracker tracker;
  MoverTrackerSettings settings;
  NavigationObservation last;
  double robot_x = 0.0;

  explicit Crossing(double x = 0.0) : robot_x(x) { world.wall_x = 20.0; }  // out of range
  void run_until(double end_time) {
    for (int step = 0; 0.1 * step <= end_time + 1e-9; ++step) {
      const double time = 0.1 * step;
      world.disc = std::array<double, 3>{1.2, -1.2 + 0.2 * time, 0.25};
      last = world.scan(robot_x, 0.0, 0.0, time);
      tracker.update(last, settings);
    }
  }
};

// 24 rays put one or two on the disc at 1.2 m (0.31 m apart): its centre
// jumps as rays come and go, so a single velocity is within 0.25 m/s
// and the mean over seconds within a few cm/s.
TEST(MoverTracker, ADiscCrossingAheadIsTrackedWithItsVelocity) {
  Crossing c;
  c.run_until(2.0);
  double sum_vx = 0.0;
  double sum_vy = 0.0;
  int samples = 0;
  for (int step = 21; step <= 50; ++step) {
    const double time = 0.1 * step;
    c.world.disc = std::array<double, 3>{1.2, -1.2 + 0.2 * time, 0.25};
    c.last = c.world.scan(0.0, 0.0, 0.0, time);
    c.tracker.update(c.last, c.settings);
    int moving = 0;
    for (const auto& t : c.tracker.tracks()) {
      if (!t.live || !t.mover)
        continue;
      ++moving;
      EXPECT_NEAR(t.x, 1.2, 0.2) << "t " << time;
      EXPECT_NEAR(t.y, -1.2 + 0.2 * time, 0.25) << "t " << time;
      EXPECT_NEAR(t.vx, 0.0, 0.25) << "t " << time;
      EXPECT_NEAR(t.vy, 0.2, 0.25) << "t " << time;
      sum_vx += t.vx;
      sum_vy += t.vy;
      ++samples;
    }
    EXPECT_EQ(moving, 1) << "t " << time;  // one track for the one disc
  }
  ASSERT_GT(samples, 0);
  EXPECT_NEAR(sum_vx / samples, 0.0, 0.05);
  EXPECT_NEAR(sum_vy / samples, 0.2, 0.05);
}

TEST(MoverTracker, DrivingIntoTheDiscsWayIsMaskedBackingOffIsNot) {
  Crossing c(0.5);  // 0.7 m from the disc's line
  c.run_until(3.5);
  const std::uint64_t clear = c.tracker.clear_actions(kAll, c.last, 0.5, 2.0, 0.5, c.settings);
  // Forward for 2 s ends where the disc will be; for 0.5 s and standing
  // there (0.45 m from its line) within its reach along the line in 2 s.
  EXPECT_EQ(clear & bit(MotionPrimitive::kForward), 0U);
  EXPECT_EQ(clear & bit(MotionPrimitive::kSlowForward), 0U);
  // Backing off (0.3 m in 2 s) keeps clear.
  EXPECT_NE(clear & bit(MotionPrimitive::kBackOff), 0U);
  // Only the primitives it was given.
  EXPECT_EQ(
      c.tracker.clear_actions(bit(MotionPrimitive::kBackOff), c.last, 0.5, 2.0, 0.5, c.settings),
      bit(MotionPrimitive::kBackOff));
}

TEST(MoverTracker, FarFromTheDiscsLineEverythingIsClear) {
  Crossing c(-0.6);  // 1.8 m from its line
  c.run_until(3.5);
  ASSERT_TRUE(any_moving(c.tracker));
  EXPECT_EQ(c.tracker.clear_actions(kAll, c.last, 0.5, 2.0, 0.5, c.settings) &
                ~bit(MotionPrimitive::kForward),
            kAll & ~bit(MotionPrimitive::kForward));
}

TEST(MoverTracker, WhenNothingIsClearTheBestEscapesAreKept) {
  // A disc coming straight at a standing robot from 1 m at 0.3 m/s.
  TestWorld world;
  world.wall_x = 20.0;
  MoverTracker tracker;
  const MoverTrackerSettings settings;
  NavigationObservation o;
  for (int step = 0; step <= 20; ++step) {
    const double time = 0.1 * step;
    world.disc = std::array<double, 3>{0.0, 1.6 - 0.3 * time, 0.25};
    o = world.scan(0.0, 0.0, 0.0, time);  // heading +x: the disc comes from the left
    tracker.update(o, settings);
  }
  ASSERT_TRUE(any_moving(tracker));
  const std::uint64_t clear = tracker.clear_actions(kAll, o, 0.5, 2.0, 0.5, settings);
  EXPECT_NE(clear, 0U);
  // Standing (turning on the spot) lets it hit; driving away across its line is the escape.
  EXPECT_EQ(clear & bit(MotionPrimitive::kTurnLeft), 0U);
  EXPECT_NE(clear & bit(MotionPrimitive::kForward), 0U);
}

TEST(MoverTracker, ResetForgetsTracksAndBadPosesChangeNothing) {
  Crossing c;
  c.run_until(3.5);
  NavigationObservation bad = c.last;
  bad.x = std::nan("");
  bad.time += 0.1;
  EXPECT_EQ(c.tracker.update(bad, c.settings), 0U);
  EXPECT_TRUE(any_moving(c.tracker));
  c.tracker.reset();
  EXPECT_FALSE(any_moving(c.tracker));
  EXPECT_EQ(c.tracker.clear_actions(kAll, c.last, 0.5, 2.0, 0.5, c.settings), kAll);
}

TEST(MoverTracker, SettingsAreChecked) {
  EXPECT_EQ(validate_movers(MoverTrackerSettings{}), std::nullopt);
  MoverTrackerSettings s;
  s.horizon = 0.0;
  EXPECT_NE(validate_movers(s), std::nullopt);
  s = MoverTrackerSettings{};
  s.gate = std::nan("");
  EXPECT_NE(validate_movers(s), std::nullopt);
  s = MoverTrackerSettings{};
  s.clearance = -0.1;
  EXPECT_NE(validate_movers(s), std::nullopt);
}

}  // namespace
}  // namespace swarm::core
