#include "swarm/sim/waypoint_path.hpp"

#include <gtest/gtest.h>

#include <limits>

namespace swarm::sim {
namespace {

WaypointPath path(std::initializer_list<PathPoint> points, double speed, PathMode mode) {
  auto result = WaypointPath::make(points.begin(), points.size(), speed, mode);
  EXPECT_TRUE(result.path.has_value()) << result.error;
  return *result.path;
}

void expect_at(const PathPoint& p, double x, double y) {
  EXPECT_NEAR(p.x, x, 1e-12);
  EXPECT_NEAR(p.y, y, 1e-12);
}

TEST(WaypointPath, BackAndForthGoesUpAndDown) {
  // The paper's obstacles moving up and down: 0..2 m at 0.5 m/s.
  const auto p = path({{1.0, 0.0}, {1.0, 2.0}}, 0.5, PathMode::kBackAndForth);
  expect_at(p.position_at(0.0), 1.0, 0.0);
  expect_at(p.position_at(2.0), 1.0, 1.0);
  expect_at(p.position_at(4.0), 1.0, 2.0);
  expect_at(p.position_at(5.0), 1.0, 1.5);  // on the way back
  expect_at(p.position_at(8.0), 1.0, 0.0);  // one full cycle: 4 m
  expect_at(p.position_at(9.0), 1.0, 0.5);
  EXPECT_DOUBLE_EQ(p.cycle_length(), 4.0);
  expect_at(p.velocity_at(1.0), 0.0, 0.5);
  expect_at(p.velocity_at(5.0), 0.0, -0.5);
}

TEST(WaypointPath, LoopClosesBackToTheFirstWaypoint) {
  // A 2 x 1 rectangle at 1 m/s: perimeter 6 m.
  const auto p = path({{0, 0}, {2, 0}, {2, 1}, {0, 1}}, 1.0, PathMode::kLoop);
  expect_at(p.position_at(1.0), 1.0, 0.0);
  expect_at(p.position_at(2.5), 2.0, 0.5);
  expect_at(p.position_at(4.0), 1.0, 1.0);
  expect_at(p.position_at(5.5), 0.0, 0.5);  // on the closing segment
  expect_at(p.position_at(6.0), 0.0, 0.0);
  expect_at(p.position_at(7.0), 1.0, 0.0);
  EXPECT_DOUBLE_EQ(p.cycle_length(), 6.0);
  expect_at(p.velocity_at(5.5), 0.0, -1.0);
}

TEST(WaypointPath, MultiSegmentBackAndForthReversesAtTheEnd) {
  const auto p = path({{0, 0}, {3, 0}, {3, 4}}, 1.0, PathMode::kBackAndForth);  // 7 m
  expect_at(p.position_at(5.0), 3.0, 2.0);
  expect_at(p.position_at(7.0), 3.0, 4.0);
  expect_at(p.position_at(9.0), 3.0, 2.0);
  expect_at(p.position_at(12.0), 2.0, 0.0);
  expect_at(p.position_at(14.0), 0.0, 0.0);
}

TEST(WaypointPath, StillObstaclesAndDegenerateCases) {
  const auto fixed = WaypointPath::fixed_at({4.0, 5.0});
  expect_at(fixed.position_at(100.0), 4.0, 5.0);
  expect_at(fixed.velocity_at(100.0), 0.0, 0.0);
  const auto stopped = path({{0, 0}, {1, 0}}, 0.0, PathMode::kLoop);
  expect_at(stopped.position_at(3.0), 0.0, 0.0);
  const auto same_point = path({{2, 2}, {2, 2}}, 1.0, PathMode::kBackAndForth);
  expect_at(same_point.position_at(3.0), 2.0, 2.0);
  const auto repeated = path({{0, 0}, {0, 0}, {2, 0}}, 1.0, PathMode::kBackAndForth);
  expect_at(repeated.position_at(1.0), 1.0, 0.0);
  expect_at(path({{0, 0}, {1, 0}}, 1.0, PathMode::kLoop).position_at(-5.0), 0.0, 0.0);
}

TEST(WaypointPath, RejectsBadPathsNamingTheProblem) {
  const PathPoint none[1] = {};
  EXPECT_EQ(WaypointPath::make(none, 0, 1.0, PathMode::kLoop).error,
            "a path needs 1 to 32 waypoints, got 0");
  const PathPoint two[2] = {{0, 0}, {1, 1}};
  EXPECT_EQ(WaypointPath::make(two, 2, -1.0, PathMode::kLoop).error,
            "path speed must be a finite number >= 0");
  EXPECT_EQ(
      WaypointPath::make(two, 2, std::numeric_limits<double>::infinity(), PathMode::kLoop).error,
      "path speed must be a finite number >= 0");
  const PathPoint bad[2] = {{0, 0}, {std::numeric_limits<double>::quiet_NaN(), 1}};
  EXPECT_EQ(WaypointPath::make(bad, 2, 1.0, PathMode::kLoop).error,
            "waypoint 2 is not a finite point");
  EXPECT_FALSE(WaypointPath::make(bad, 2, 1.0, PathMode::kLoop).path.has_value());
}

}  // namespace
}  // namespace swarm::sim
