// The robot's own map and the way through it (guidance_map.hpp): the way
// goes around what the scans showed, out of a U that is open behind the
// robot, and is cleared where something moved away; a wall settles at its
// second sighting, and something driving ahead does not close a corridor;
// the way runs beside a patroller's lane band (set_lanes); plans are
// reused while nothing changed; a decision with guidance allocates
// nothing (the navigator's test in navigation_encoding_test.cpp runs it).
#include "swarm/core/guidance_map.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "swarm/core/learning_navigator.hpp"
#include "swarm/core/map_codec.hpp"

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

double bearing_of(const GuidancePoint& g, double x, double y) {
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
  EXPECT_GT(map->way_length(), std::hypot(6.0, 2.0) - map->cell_size());
  EXPECT_LT(map->way_length(), 1.09 * std::hypot(6.0, 2.0));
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
  EXPECT_GT(map->way_length(), 5.3);
}

TEST(GuidanceMap, TheWayLeadsOutOfAUOpenBehindTheRobot) {
  // A U around the robot, its bottom between the robot and the goal.
  const Walls walls{{{1.5, -1.0, 1.5, 1.0}, {-1.0, 1.0, 1.5, 1.0}, {-1.0, -1.0, 1.5, -1.0}}};
  auto map = std::make_unique<GuidanceMap<>>();
  map->reset(0.0, 0.0, 5.0, 0.0, 0.2, GuidanceSettings{});
  // Seen at two decisions: the U's walls have settled.
  map->integrate(scan_of(0.0, 0.0, 0.0, walls));
  map->integrate(scan_of(0.0, 0.0, 0.0, walls));
  ASSERT_TRUE(map->settled_at(1.5, 0.0));
  const auto g = map->guide(0.0, 0.0, 0.0);
  ASSERT_TRUE(g.has_value());
  EXPECT_GT(std::fabs(bearing_of(*g, 0.0, 0.0)), kPi / 2.0) << "the way should leave the U";
  // Driving out, the robot keeps seeing the U, and the way turns round it.
  auto o = scan_of(-1.6, 0.0, kPi, walls);
  map->integrate(o);
  const auto out = map->guide(-1.6, 0.0, 1.0);
  ASSERT_TRUE(out.has_value());
  EXPECT_GT(std::fabs(bearing_of(*out, -1.6, 0.0)), kPi / 4.0);
  EXPECT_GT(map->way_length(), 7.0);
}

TEST(GuidanceMap, AWallSettlesAtItsSecondSightingAndAtOnceWhenSeenAgain) {
  const Walls wall{{{1.5, -1.0, 1.5, 1.0}}};
  auto map = std::make_unique<GuidanceMap<>>();
  map->reset(0.0, 0.0, 5.0, 0.0, 0.2, GuidanceSettings{});  // settled_hits 2
  map->integrate(scan_of(0.0, 0.0, 0.0, wall));
  EXPECT_TRUE(map->obstacle_at(1.5, 0.0));
  EXPECT_FALSE(map->settled_at(1.5, 0.0)) << "seen once, the wall is young";
  map->integrate(scan_of(0.0, 0.0, 0.0, wall));
  EXPECT_TRUE(map->settled_at(1.5, 0.0));
  // Cleared by two scans through it, then seen once more: it settled
  // before, so it settles at once.
  map->integrate(scan_of(0.0, 0.0, 0.0, kNoWalls));
  map->integrate(scan_of(0.0, 0.0, 0.0, kNoWalls));
  ASSERT_FALSE(map->obstacle_at(1.5, 0.0));
  map->integrate(scan_of(0.0, 0.0, 0.0, wall));
  EXPECT_TRUE(map->settled_at(1.5, 0.0));
}

// A robot ahead in a 1.6 m corridor drives away from the robot (its face
// moves 0.25 m a decision). Its cells stay young and do not close the
// corridor; when every hit settles at once, they do, and the way leaves
// the corridor round the walls' ends.
TEST(GuidanceMap, SomethingDrivingAheadDoesNotCloseTheCorridor) {
  const auto way_after_driving = [](std::uint8_t settled_hits) {
    GuidanceSettings s;
    s.settled_hits = settled_hits;
    s.replan_period = 0.0;
    s.refresh_period = 0.0;
    auto map = std::make_unique<GuidanceMap<>>();
    map->reset(0.0, 0.0, 6.0, 0.0, 0.2, s);
    const Segment upper{-1.0, 0.8, 3.0, 0.8};
    const Segment lower{-1.0, -0.8, 3.0, -0.8};
    // The corridor seen from along it first.
    for (int i = 0; i <= 10; ++i) {
      const double x = 0.25 * static_cast<double>(i);
      map->integrate(scan_of(x, 0.0, 0.0, Walls{{upper, lower, Segment{}}}));
      map->integrate(scan_of(x, 0.0, 0.0, Walls{{upper, lower, Segment{}}}));
    }
    double way = 0.0;
    for (int i = 0; i < 6; ++i) {
      const double face = 0.9 + 0.25 * static_cast<double>(i);
      map->integrate(scan_of(0.0, 0.0, 0.0, Walls{{upper, lower, Segment{face, -0.2, face, 0.2}}}));
      EXPECT_TRUE(map->guide(0.0, 0.0, 0.5 * static_cast<double>(i)).has_value());
      way = map->way_length();
    }
    return way;
  };
  EXPECT_LT(way_after_driving(2), 6.0 + 0.5) << "the way stays in the corridor";
  EXPECT_GT(way_after_driving(1), 6.0 + 1.0) << "settled at once, the robot ahead closes it";
}

// The rays of `o` (bit k: ray k) whose hit lies on the line x = `x` (a bar
// across a corridor).
std::uint32_t rays_hitting_x(const NavigationObservation& o, double x) {
  std::uint32_t rays = 0;
  for (std::size_t k = 0; k < o.rays; ++k) {
    const double reach = o.robot_radius + o.range[k];
    const double hit_x = o.x + reach * std::cos(o.heading + o.angle[k]);
    if (o.range[k] < o.max_range - 1e-6 && std::fabs(hit_x - x) < 0.05)
      rays |= std::uint32_t{1} << k;
  }
  return rays;
}

// A bar across a 1.6 m corridor 8 m long, seen at eight decisions. Its hits as the
// caller's young rays (a mover it tracks that the patrol model does not
// know) stay young: an obstacle, not settled, not a lasting wall, and the
// way still leads through the corridor; the same hits otherwise settle and
// the way leaves the corridor round the walls' ends. A wall that settled
// before stays settled when a young ray hits it.
TEST(GuidanceMap, AMoverTheCallerTracksStaysYoungAndDoesNotCloseTheCorridor) {
  const Segment upper{-3.0, 0.8, 5.0, 0.8};
  const Segment lower{-3.0, -0.8, 5.0, -0.8};
  const Segment bar{1.5, -0.8, 1.5, 0.8};
  const auto bar_rays = [](const NavigationObservation& o) { return rays_hitting_x(o, 1.5); };
  struct Seen {
    bool obstacle = false;
    bool settled = false;
    bool lasting = false;
    bool wall_settled = false;
    double way = 0.0;
  };
  const auto see = [&](bool young, int sightings) {
    GuidanceSettings s;
    s.replan_period = 0.0;
    s.refresh_period = 0.0;
    auto map = std::make_unique<GuidanceMap<>>();
    map->reset(0.0, 0.0, 6.0, 0.0, 0.2, s);
    for (int i = 0; i <= 28; ++i) {  // the corridor, from along it
      const double x = -2.5 + 0.25 * static_cast<double>(i);
      map->integrate(scan_of(x, 0.0, 0.0, Walls{{upper, lower, Segment{}}}));
      map->integrate(scan_of(x, 0.0, 0.0, Walls{{upper, lower, Segment{}}}));
    }
    for (int i = 0; i < sightings; ++i) {
      const NavigationObservation o = scan_of(0.0, 0.0, 0.0, Walls{{upper, lower, bar}});
      map->integrate(o, 0, 0, young ? bar_rays(o) : 0U);
      EXPECT_TRUE(map->guide(0.0, 0.0, 0.5 * static_cast<double>(i)).has_value());
    }
    // Every ray young: the walls it hits settled before and stay so.
    const NavigationObservation o = scan_of(0.5, 0.0, 0.0, Walls{{upper, lower, Segment{}}});
    map->integrate(o, 0, 0, young ? ~std::uint32_t{0} : 0U);
    Seen seen;
    seen.obstacle = map->obstacle_at(1.5, 0.0);
    seen.settled = map->settled_at(1.5, 0.0);
    seen.lasting = map->lasting_within(1.5, 0.0, 0.1);
    seen.wall_settled = map->settled_at(1.0, 0.8);
    EXPECT_TRUE(map->guide(0.0, 0.0, 10.0).has_value());
    seen.way = map->way_length();
    return seen;
  };
  const Seen young = see(true, 8);
  EXPECT_TRUE(young.obstacle);
  EXPECT_FALSE(young.settled);
  EXPECT_FALSE(young.lasting) << "a mover's cells are not a lasting wall";
  EXPECT_TRUE(young.wall_settled);
  EXPECT_LT(young.way, 6.0 + 0.5) << "the way stays in the corridor";
  const Seen settled = see(false, 8);
  EXPECT_TRUE(settled.settled);
  EXPECT_TRUE(settled.lasting) << "hit at 8 decisions: lasting";
  EXPECT_GT(settled.way, 6.0 + 1.0) << "settled, the bar closes the corridor";
}

// lane_settled_hits: where a mover the caller tracks (its rays given as
// integrate's mover_rays) passed three times, a thing seen there settles
// only once hit at that many decisions since the cell was last free (young
// until then: dear, not blocking; see the test above), and not at once
// when seen again after it left. Off, or where the passages were of
// something only the scan's motion detector saw (moving_sectors: other
// robots), it settles at its second sighting and closes the corridor.
TEST(GuidanceMap, OnATrackedMoversLaneAThingSettlesOnlyAfterLaneSettledHits) {
  const Segment upper{-3.0, 0.8, 5.0, 0.8};
  const Segment lower{-3.0, -0.8, 5.0, -0.8};
  const Segment bar{1.5, -0.8, 1.5, 0.8};
  const Walls corridor{{upper, lower, Segment{}}};
  const Walls barred{{upper, lower, bar}};
  const auto bar_rays = [](const NavigationObservation& o) { return rays_hitting_x(o, 1.5); };
  enum class Passed { kNothing, kTracked, kDetected };
  const auto settles_after = [&](std::uint8_t lane_settled_hits, Passed passed) {
    GuidanceSettings s;
    s.replan_period = 0.0;
    s.refresh_period = 0.0;
    s.lane_settled_hits = lane_settled_hits;
    auto map = std::make_unique<GuidanceMap<>>();
    map->reset(0.0, 0.0, 6.0, 0.0, 0.2, s);
    for (int i = 0; i <= 28; ++i) {
      const double x = -2.5 + 0.25 * static_cast<double>(i);
      map->integrate(scan_of(x, 0.0, 0.0, corridor));
      map->integrate(scan_of(x, 0.0, 0.0, corridor));
    }
    for (int pass = 0; passed != Passed::kNothing && pass < 3; ++pass) {
      const NavigationObservation o = scan_of(0.0, 0.0, 0.0, barred);
      if (passed == Passed::kTracked)
        map->integrate(o, 0, bar_rays(o));
      else
        map->integrate(o, 0xFFU);
      for (int i = 0; i < 3; ++i)
        map->integrate(scan_of(0.0, 0.0, 0.0, corridor));
    }
    EXPECT_EQ(map->traffic_at(1.5, 0.0), passed == Passed::kNothing ? 0U : 3U);
    EXPECT_EQ(map->lane_traffic_at(1.5, 0.0), passed == Passed::kTracked ? 3U : 0U);
    EXPECT_FALSE(map->obstacle_at(1.5, 0.0));
    int sightings = 0;
    while (sightings < 20 && !map->settled_at(1.5, 0.0)) {
      map->integrate(scan_of(0.0, 0.0, 0.0, barred));
      ++sightings;
      EXPECT_TRUE(map->obstacle_at(1.5, 0.0));
    }
    // Free again and seen again: on the lane it does not settle at once.
    for (int i = 0; i < 3; ++i)
      map->integrate(scan_of(0.0, 0.0, 0.0, corridor));
    map->integrate(scan_of(0.0, 0.0, 0.0, barred));
    EXPECT_EQ(map->settled_at(1.5, 0.0), passed != Passed::kTracked || lane_settled_hits == 0);
    return sightings;
  };
  EXPECT_EQ(settles_after(0, Passed::kTracked), 2) << "off: the second sighting";
  EXPECT_EQ(settles_after(6, Passed::kNothing), 2) << "nothing passed: the second sighting";
  EXPECT_EQ(settles_after(6, Passed::kDetected), 2) << "other robots' passages: the second";
  EXPECT_EQ(settles_after(6, Passed::kTracked), 6) << "a tracked mover's lane: the sixth";
  EXPECT_EQ(settles_after(4, Passed::kTracked), 4);
}

// lasting_within: a wall hit at lasting_hits decisions or more counts
// within the reach of the nearest point of its cells, not beyond; one hit
// fewer, it does not.
TEST(GuidanceMap, ALastingWallIsWithinReachOfPointsNextToIt) {
  const Walls wall{{{1.5, -1.0, 1.5, 1.0}}};
  GuidanceSettings s;
  auto map = std::make_unique<GuidanceMap<>>();
  map->reset(0.0, 0.0, 5.0, 0.0, 0.2, s);
  for (int i = 0; i + 1 < s.lasting_hits; ++i)
    map->integrate(scan_of(0.0, 0.0, 0.0, wall));
  EXPECT_FALSE(map->lasting_within(1.5, 0.0, 0.3)) << "hit at one decision too few";
  map->integrate(scan_of(0.0, 0.0, 0.0, wall));
  EXPECT_TRUE(map->lasting_within(1.5, 0.0, 0.0 + 1e-3));
  // The wall's cells hold its line and end at most a cell off it.
  const double cell = map->cell_size();
  EXPECT_TRUE(map->lasting_within(1.5 - 0.05, 0.0, 0.1));
  EXPECT_FALSE(map->lasting_within(1.5 - cell - 0.15, 0.0, 0.1));
  EXPECT_FALSE(map->lasting_within(1.5, 0.0, -1.0)) << "a negative reach: nothing";
  EXPECT_FALSE(map->lasting_within(std::nan(""), 0.0, 0.1));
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

TEST(GuidanceMap, AWallNextToTheRobotIsNotPlannedThrough) {
  // A long wall 0.3 m from the robot's rim, across the way to the goal: the
  // cells round the robot have their near costs sunk, not the wall's.
  const Walls wall{{{0.5, -4.0, 0.5, 4.0}}};
  auto map = std::make_unique<GuidanceMap<>>();
  map->reset(0.0, 0.0, 5.0, 0.0, 0.2, GuidanceSettings{});
  // Seen at two decisions (settled; seen once, a wall is young and cheap).
  map->integrate(scan_of(0.0, 0.0, 0.0, wall));
  map->integrate(scan_of(0.0, 0.0, 0.0, wall));
  ASSERT_TRUE(map->settled_at(0.5, 0.0));
  const auto g = map->guide(0.0, 0.0, 0.0);
  ASSERT_TRUE(g.has_value());
  EXPECT_LT(g->x, 0.5) << "the guidance point must not lie beyond the wall";
  EXPECT_GT(std::fabs(bearing_of(*g, 0.0, 0.0)), kPi / 4.0);
  // Round the end of what the scan showed (2.2 m up or down), not through.
  EXPECT_GT(map->way_length(), 6.0);
}

TEST(GuidanceMap, ARobotOffTheLastPlanGetsANewOneAtOnce) {
  auto map = std::make_unique<GuidanceMap<>>();
  GuidanceSettings s;
  s.replan_period = 10.0;
  s.refresh_period = 10.0;
  map->reset(0.0, 0.0, 5.0, 0.0, 0.2, s);
  map->integrate(scan_of(0.0, 0.0, 0.0, kNoWalls));
  ASSERT_TRUE(map->guide(0.0, 0.0, 0.0).has_value());
  EXPECT_EQ(map->plans(), 1U);
  // Pushed 3 m sideways: no cell there was part of the search.
  const auto g = map->guide(0.0, 3.0, 0.1);
  ASSERT_TRUE(g.has_value());
  EXPECT_EQ(map->plans(), 2U);
  EXPECT_LT(bearing_of(*g, 0.0, 3.0), -0.3) << "towards the goal from where the robot is";
}

TEST(GuidanceMap, SomethingSeenAtTwoDecisionsIsForgottenByTheNextEpisode) {
  // Close and wide: several rays and joins hit the same cells in one scan;
  // they count as one decision each.
  auto map = std::make_unique<GuidanceMap<>>();
  const GuidanceSettings s;  // lasting_hits 6
  map->reset(0.0, 0.0, 5.0, 0.0, 0.2, s);
  const Walls close{{{0.45, -0.6, 0.45, 0.6}}};
  map->integrate(scan_of(0.0, 0.0, 0.0, close));
  map->integrate(scan_of(0.0, 0.0, 0.0, close));
  ASSERT_TRUE(map->obstacle_at(0.46, 0.0));
  EXPECT_EQ(map->hits_at(0.46, 0.0), 2U);
  map->start_episode(0.0, 0.0, 5.0, 0.0, 0.2, s);
  EXPECT_FALSE(map->obstacle_at(0.46, 0.0));
  EXPECT_EQ(map->hits_at(0.46, 0.0), 0U);
  // Hits of a cell that was cleared in between start their count anew.
  for (int k = 0; k < 4; ++k)
    map->integrate(scan_of(0.0, 0.0, 0.0, close));
  for (int k = 0; k < 2; ++k)
    map->integrate(scan_of(0.0, 0.0, 0.0, kNoWalls));
  ASSERT_FALSE(map->obstacle_at(0.46, 0.0));
  for (int k = 0; k < 3; ++k)
    map->integrate(scan_of(0.0, 0.0, 0.0, close));
  EXPECT_EQ(map->hits_at(0.46, 0.0), 3U);
  map->start_episode(0.0, 0.0, 5.0, 0.0, 0.2, s);
  EXPECT_FALSE(map->obstacle_at(0.46, 0.0));
}

TEST(GuidanceMap, ReadingsThatAreNotNumbersOrTooLongAreHarmless) {
  // The map's cells are 0.2 m from -9.5: the robot at (0.1, 0.1) is on a corner.
  auto map = std::make_unique<GuidanceMap<>>();
  map->reset(0.1, 0.1, 5.1, 0.1, 0.2, GuidanceSettings{});
  NavigationObservation o = scan_of(0.1, 0.1, 0.0, kNoWalls);
  o.range[0] = std::nan("");                               // ahead: no reading
  o.range[6] = std::numeric_limits<double>::infinity();    // left: nothing in range
  o.range[12] = 50.0;                                      // behind: beyond the range
  o.range[18] = -std::numeric_limits<double>::infinity();  // right: at the rim
  map->integrate(o);
  EXPECT_FALSE(map->obstacle_at(1.1, 0.1));
  EXPECT_FALSE(map->obstacle_at(0.1, 1.1));
  EXPECT_FALSE(map->obstacle_at(-0.9, 0.1));
  EXPECT_FALSE(map->obstacle_at(-2.9, 0.1)) << "a reading beyond the range marks nothing past it";
  EXPECT_TRUE(map->obstacle_at(0.1, -0.1)) << "a reading of -inf is a hit at the rim";
  // A pose that is not a number changes nothing, and gets no guidance.
  NavigationObservation lost = scan_of(0.1, 0.1, 0.0, Walls{{{1.0, -1.0, 1.0, 1.0}}});
  lost.x = std::nan("");
  map->integrate(lost);
  EXPECT_FALSE(map->obstacle_at(1.1, 0.1));
  EXPECT_FALSE(map->guide(std::nan(""), 0.1, 0.0).has_value());
  EXPECT_TRUE(map->guide(0.1, 0.1, 0.0).has_value());
}

// A patroller's lane band (set_lanes, GuidanceSettings::lane_cost) along a
// corridor: the way runs beside it, not down the corridor's middle where
// the patroller comes at the robot.
TEST(GuidanceMap, TheWayRunsBesideALaneBandAlongIt) {
  // A corridor 1.6 m wide along y = 0, from x = 0 to 7. The map's rows of
  // cells (0.2 m) are centred at y = 0.1 + 0.2 k: the walls' rows at -0.8
  // and 0.8, their blocked rows out to -0.4 and 0.4, then the rows -0.2,
  // 0 and 0.2 between.
  const Walls corridor{{{0.0, -0.8, 7.0, -0.8}, {0.0, 0.8, 7.0, 0.8}}};
  const auto guidance_from = [&](double lane_cost, bool band, double x, double y) {
    auto map = std::make_unique<GuidanceMap<>>();
    GuidanceSettings s;
    s.lane_cost = lane_cost;
    map->reset(0.5, 0.1, 6.5, 0.1, 0.2, s);
    for (int pass = 0; pass < 2; ++pass) {
      for (double along = 0.5; along < 7.0; along += 0.5)
        map->integrate(scan_of(along, 0.0, 0.0, corridor));
    }
    // The lane of a patroller of radius 0.3 at y = 0.35 from x = 2.5 to
    // 4.5: the robot's centre meets it within 0.5 m of that line (the
    // rows 0 and 0.2; not the row -0.2).
    const LaneBand lane{2.5, 0.35, 4.5, 0.35, 0.5};
    map->set_lanes(&lane, band ? 1U : 0U);
    EXPECT_EQ(map->in_lane_band(3.5, 0.0), band);
    EXPECT_FALSE(map->in_lane_band(3.5, -0.2));
    const auto g = map->guide(x, y, 0.0);
    EXPECT_TRUE(g.has_value());
    return g.value_or(GuidancePoint{});
  };
  // Without the band, or without its cost, the way keeps to the middle.
  EXPECT_NEAR(guidance_from(4.0, false, 2.0, 0.0).y, 0.0, 0.05);
  EXPECT_NEAR(guidance_from(0.0, true, 2.0, 0.0).y, 0.0, 0.05);
  // With it the way runs on the row below the band, from before the lane
  // and from beside it.
  const GuidancePoint before = guidance_from(4.0, true, 2.0, 0.0);
  EXPECT_NEAR(before.y, -0.2, 0.05);
  EXPECT_GT(before.x, 2.5);
  const GuidancePoint beside = guidance_from(4.0, true, 3.0, -0.2);
  EXPECT_GT(beside.x, 4.0) << "along the lane";
  EXPECT_NEAR(beside.y, -0.2, 0.05);
}

// set_lanes replaces the bands; bands that are not finite or have no width
// are left out, as are those past kMaxLaneBands.
TEST(GuidanceMap, LaneBandsAreReplacedAndBadOnesLeftOut) {
  auto map = std::make_unique<GuidanceMap<>>();
  map->reset(0.0, 0.0, 6.0, 0.0, 0.2, GuidanceSettings{});
  const LaneBand first{1.0, -1.0, 1.0, 1.0, 0.3};
  map->set_lanes(&first, 1);
  EXPECT_TRUE(map->in_lane_band(1.0, 0.0));
  EXPECT_TRUE(map->in_lane_band(1.1, 1.1));
  EXPECT_FALSE(map->in_lane_band(1.5, 0.0));
  const std::array<LaneBand, 3> bad{{{3.0, -1.0, 3.0, 1.0, std::nan("")},
                                     {4.0, -1.0, std::numeric_limits<double>::infinity(), 1.0, 0.3},
                                     {5.0, -1.0, 5.0, 1.0, 0.0}}};
  map->set_lanes(bad.data(), bad.size());
  EXPECT_FALSE(map->in_lane_band(1.0, 0.0)) << "the first band was replaced";
  EXPECT_FALSE(map->in_lane_band(3.0, 0.0));
  EXPECT_FALSE(map->in_lane_band(4.0, 0.0));
  EXPECT_FALSE(map->in_lane_band(5.0, 0.0));
  std::array<LaneBand, GuidanceMap<>::kMaxLaneBands + 1> many{};
  for (std::size_t i = 0; i < many.size(); ++i) {
    const double x = 0.5 + 0.6 * static_cast<double>(i);
    many[i] = {x, 2.0, x, 3.0, 0.2};
  }
  map->set_lanes(many.data(), many.size());
  EXPECT_TRUE(map->in_lane_band(many[0].ax, 2.5));
  EXPECT_TRUE(map->in_lane_band(many[GuidanceMap<>::kMaxLaneBands - 1].ax, 2.5));
  EXPECT_FALSE(map->in_lane_band(many.back().ax, 2.5));
}

TEST(GuidanceMap, SettingsAreValidated) {
  EXPECT_EQ(validate_guidance(GuidanceSettings{}), std::nullopt);
  const auto rejected = [](auto change, const char* what) {
    GuidanceSettings s;
    change(s);
    const auto error = validate_guidance(s);
    EXPECT_TRUE(error.has_value() && error->find(what) != std::string::npos)
        << what << ": " << error.value_or("accepted");
  };
  rejected([](GuidanceSettings& s) { s.cell_size = 0.0; }, "cell_size");
  rejected([](GuidanceSettings& s) { s.cell_size = std::nan(""); }, "cell_size");
  rejected([](GuidanceSettings& s) { s.margin = -1.0; }, "margin");
  rejected([](GuidanceSettings& s) { s.comfort = 0.1; }, "clearance");
  rejected([](GuidanceSettings& s) { s.near_cost = 0.5; }, "costs");
  rejected([](GuidanceSettings& s) { s.obstacle_cost = 100.0; }, "costs");
  rejected([](GuidanceSettings& s) { s.lookahead = 0.0; }, "lookahead");
  rejected([](GuidanceSettings& s) { s.surface_join = std::nan(""); }, "surface_join");
  rejected([](GuidanceSettings& s) { s.replan_period = -1.0; }, "replan_period");
  rejected([](GuidanceSettings& s) { s.hit_evidence = 0; }, "hit_evidence");
  rejected([](GuidanceSettings& s) { s.settled_hits = 0; }, "settled_hits");
  rejected([](GuidanceSettings& s) { s.young_cost = 0.5; }, "young_cost");
  rejected([](GuidanceSettings& s) { s.young_cost = 1000.0; }, "young_cost");
  rejected([](GuidanceSettings& s) { s.lane_cost = -1.0; }, "lane_cost");
  rejected([](GuidanceSettings& s) { s.lane_cost = std::nan(""); }, "lane_cost");
  // The navigator refuses them too.
  NavigatorSettings n = default_navigator_settings();
  n.guidance.lookahead = -1.0;
  EXPECT_TRUE(XcsNavigator<64>::validate(n).has_value());
}

TEST(GuidanceMap, PlansStayRightWhenTheSearchStampWrapsAround) {
  // More plans than the 16-bit stamp counts: every plan is stale at once
  // (refresh_period 0) and the map changes between plans (something behind
  // the robot appears at one scan and is cleared by the next two).
  auto map = std::make_unique<GuidanceMap<>>();
  GuidanceSettings s;
  s.refresh_period = 0.0;
  s.replan_period = 0.0;
  map->reset(0.0, 0.0, 5.0, 0.0, 0.2, s);
  const NavigationObservation flicker = scan_of(0.0, 0.0, 0.0, Walls{{{-1.0, -1.2, -1.0, -0.9}}});
  const NavigationObservation open = scan_of(0.0, 0.0, 0.0, kNoWalls);
  std::uint64_t wrong = 0;
  for (int k = 0; k < 99'000; ++k) {
    map->integrate(k % 3 == 0 ? flicker : open);
    const auto g = map->guide(0.0, 0.0, static_cast<double>(k));
    if (!g || !(std::fabs(bearing_of(*g, 0.0, 0.0)) < 0.15))
      ++wrong;
  }
  EXPECT_GT(map->plans(), 65'536U);
  EXPECT_EQ(wrong, 0U);
}

// The lanes of movers: cells hit by readings of something coming at the
// robot that are free again count passages; a lane costs more, so the way
// leaves it. Walls and things that do not move make no traffic.
TEST(GuidanceMap, TheWayLeavesALaneWhereThingsMoved) {
  const auto lane_guidance = [](double traffic_cost, bool moving) {
    auto map = std::make_unique<GuidanceMap<>>();
    GuidanceSettings s;
    s.traffic_cost = traffic_cost;
    map->reset(0.1, 0.1, 5.1, 0.1, 0.2, s);
    // Something passes under the robot at y = 0.1, three times, all along
    // the straight way to the goal.
    for (int pass = 0; pass < 3; ++pass) {
      for (double x = 0.5; x < 5.0; x += 0.4) {
        const Walls thing{{{x - 0.3, 0.1, x + 0.3, 0.1}}};
        map->integrate(scan_of(x, 0.9, 0.0, thing), moving ? 0xFFU : 0U);
        map->integrate(scan_of(x, 0.9, 0.0, kNoWalls));
        map->integrate(scan_of(x, 0.9, 0.0, kNoWalls));
      }
    }
    EXPECT_FALSE(map->obstacle_at(2.5, 0.1));
    EXPECT_EQ(map->traffic_at(2.5, 0.1), moving ? 3U : 0U);
    const auto g = map->guide(0.1, 0.1, 0.0);
    EXPECT_TRUE(g.has_value());
    return g.value_or(GuidancePoint{});
  };
  // The lane's and the robot's row of cells: 0.1-0.3 m (centre 0.2).
  EXPECT_NEAR(lane_guidance(0.0, true).y, 0.2, 0.05) << "without traffic costs: along the lane";
  EXPECT_NEAR(lane_guidance(4.0, false).y, 0.2, 0.05) << "nothing moved: no lane";
  EXPECT_GT(std::fabs(lane_guidance(4.0, true).y - 0.2), 0.15) << "the way leaves the lane";
  // The lanes are kept with the walls from one episode to the next.
  auto map = std::make_unique<GuidanceMap<>>();
  map->reset(0.1, 0.1, 5.1, 0.1, 0.2, GuidanceSettings{});
  const Walls thing{{{2.2, 0.1, 2.8, 0.1}}};
  map->integrate(scan_of(2.5, 0.9, 0.0, thing), 0xFFU);
  map->integrate(scan_of(2.5, 0.9, 0.0, kNoWalls));
  map->integrate(scan_of(2.5, 0.9, 0.0, kNoWalls));
  ASSERT_EQ(map->traffic_at(2.5, 0.1), 1U);
  map->start_episode(0.1, 0.1, 5.1, 0.1, 0.2, GuidanceSettings{});
  EXPECT_EQ(map->traffic_at(2.5, 0.1), 1U);
  map->reset(0.1, 0.1, 5.1, 0.1, 0.2, GuidanceSettings{});
  EXPECT_EQ(map->traffic_at(2.5, 0.1), 0U);
}

TEST(GuidanceMap, OffTheMapThereIsNoGuidance) {
  auto map = std::make_unique<GuidanceMap<>>();
  map->reset(0.0, 0.0, 5.0, 0.0, 0.2, GuidanceSettings{});
  EXPECT_FALSE(map->guide(-40.0, 0.0, 0.0).has_value());
  EXPECT_TRUE(map->guide(0.0, 0.0, 0.0).has_value());
}

// A map that learned a wall and a lane, saved and loaded into a fresh map
// (map_codec.hpp): the next episode plans round the wall and counts the
// lane as before, and saving the loaded map gives the same bytes.
TEST(MapCodec, ASavedMapLoadsAsTheMapANewEpisodeWouldKeep) {
  const GuidanceSettings s;
  auto learned = std::make_unique<GuidanceMap<>>();
  learned->reset(0.0, 0.0, 5.0, 0.0, 0.2, s);
  constexpr Segment kWall{2.0, -3.0, 2.0, 1.0};
  const Walls wall{{kWall}};
  for (int k = 0; k < s.lasting_hits; ++k)
    learned->integrate(scan_of(0.0, 0.0, 0.0, wall));
  learned->integrate(scan_of(0.0, 0.0, 0.0, Walls{{kWall, {0.0, 1.2, 0.6, 1.2}}}));  // a trail
  learned->integrate(scan_of(0.5, -0.4, 0.0, Walls{{kWall, {0.2, -1.2, 0.8, -1.2}}}), 0xFFU);
  learned->integrate(scan_of(0.5, -0.4, 0.0, wall));  // what moved is gone: a passage
  // Something moving seen once more and still there at the save: its
  // cells are forgotten by the next episode, which counts their passage.
  learned->integrate(scan_of(0.5, -0.4, 0.0, Walls{{kWall, {0.2, -1.6, 0.8, -1.6}}}), 0xFFU);
  ASSERT_TRUE(learned->obstacle_at(2.0, 0.0));
  ASSERT_TRUE(learned->obstacle_at(0.5, -1.6));
  ASSERT_EQ(learned->traffic_at(0.5, -1.2), 1U);
  ASSERT_EQ(learned->traffic_at(0.5, -1.6), 0U);
  const std::vector<std::uint8_t> bytes = save_map(*learned);
  EXPECT_EQ(bytes.size(), map_file_bytes(96));

  auto loaded = std::make_unique<GuidanceMap<>>();
  const MapLoadResult result = load_map(*loaded, bytes, s);
  ASSERT_TRUE(result) << result.error;
  EXPECT_GT(result.obstacle_cells, 0U);
  EXPECT_GE(result.traffic_cells, 1U);
  EXPECT_EQ(save_map(*loaded), bytes);
  EXPECT_TRUE(loaded->obstacle_at(2.0, 0.0)) << "the wall";
  EXPECT_FALSE(loaded->obstacle_at(0.3, 1.21)) << "not the trail";
  EXPECT_EQ(loaded->traffic_at(0.5, -1.2), 1U) << "the lane";
  EXPECT_FALSE(loaded->obstacle_at(0.5, -1.6)) << "not what moved";
  EXPECT_EQ(loaded->traffic_at(0.5, -1.6), 1U) << "its passage, as a new episode counts it";

  // Both maps, in a new episode with the same start and goal, are the same
  // map (the thing's cells, forgotten, counted their passage in both) and
  // plan alike.
  learned->start_episode(0.1, 0.1, 5.0, 0.2, 0.2, s);
  loaded->start_episode(0.1, 0.1, 5.0, 0.2, 0.2, s);
  EXPECT_EQ(save_map(*loaded), save_map(*learned));
  EXPECT_TRUE(loaded->obstacle_at(2.0, 0.0)) << "kept by the episode";
  EXPECT_TRUE(loaded->settled_at(2.0, 0.0));
  const auto a = learned->guide(0.1, 0.1, 0.0);
  const auto b = loaded->guide(0.1, 0.1, 0.0);
  ASSERT_TRUE(a.has_value());
  ASSERT_TRUE(b.has_value());
  EXPECT_EQ(a->x, b->x);
  EXPECT_EQ(a->y, b->y);
  EXPECT_GT(bearing_of(*b, 0.1, 0.1), 0.2) << "planned round the wall from the start";
  EXPECT_EQ(learned->way_length(), loaded->way_length());
}

TEST(MapCodec, BadBytesAreRefusedWithAReasonAndChangeNothing) {
  const GuidanceSettings s;
  auto learned = std::make_unique<GuidanceMap<>>();
  learned->reset(0.0, 0.0, 5.0, 0.0, 0.2, s);
  for (int k = 0; k < s.lasting_hits; ++k)
    learned->integrate(scan_of(0.0, 0.0, 0.0, Walls{{{2.0, -3.0, 2.0, 1.0}}}));
  const std::vector<std::uint8_t> good = save_map(*learned);

  auto target = std::make_unique<GuidanceMap<>>();
  target->reset(10.0, 10.0, 12.0, 10.0, 0.2, s);
  for (int k = 0; k < s.lasting_hits; ++k)
    target->integrate(scan_of(10.0, 10.0, 0.0, Walls{{{11.0, 9.0, 11.0, 11.0}}}));
  const std::vector<std::uint8_t> before = save_map(*target);
  // Rewrites the CRC so that only the change is wrong.
  const auto with_crc = [](std::vector<std::uint8_t> b) {
    const std::uint32_t crc = crc32(std::span<const std::uint8_t>(b).first(b.size() - 4));
    for (std::size_t i = 0; i < 4; ++i)
      b[b.size() - 4 + i] = static_cast<std::uint8_t>(crc >> (8 * i));
    return b;
  };
  const auto refused = [&](const std::vector<std::uint8_t>& bytes, const std::string& reason) {
    const MapLoadResult r = load_map(*target, bytes, s);
    EXPECT_FALSE(r);
    EXPECT_NE(r.error.find(reason), std::string::npos) << r.error;
    EXPECT_EQ(save_map(*target), before) << "unchanged after: " << r.error;
  };
  refused({}, "truncated");
  refused(std::vector<std::uint8_t>(good.begin(), good.end() - 1), "truncated");
  auto longer = good;
  longer.push_back(0);
  refused(longer, "trailing bytes");
  auto magic = good;
  magic[0] = 'X';
  refused(magic, "bad magic");
  auto version = good;
  version[8] = 2;
  refused(with_crc(version), "unsupported format version 2");
  auto side = good;
  side[10] = 95;
  refused(with_crc(side), "map size differs");
  auto flipped = good;
  flipped[kMapHeaderBytes + 100] ^= 1U;
  refused(flipped, "checksum mismatch");
  auto reserved = good;
  reserved[12] = 1;
  refused(with_crc(reserved), "reserved");
  auto cell = good;
  std::fill(cell.begin() + 32, cell.begin() + 40, std::uint8_t{0});  // cell size 0
  refused(with_crc(cell), "cell size");
  auto origin = good;
  std::fill(origin.begin() + 16, origin.begin() + 24, std::uint8_t{0xFF});  // NaN
  refused(with_crc(origin), "origin");
  auto radius = good;
  std::fill(radius.begin() + 40, radius.begin() + 48, std::uint8_t{0});
  refused(with_crc(radius), "robot radius");
  // An obstacle cell with too few hits, and a free cell with hits.
  constexpr std::size_t kCells = GuidanceMap<>::kCells;
  std::size_t wall_cell = kCells;
  for (std::size_t c = 0; c < kCells && wall_cell == kCells; ++c)
    wall_cell = good[kMapHeaderBytes + c] != 0 ? c : kCells;
  ASSERT_LT(wall_cell, kCells);
  auto few = good;
  few[kMapHeaderBytes + kCells + wall_cell] = 1;
  refused(with_crc(few), "hit at 1 decisions");
  auto free_hits = good;
  free_hits[kMapHeaderBytes + kCells + (wall_cell + kCells / 2) % kCells] = 7;
  refused(with_crc(free_hits), "a free cell with a hit count");
  auto mover = good;
  mover[kMapHeaderBytes + 2 * kCells + wall_cell] = 2;
  refused(with_crc(mover), "a mover mark that is not 0 or 1");
  auto free_mover = good;
  free_mover[kMapHeaderBytes + 2 * kCells + (wall_cell + kCells / 2) % kCells] = 1;
  refused(with_crc(free_mover), "a mover mark");
  // A map never laid out saves a file that is refused, not an empty map.
  refused(save_map(*std::make_unique<GuidanceMap<>>()), "cell size");
}

}  // namespace
}  // namespace swarm::core
