// Hand-computed cases for the simulator's plane geometry: ray casts against
// segments, circles and a concave U polygon, containment, closest points,
// disc contacts and bounding boxes.
#include "swarm/sim/geometry.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "swarm/core/random.hpp"

namespace swarm::sim {
namespace {

constexpr Vec2 kEast{1.0, 0.0};
constexpr Vec2 kNorth{0.0, 1.0};
constexpr Vec2 kSouth{0.0, -1.0};
constexpr Vec2 kWest{-1.0, 0.0};

Ray ray_from(Vec2 origin, Vec2 direction, double max_range = 10.0) {
  return Ray{origin, direction, max_range};
}

// A U open at the top: outer 6 x 6, slot x in [2, 4], y in [2, 6].
// Counter-clockwise; area 36 - 8 = 28.
Polygon u_shape(bool clockwise = false) {
  std::vector<Vec2> v{{0, 0}, {6, 0}, {6, 6}, {4, 6}, {4, 2}, {2, 2}, {2, 6}, {0, 6}};
  if (clockwise)
    std::reverse(v.begin(), v.end());
  return *make_polygon(v);
}

Polygon square_0_to_4(bool clockwise = false) {
  std::vector<Vec2> v{{0, 0}, {4, 0}, {4, 4}, {0, 4}};
  if (clockwise)
    std::reverse(v.begin(), v.end());
  return *make_polygon(v);
}

TEST(GeometryRaySegment, HitsAcrossTheRay) {
  EXPECT_EQ(ray_hit(ray_from({0, 0}, kEast), Segment{{3, -1}, {3, 1}}), 3.0);
  // Segment orientation does not matter.
  EXPECT_EQ(ray_hit(ray_from({0, 0}, kEast), Segment{{3, 1}, {3, -1}}), 3.0);
}

TEST(GeometryRaySegment, DiagonalRay) {
  const auto t = ray_hit(ray_from({0, 0}, {0.6, 0.8}), Segment{{0, 5}, {10, 5}});
  ASSERT_TRUE(t);
  EXPECT_DOUBLE_EQ(*t, 6.25);  // 5 / 0.8
}

TEST(GeometryRaySegment, MissesBesideTheSegment) {
  EXPECT_EQ(ray_hit(ray_from({0, 0}, kEast), Segment{{3, 1}, {3, 2}}), std::nullopt);
  EXPECT_EQ(ray_hit(ray_from({0, 0}, kEast), Segment{{3, 1e-9}, {3, 2}}), std::nullopt);
}

TEST(GeometryRaySegment, ParallelOffsetMisses) {
  EXPECT_EQ(ray_hit(ray_from({0, 0}, kEast), Segment{{1, 1}, {5, 1}}), std::nullopt);
}

TEST(GeometryRaySegment, CollinearHitsNearestPoint) {
  EXPECT_EQ(ray_hit(ray_from({0, 0}, kEast), Segment{{5, 0}, {2, 0}}), 2.0);
  EXPECT_EQ(ray_hit(ray_from({0, 0}, kEast), Segment{{-1, 0}, {1, 0}}), 0.0);
  EXPECT_EQ(ray_hit(ray_from({0, 0}, kEast), Segment{{-5, 0}, {-2, 0}}), std::nullopt);
  EXPECT_EQ(ray_hit(ray_from({0, 0}, kEast, 1.5), Segment{{2, 0}, {5, 0}}), std::nullopt);
}

TEST(GeometryRaySegment, BehindTheOriginMisses) {
  EXPECT_EQ(ray_hit(ray_from({0, 0}, kEast), Segment{{-3, -1}, {-3, 1}}), std::nullopt);
  EXPECT_EQ(ray_hit(ray_from({0, 0}, kWest), Segment{{3, -1}, {3, 1}}), std::nullopt);
}

TEST(GeometryRaySegment, HitExactlyAtMaxRangeCounts) {
  EXPECT_EQ(ray_hit(ray_from({0, 0}, kEast, 3.0), Segment{{3, -1}, {3, 1}}), 3.0);
  EXPECT_EQ(ray_hit(ray_from({0, 0}, kEast, 2.999), Segment{{3, -1}, {3, 1}}), std::nullopt);
}

TEST(GeometryRaySegment, GrazingAnEndpointHits) {
  EXPECT_EQ(ray_hit(ray_from({0, 0}, kEast), Segment{{3, 0}, {3, 2}}), 3.0);
  EXPECT_EQ(ray_hit(ray_from({0, 0}, kEast), Segment{{5, -2}, {3, 0}}), 3.0);
}

TEST(GeometryRaySegment, OriginOnTheSegmentIsZero) {
  EXPECT_EQ(ray_hit(ray_from({3, 0}, kEast), Segment{{3, -1}, {3, 1}}), 0.0);
}

TEST(GeometryRaySegment, ZeroLengthSegmentIsAPoint) {
  EXPECT_EQ(ray_hit(ray_from({0, 0}, kEast), Segment{{4, 0}, {4, 0}}), 4.0);
  EXPECT_EQ(ray_hit(ray_from({0, 0}, kEast), Segment{{4, 1}, {4, 1}}), std::nullopt);
}

TEST(GeometryRayCircle, HitsFromOutside) {
  EXPECT_EQ(ray_hit(ray_from({0, 0}, kEast), Circle{{5, 0}, 1}), 4.0);
  const auto t = ray_hit(ray_from({0, 0}, {0.6, 0.8}), Circle{{3, 4}, 1});
  ASSERT_TRUE(t);
  EXPECT_DOUBLE_EQ(*t, 4.0);
}

TEST(GeometryRayCircle, TangentHits) {
  EXPECT_EQ(ray_hit(ray_from({0, 0}, kEast), Circle{{5, 1}, 1}), 5.0);
  EXPECT_EQ(ray_hit(ray_from({0, 0}, kEast), Circle{{5, 1.5}, 1}), std::nullopt);
}

TEST(GeometryRayCircle, FromInsideReportsTheExit) {
  EXPECT_EQ(ray_hit(ray_from({5, 0}, kEast), Circle{{5, 0}, 1}), 1.0);
  EXPECT_EQ(ray_hit(ray_from({4.5, 0}, kWest), Circle{{5, 0}, 1}), 0.5);
  EXPECT_EQ(ray_hit(ray_from({4, 0}, kEast), Circle{{5, 0}, 1}), 0.0);  // on the boundary
}

TEST(GeometryRayCircle, BehindAndOutOfRangeMiss) {
  EXPECT_EQ(ray_hit(ray_from({0, 0}, kEast), Circle{{-5, 0}, 1}), std::nullopt);
  EXPECT_EQ(ray_hit(ray_from({0, 0}, kEast, 3.5), Circle{{5, 0}, 1}), std::nullopt);
  EXPECT_EQ(ray_hit(ray_from({0, 0}, kEast, 4.0), Circle{{5, 0}, 1}), 4.0);
}

TEST(GeometryRayPolygon, IntoTheMouthOfTheUHitsTheInnerBackWall) {
  // From (3, 10) straight down: the slot is open at y = 6, the back wall is
  // the edge (4,2)-(2,2), so the hit is at 10 - 2 = 8.
  EXPECT_EQ(ray_hit(ray_from({3, 10}, kSouth), u_shape()), 8.0);
  EXPECT_EQ(ray_hit(ray_from({3, 10}, kSouth), u_shape(true)), 8.0);
  EXPECT_EQ(ray_hit(ray_from({3, 10}, kSouth, 7.9), u_shape()), std::nullopt);
  // Across the slot from inside it: the right arm's inner wall x = 4.
  EXPECT_EQ(ray_hit(ray_from({3, 4}, kEast), u_shape()), 1.0);
  // From the left, at arm height: the outer wall x = 0.
  EXPECT_EQ(ray_hit(ray_from({-1, 4}, kEast), u_shape()), 1.0);
}

TEST(GeometryRayPolygon, FromInsideReportsTheNearestEdge) {
  EXPECT_EQ(ray_hit(ray_from({1, 4}, kEast), u_shape()), 1.0);   // arm's inner wall
  EXPECT_EQ(ray_hit(ray_from({1, 4}, kNorth), u_shape()), 2.0);  // top of the arm
  EXPECT_EQ(ray_hit(ray_from({3, 1}, kNorth), u_shape()), 1.0);  // back wall from below
}

TEST(GeometryRayPolygon, ThroughAVertex) {
  const Vec2 diagonal{std::sqrt(0.5), std::sqrt(0.5)};
  const auto t = ray_hit(ray_from({-1, -1}, diagonal), u_shape());
  ASSERT_TRUE(t);
  EXPECT_DOUBLE_EQ(*t, std::sqrt(2.0));
  EXPECT_EQ(ray_hit(ray_from({-1, 0}, kEast), u_shape()), 1.0);  // along the bottom edge
}

// A closed polygon has no gaps: every ray from an inside point leaves it,
// also rays aimed exactly at a vertex shared by two edges. At least 4
// vertices with angular gaps below pi keep the center inside.
TEST(GeometryRayPolygon, RaysFromInsideAlwaysLeaveAStarPolygon) {
  core::Random random(5);
  for (int shape = 0; shape < 200; ++shape) {
    const Vec2 center{random.uniform(-50, 50), random.uniform(-50, 50)};
    const auto count = static_cast<std::size_t>(4 + random.below(kMaxPolygonVertices - 3));
    std::vector<Vec2> v(count);
    for (std::size_t i = 0; i < count; ++i) {
      const double angle = 2.0 * std::numbers::pi *
                           (static_cast<double>(i) + 0.8 * random.uniform01()) /
                           static_cast<double>(count);
      v[i] = center + random.uniform(0.5, 4.0) * unit_from_angle(angle);
    }
    const Polygon star = *make_polygon(v);
    for (const Vec2 vertex : v) {
      const Vec2 to_vertex = vertex - center;
      const double distance = length(to_vertex);
      const auto t = ray_hit(Ray{center, (1.0 / distance) * to_vertex, 10.0}, star);
      ASSERT_TRUE(t) << "shape " << shape;
      EXPECT_LE(*t, distance + 1e-9);
    }
    for (int i = 0; i < 50; ++i) {
      const Ray ray{center, unit_from_angle(random.uniform(0, 2 * std::numbers::pi)), 10.0};
      const auto t = ray_hit(ray, star);
      ASSERT_TRUE(t) << "shape " << shape;
      EXPECT_NEAR(distance_to_boundary(star, ray.origin + *t * ray.direction), 0.0, 1e-9);
    }
  }
}

TEST(GeometryRayPolygon, Misses) {
  EXPECT_EQ(ray_hit(ray_from({-1, 7}, kEast), u_shape()), std::nullopt);
  EXPECT_EQ(ray_hit(ray_from({-1, 4}, kWest), u_shape()), std::nullopt);
}

TEST(GeometryPolygon, MakePolygonChecksItsInput) {
  EXPECT_EQ(make_polygon(std::vector<Vec2>{{0, 0}, {1, 0}}), std::nullopt);
  EXPECT_EQ(make_polygon(std::vector<Vec2>(kMaxPolygonVertices + 1, Vec2{})), std::nullopt);
  EXPECT_EQ(make_polygon(
                std::vector<Vec2>{{0, 0}, {1, 0}, {std::numeric_limits<double>::quiet_NaN(), 1}}),
            std::nullopt);
  const auto full = make_polygon(std::vector<Vec2>(kMaxPolygonVertices, Vec2{}));
  ASSERT_TRUE(full);
  EXPECT_EQ(full->vertex_count, kMaxPolygonVertices);
}

TEST(GeometryPolygon, SignedAreaGivesOrientation) {
  EXPECT_EQ(twice_signed_area(u_shape()), 56.0);
  EXPECT_EQ(twice_signed_area(u_shape(true)), -56.0);
}

TEST(GeometryPointInPolygon, ConcaveU) {
  for (const bool clockwise : {false, true}) {
    const Polygon u = u_shape(clockwise);
    EXPECT_TRUE(contains(u, {1, 4}));   // left arm
    EXPECT_TRUE(contains(u, {5, 4}));   // right arm
    EXPECT_TRUE(contains(u, {3, 1}));   // base
    EXPECT_FALSE(contains(u, {3, 4}));  // in the slot
    EXPECT_FALSE(contains(u, {3, 7}));
    EXPECT_FALSE(contains(u, {-1, 1}));
    // Same y as the vertices (2, 2) and (4, 2): crossings counted once.
    EXPECT_TRUE(contains(u, {1, 2}));
    EXPECT_FALSE(contains(u, {7, 2}));
    EXPECT_FALSE(contains(u, {-1, 6}));  // level with the top edges
    // Boundary points belong to the polygon.
    EXPECT_TRUE(contains(u, {3, 2}));
    EXPECT_TRUE(contains(u, {0, 0}));
    EXPECT_TRUE(contains(u, {4, 5}));
  }
}

TEST(GeometryClosestPoint, OnSegment) {
  const Segment s{{0, 0}, {2, 0}};
  EXPECT_EQ(closest_point_on_segment({1, 1}, s), (Vec2{1, 0}));
  EXPECT_EQ(distance_to_segment({1, 1}, s), 1.0);
  EXPECT_EQ(closest_point_on_segment({-3, 4}, s), (Vec2{0, 0}));
  EXPECT_EQ(distance_to_segment({-3, 4}, s), 5.0);
  EXPECT_EQ(closest_point_on_segment({5, -4}, s), (Vec2{2, 0}));
  EXPECT_EQ(distance_to_segment({5, 4}, s), 5.0);
  EXPECT_EQ(distance_to_segment({4, 5}, Segment{{1, 1}, {1, 1}}), 5.0);
}

TEST(GeometryClosestPoint, PolygonBoundaryDistance) {
  EXPECT_EQ(distance_to_boundary(u_shape(), {3, 4}), 1.0);
  EXPECT_EQ(distance_to_boundary(u_shape(), {3, 1}), 1.0);
  EXPECT_EQ(distance_to_boundary(u_shape(), {1, 10}), 4.0);
}

TEST(GeometryDiscContact, Segment) {
  const Segment floor{{-1, 0}, {1, 0}};
  auto c = disc_contact(Circle{{0, 0.5}, 1}, floor);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->normal, (Vec2{0, 1}));
  EXPECT_EQ(c->penetration, 0.5);
  c = disc_contact(Circle{{0, 1}, 1}, floor);  // touching counts
  ASSERT_TRUE(c);
  EXPECT_EQ(c->penetration, 0.0);
  EXPECT_EQ(disc_contact(Circle{{0, 1.5}, 1}, floor), std::nullopt);
  c = disc_contact(Circle{{0, 0}, 1}, floor);  // centre on the segment
  ASSERT_TRUE(c);
  EXPECT_EQ(c->normal, (Vec2{0, 1}));
  EXPECT_EQ(c->penetration, 1.0);
  c = disc_contact(Circle{{4, 4}, 5}, floor);  // beyond the end: corner contact
  ASSERT_TRUE(c);
  EXPECT_DOUBLE_EQ(c->penetration, 0.0);
  EXPECT_DOUBLE_EQ(c->normal.x, 0.6);
  EXPECT_DOUBLE_EQ(c->normal.y, 0.8);
}

TEST(GeometryDiscContact, Circle) {
  EXPECT_EQ(disc_contact(Circle{{0, 0}, 1}, Circle{{3, 0}, 1.5}), std::nullopt);
  auto c = disc_contact(Circle{{0, 0}, 1}, Circle{{2, 0}, 1.5});
  ASSERT_TRUE(c);
  EXPECT_EQ(c->normal, (Vec2{-1, 0}));
  EXPECT_EQ(c->penetration, 0.5);
  c = disc_contact(Circle{{0, 0}, 1}, Circle{{2.5, 0}, 1.5});
  ASSERT_TRUE(c);
  EXPECT_EQ(c->penetration, 0.0);
  c = disc_contact(Circle{{1, 1}, 1}, Circle{{1, 1}, 1.5});
  ASSERT_TRUE(c);
  EXPECT_EQ(c->normal, (Vec2{1, 0}));
  EXPECT_EQ(c->penetration, 2.5);
}

TEST(GeometryDiscContact, PolygonOutsideInsideAndOnTheBoundary) {
  for (const bool clockwise : {false, true}) {
    const Polygon square = square_0_to_4(clockwise);
    auto c = disc_contact(Circle{{5, 2}, 1.5}, square);
    ASSERT_TRUE(c);
    EXPECT_EQ(c->normal, (Vec2{1, 0}));
    EXPECT_EQ(c->penetration, 0.5);
    EXPECT_EQ(disc_contact(Circle{{5, 2}, 0.5}, square), std::nullopt);
    c = disc_contact(Circle{{3.5, 2}, 0.25}, square);  // wholly inside
    ASSERT_TRUE(c);
    EXPECT_EQ(c->normal, (Vec2{1, 0}));
    EXPECT_EQ(c->penetration, 0.75);
    c = disc_contact(Circle{{4, 2}, 1}, square);  // centre on the edge x = 4
    ASSERT_TRUE(c);
    EXPECT_EQ(c->normal, (Vec2{1, 0}));
    EXPECT_EQ(c->penetration, 1.0);
    c = disc_contact(Circle{{5, 5}, 2}, square);  // at the corner (4, 4)
    ASSERT_TRUE(c);
    EXPECT_DOUBLE_EQ(c->penetration, 2.0 - std::sqrt(2.0));
    EXPECT_DOUBLE_EQ(c->normal.x, std::sqrt(0.5));
    EXPECT_DOUBLE_EQ(c->normal.y, std::sqrt(0.5));
  }
}

TEST(GeometryDiscContact, InTheSlotOfTheU) {
  EXPECT_EQ(disc_contact(Circle{{3, 4}, 0.5}, u_shape()), std::nullopt);
  const auto c = disc_contact(Circle{{3, 4}, 1}, u_shape());  // touches both arms
  ASSERT_TRUE(c);
  EXPECT_EQ(c->penetration, 0.0);
  EXPECT_EQ(std::abs(c->normal.x), 1.0);
}

TEST(GeometryBoundingBox, EachShape) {
  const Aabb s = bounding_box(Segment{{3, -1}, {1, 2}});
  EXPECT_EQ(s.min, (Vec2{1, -1}));
  EXPECT_EQ(s.max, (Vec2{3, 2}));
  const Aabb c = bounding_box(Circle{{1, 2}, 3});
  EXPECT_EQ(c.min, (Vec2{-2, -1}));
  EXPECT_EQ(c.max, (Vec2{4, 5}));
  const Aabb p = bounding_box(u_shape());
  EXPECT_EQ(p.min, (Vec2{0, 0}));
  EXPECT_EQ(p.max, (Vec2{6, 6}));
  EXPECT_TRUE(overlaps(s, c));
  EXPECT_TRUE(overlaps(Aabb{{0, 0}, {1, 1}}, Aabb{{1, 1}, {2, 2}}));  // corner touch
  EXPECT_FALSE(overlaps(Aabb{{0, 0}, {1, 1}}, Aabb{{1.5, 0}, {2, 1}}));
}

TEST(GeometryRayBox, Interval) {
  const Aabb box{{1, 1}, {3, 3}};
  auto i = ray_box_interval(ray_from({0, 2}, kEast), box);
  ASSERT_TRUE(i);
  EXPECT_EQ(i->t_enter, 1.0);
  EXPECT_EQ(i->t_exit, 3.0);
  i = ray_box_interval(ray_from({2, 2}, kNorth), box);  // from inside
  ASSERT_TRUE(i);
  EXPECT_EQ(i->t_enter, 0.0);
  EXPECT_EQ(i->t_exit, 1.0);
  EXPECT_EQ(ray_box_interval(ray_from({0, 4}, kEast), box), std::nullopt);
  EXPECT_EQ(ray_box_interval(ray_from({0, 2}, kWest), box), std::nullopt);
  EXPECT_EQ(ray_box_interval(ray_from({0, 2}, kEast, 0.5), box), std::nullopt);
}

}  // namespace
}  // namespace swarm::sim
