// The robot's own map and the way through it (guidance_map.hpp): the way
// goes around what the scans showed, out of a U that is open behind the
// robot, and is cleared where something moved away; plans are reused while
// nothing changed; a decision with guidance allocates nothing (the
// navigator's test in navigation_encoding_test.cpp runs it).
#include "swarm/core/guidance_map.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <memory>
#include <numbers>

namespace swarm::core {
namespace {

constexpr double kPi = std::numbers::pi;

struct Segment {
  double x0, y0, x1, y1;
};
// Up to three walls; the unused ones are points (no ray hits them).
using Walls = std::array<Segment, 3>;
constexpr Walls kNoWalls{};

// A 24-ray scan (from the rim of a 0.2 m robot, 2 m range) of `walls`.
NavigationObservation scan_of(double x, double y, double heading, const Walls& walls) {
  NavigationObservation o;
  o.rays = 24;
  o.max_range = 2.0;
  o.robot_radius = 0.2;
  o.x = x;
  o.y = y;
  o.heading = heading;
  for (std::size_t k = 0; k < o.rays; ++k) {
    o.angle[k] = 2.0 * kPi * static_cast<double>(k) / 24.0;
    const double dx = std::cos(heading + o.angle[k]);
    const double dy = std::sin(heading + o.angle[k]);
    double nearest = o.robot_radius + o.max_range;
    for (const Segment& w : walls) {
      // x + t d = p0 + u (p1 - p0), t >= 0, u in [0, 1].
      const double ex = w.x1 - w.x0;
      const double ey = w.y1 - w.y0;
      const double det = dx * (-ey) - dy * (-ex);
      if (std::fabs(det) < 1e-12)
        continue;
      const double rx = w.x0 - x;
      const double ry = w.y0 - y;
      const double t = (rx * (-ey) - ry * (-ex)) / det;
      const double u = (dx * ry - dy * rx) / det;
      if (t >= 0.0 && u >= 0.0 && u <= 1.0)
        nearest = std::fmin(nearest, t);
    }
    o.range[k] = std::fmin(o.max_range, std::fmax(0.0, nearest - o.robot_radius));
  }
  return o;
}

double bearing_of(const Guidance& g, double x, double y) {
  return std::atan2(g.y - y, g.x - x);
}

TEST(GuidanceMap, InTheOpenTheWayIsTheStraightLine) {
  auto map = std::make_unique<GuidanceMap<>>();
  const GuidanceSettings s;
  map->reset(0.0, 0.0, 6.0, 2.0, 0.2, s);
  map->integrate(scan_of(0.0, 0.0, 0.0, kNoWalls));
  const auto g = map->guide(0.0, 0.0, 0.0);
  ASSERT_TRUE(g.has_value());
  EXPECT_NEAR(bearing_of(*g, 0.0, 0.0), std::atan2(2.0, 6.0), 0.15);
  // The grid's way is 8-connected: up to 8 % longer than the straight line.
  EXPECT_GT(g->way_length, std::hypot(6.0, 2.0) - map->cell_size());
  EXPECT_LT(g->way_length, 1.09 * std::hypot(6.0, 2.0));
  // The guidance point is the farthest point of the way in sight.
  EXPECT_NEAR(std::hypot(g->x, g->y), s.lookahead, 2.0 * map->cell_size());
}

TEST(GuidanceMap, TheWayGoesAroundTheEndOfAWallItSaw) {
  // A wall across the straight line, open above y = 1.
  const Walls walls{{{2.0, -3.0, 2.0, 1.0}}};
  auto map = std::make_unique<GuidanceMap<>>();
  map->reset(0.0, 0.0, 5.0, 0.0, 0.2, GuidanceSettings{});
  map->integrate(scan_of(0.0, 0.0, 0.0, walls));
  EXPECT_TRUE(map->obstacle_at(2.0, 0.0));
  const auto g = map->guide(0.0, 0.0, 0.0);
  ASSERT_TRUE(g.has_value());
  EXPECT_GT(bearing_of(*g, 0.0, 0.0), 0.2) << "the way should turn up towards the wall's end";
  EXPECT_GT(g->way_length, 5.3);
}

TEST(GuidanceMap, TheWayLeadsOutOfAUOpenBehindTheRobot) {
  // A U around the robot, its bottom between the robot and the goal.
  const Walls walls{{{1.5, -1.0, 1.5, 1.0}, {-1.0, 1.0, 1.5, 1.0}, {-1.0, -1.0, 1.5, -1.0}}};
  auto map = std::make_unique<GuidanceMap<>>();
  map->reset(0.0, 0.0, 5.0, 0.0, 0.2, GuidanceSettings{});
  map->integrate(scan_of(0.0, 0.0, 0.0, walls));
  const auto g = map->guide(0.0, 0.0, 0.0);
  ASSERT_TRUE(g.has_value());
  EXPECT_GT(std::fabs(bearing_of(*g, 0.0, 0.0)), kPi / 2.0) << "the way should leave the U";
  // Driving out, the robot keeps seeing the U, and the way turns round it.
  auto o = scan_of(-1.6, 0.0, kPi, walls);
  map->integrate(o);
  const auto out = map->guide(-1.6, 0.0, 1.0);
  ASSERT_TRUE(out.has_value());
  EXPECT_GT(std::fabs(bearing_of(*out, -1.6, 0.0)), kPi / 4.0);
  EXPECT_GT(out->way_length, 7.0);
}

TEST(GuidanceMap, WhatMovedAwayIsClearedByTheRaysThroughIt) {
  auto map = std::make_unique<GuidanceMap<>>();
  const GuidanceSettings s;  // hit_evidence 2
  map->reset(0.0, 0.0, 5.0, 0.0, 0.2, s);
  // Something 1 m ahead, then gone.
  const Walls thing{{{1.2, -0.3, 1.2, 0.3}}};
  map->integrate(scan_of(0.0, 0.0, 0.0, thing));
  ASSERT_TRUE(map->obstacle_at(1.21, 0.0));
  map->integrate(scan_of(0.0, 0.0, 0.0, kNoWalls));
  EXPECT_TRUE(map->obstacle_at(1.21, 0.0)) << "one pass takes one point of evidence off";
  map->integrate(scan_of(0.0, 0.0, 0.0, kNoWalls));
  EXPECT_FALSE(map->obstacle_at(1.21, 0.0));
}

TEST(GuidanceMap, APlanIsReusedUntilTheMapChanges) {
  auto map = std::make_unique<GuidanceMap<>>();
  GuidanceSettings s;
  s.replan_period = 1.0;
  map->reset(0.0, 0.0, 5.0, 0.0, 0.2, s);
  map->integrate(scan_of(0.0, 0.0, 0.0, kNoWalls));
  ASSERT_TRUE(map->guide(0.0, 0.0, 0.0).has_value());
  ASSERT_TRUE(map->guide(0.2, 0.0, 0.5).has_value());  // along the way, nothing new
  EXPECT_EQ(map->plans(), 1U);
  const Walls wall{{{2.0, -3.0, 2.0, 1.0}}};
  map->integrate(scan_of(0.2, 0.0, 0.0, wall));
  ASSERT_TRUE(map->guide(0.2, 0.0, 0.6).has_value());
  EXPECT_EQ(map->plans(), 1U) << "a wall across the way waits for the replan period";
  const auto g = map->guide(0.2, 0.0, 1.2);
  ASSERT_TRUE(g.has_value());
  EXPECT_EQ(map->plans(), 2U);
  EXPECT_GT(bearing_of(*g, 0.2, 0.0), 0.2);
  // Something off the way (behind the robot) waits for the refresh period.
  const Walls behind{{{-1.5, -0.5, -1.5, 0.5}}};
  map->integrate(scan_of(0.2, 0.0, 0.0, behind));
  ASSERT_TRUE(map->guide(0.2, 0.0, 2.5).has_value());
  EXPECT_EQ(map->plans(), 2U);
  ASSERT_TRUE(map->guide(0.2, 0.0, 1.2 + s.refresh_period).has_value());
  EXPECT_EQ(map->plans(), 3U);
}

TEST(GuidanceMap, ANewEpisodeKeepsTheWallsButNotTheTrails) {
  auto map = std::make_unique<GuidanceMap<>>();
  const GuidanceSettings s;  // keep_map, lasting_hits 6
  map->reset(0.0, 0.0, 5.0, 0.0, 0.2, s);
  const Walls wall{{{2.0, -3.0, 2.0, 1.0}}};
  const Walls passing{{{0.0, 1.2, 0.6, 1.2}}};
  for (int k = 0; k < s.lasting_hits; ++k)
    map->integrate(scan_of(0.0, 0.0, 0.0, wall));   // seen at every decision
  map->integrate(scan_of(0.0, 0.0, 0.0, passing));  // seen once, then out of the rays' way
  ASSERT_TRUE(map->obstacle_at(2.0, 0.0));
  ASSERT_TRUE(map->obstacle_at(0.3, 1.21));
  map->start_episode(0.1, 0.1, 5.0, 0.2, 0.2, s);
  EXPECT_TRUE(map->obstacle_at(2.0, 0.0)) << "the wall is remembered";
  EXPECT_FALSE(map->obstacle_at(0.3, 1.21)) << "the trail is forgotten";
  const auto g = map->guide(0.1, 0.1, 0.0);
  ASSERT_TRUE(g.has_value());
  EXPECT_GT(bearing_of(*g, 0.1, 0.1), 0.2) << "planned round the remembered wall";
  // A start off the map, or keep_map off: an empty map.
  map->start_episode(-30.0, 0.0, 5.0, 0.0, 0.2, s);
  EXPECT_FALSE(map->obstacle_at(2.0, 0.0));
  GuidanceSettings forget = s;
  forget.keep_map = false;
  map->reset(0.0, 0.0, 5.0, 0.0, 0.2, s);
  for (int k = 0; k < s.lasting_hits; ++k)
    map->integrate(scan_of(0.0, 0.0, 0.0, wall));
  map->start_episode(0.0, 0.0, 5.0, 0.0, 0.2, forget);
  EXPECT_FALSE(map->obstacle_at(2.0, 0.0));
}

TEST(GuidanceMap, OffTheMapThereIsNoGuidance) {
  auto map = std::make_unique<GuidanceMap<>>();
  map->reset(0.0, 0.0, 5.0, 0.0, 0.2, GuidanceSettings{});
  EXPECT_FALSE(map->guide(-40.0, 0.0, 0.0).has_value());
  EXPECT_TRUE(map->guide(0.0, 0.0, 0.0).has_value());
}

}  // namespace
}  // namespace swarm::core
