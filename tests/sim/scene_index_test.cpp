// The grid broad phase of SceneIndex: exact cases in a walled arena, build
// errors, and agreement with a brute-force loop over every shape for
// thousands of random rays and discs in scenes of random segments, circles
// and concave polygons (seeded, so failures reproduce).
#include "swarm/sim/scene_index.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "swarm/core/random.hpp"

namespace swarm::sim {
namespace {

// 10 x 10 arena: walls 0..3 (bottom, right, top, left), then a circle (id 4)
// of radius 1 at (5, 5).
StaticScene walled_arena_with_circle() {
  StaticScene scene;
  scene.add(Segment{{0, 0}, {10, 0}});
  scene.add(Segment{{10, 0}, {10, 10}});
  scene.add(Segment{{10, 10}, {0, 10}});
  scene.add(Segment{{0, 10}, {0, 0}});
  scene.add(Circle{{5, 5}, 1});
  return scene;
}

SceneIndex build_or_fail(StaticScene scene, double cell_size) {
  SceneIndexBuildResult built = SceneIndex::build(std::move(scene), cell_size);
  EXPECT_TRUE(built.index) << built.error;
  return std::move(*built.index);
}

std::optional<SceneRayHit> brute_force_cast(const StaticScene& scene, const Ray& ray) {
  std::optional<SceneRayHit> nearest;
  for (ShapeId id = 0; id < scene.size(); ++id) {
    const std::optional<double> t = scene.ray_hit(id, ray);
    if (t && (!nearest || *t < nearest->distance))
      nearest = SceneRayHit{id, *t};
  }
  return nearest;
}

std::optional<SceneContact> brute_force_deepest(const StaticScene& scene, const Circle& disc,
                                                std::size_t& count) {
  std::optional<SceneContact> deepest;
  count = 0;
  for (ShapeId id = 0; id < scene.size(); ++id) {
    const std::optional<Contact> c = scene.disc_contact(id, disc);
    if (!c)
      continue;
    ++count;
    if (!deepest || c->penetration > deepest->contact.penetration)
      deepest = SceneContact{id, *c};
  }
  return deepest;
}

// A star-shaped (so simple, usually concave) polygon around center.
Polygon random_star(core::Random& random, Vec2 center) {
  const auto vertex_count = static_cast<std::size_t>(3 + random.below(10));
  std::array<Vec2, kMaxPolygonVertices> v{};
  for (std::size_t i = 0; i < vertex_count; ++i) {
    const double angle = 2.0 * std::numbers::pi *
                         (static_cast<double>(i) + 0.8 * random.uniform01()) /
                         static_cast<double>(vertex_count);
    v[i] = center + random.uniform(0.5, 4.0) * unit_from_angle(angle);
  }
  return *make_polygon(std::span<const Vec2>(v.data(), vertex_count));
}

// Random shapes in [0, 100]^2: a third each of segments, circles, polygons.
StaticScene random_scene(core::Random& random, int shape_count) {
  StaticScene scene;
  for (int i = 0; i < shape_count; ++i) {
    const Vec2 p{random.uniform(0, 100), random.uniform(0, 100)};
    switch (random.below(3)) {
      case 0:
        scene.add(Segment{p, p + random.uniform(0, 10) *
                                     unit_from_angle(random.uniform(0, 2 * std::numbers::pi))});
        break;
      case 1:
        scene.add(Circle{p, random.uniform(0.2, 3.0)});
        break;
      default:
        scene.add(random_star(random, p));
        break;
    }
  }
  return scene;
}

Ray random_ray(core::Random& random) {
  // Origins also outside the shapes' bounds, some rays axis-aligned.
  const Vec2 origin{random.uniform(-20, 120), random.uniform(-20, 120)};
  Vec2 direction = unit_from_angle(random.uniform(0, 2 * std::numbers::pi));
  if (random.chance(0.1))
    direction = random.chance(0.5) ? Vec2{random.chance(0.5) ? 1.0 : -1.0, 0.0}
                                   : Vec2{0.0, random.chance(0.5) ? 1.0 : -1.0};
  return Ray{origin, direction, random.uniform(0, 80)};
}

void expect_same_hit(const std::optional<SceneRayHit>& indexed,
                     const std::optional<SceneRayHit>& brute, const Ray& ray) {
  ASSERT_EQ(indexed.has_value(), brute.has_value())
      << "ray from (" << ray.origin.x << ", " << ray.origin.y << ") dir (" << ray.direction.x
      << ", " << ray.direction.y << ") range " << ray.max_range;
  if (!brute)
    return;
  EXPECT_EQ(indexed->distance, brute->distance);
  EXPECT_EQ(indexed->shape, brute->shape);
}

TEST(SceneIndex, ExactHitsInAWalledArena) {
  const SceneIndex index = build_or_fail(walled_arena_with_circle(), 1.0);
  EXPECT_EQ(index.columns(), 11U);
  EXPECT_EQ(index.rows(), 11U);
  SceneQueryScratch scratch = index.make_scratch();

  auto hit = index.cast(Ray{{1, 5}, {1, 0}, 20}, scratch);
  ASSERT_TRUE(hit);
  EXPECT_EQ(hit->shape, 4U);
  EXPECT_EQ(hit->distance, 3.0);

  hit = index.cast(Ray{{1, 1}, {0, 1}, 20}, scratch);  // to the top wall
  ASSERT_TRUE(hit);
  EXPECT_EQ(hit->shape, 2U);
  EXPECT_EQ(hit->distance, 9.0);

  hit = index.cast(Ray{{0.5, 3}, {1, 0}, 20}, scratch);  // along a grid line
  ASSERT_TRUE(hit);
  EXPECT_EQ(hit->shape, 1U);
  EXPECT_EQ(hit->distance, 9.5);

  hit = index.cast(Ray{{-5, 5}, {1, 0}, 20}, scratch);  // from outside the grid
  ASSERT_TRUE(hit);
  EXPECT_EQ(hit->shape, 3U);
  EXPECT_EQ(hit->distance, 5.0);

  const Vec2 diagonal{std::sqrt(0.5), std::sqrt(0.5)};
  hit = index.cast(Ray{{0.5, 0.5}, diagonal, 20}, scratch);  // through cell corners
  ASSERT_TRUE(hit);
  EXPECT_EQ(hit->shape, 4U);
  EXPECT_NEAR(hit->distance, 4.5 * std::sqrt(2.0) - 1.0, 1e-12);

  EXPECT_EQ(index.cast(Ray{{-5, 5}, {-1, 0}, 20}, scratch), std::nullopt);  // away
  EXPECT_EQ(index.cast(Ray{{1, 5}, {1, 0}, 2.5}, scratch), std::nullopt);   // too short
  hit = index.cast(Ray{{1, 5}, {1, 0}, 3.0}, scratch);                      // exactly at range
  ASSERT_TRUE(hit);
  EXPECT_EQ(hit->distance, 3.0);
}

TEST(SceneIndex, ExactContactsInAWalledArena) {
  const SceneIndex index = build_or_fail(walled_arena_with_circle(), 1.0);
  SceneQueryScratch scratch = index.make_scratch();
  EXPECT_EQ(index.deepest_contact(Circle{{3, 3}, 0.5}, scratch), std::nullopt);

  auto c = index.deepest_contact(Circle{{5, 6.5}, 1.0}, scratch);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->shape, 4U);
  EXPECT_EQ(c->contact.penetration, 0.5);
  EXPECT_EQ(c->contact.normal, (Vec2{0, 1}));

  // In the corner: both walls, the left one deeper.
  std::array<SceneContact, 4> out{};
  const Circle corner{{0.25, 0.5}, 1.0};
  ASSERT_EQ(index.contacts(corner, out, scratch), 2U);
  c = index.deepest_contact(corner, scratch);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->shape, 3U);
  EXPECT_EQ(c->contact.penetration, 0.75);
  EXPECT_EQ(c->contact.normal, (Vec2{1, 0}));
  // A too-small output still counts them all.
  EXPECT_EQ(index.contacts(corner, std::span<SceneContact>(out.data(), 1), scratch), 2U);
}

TEST(SceneIndex, EqualDistancesGoToTheLowerId) {
  StaticScene scene;
  scene.add(Circle{{50, 0}, 1});
  scene.add(Segment{{3, -1}, {3, 1}});
  scene.add(Segment{{3, 1}, {3, -1}});
  const SceneIndex index = build_or_fail(std::move(scene), 0.5);
  SceneQueryScratch scratch = index.make_scratch();
  const auto hit = index.cast(Ray{{0, 0}, {1, 0}, 100}, scratch);
  ASSERT_TRUE(hit);
  EXPECT_EQ(hit->shape, 1U);
  EXPECT_EQ(hit->distance, 3.0);
}

TEST(SceneIndex, ConcaveUPolygonInTheIndex) {
  StaticScene scene;
  const std::vector<Vec2> u{{0, 0}, {6, 0}, {6, 6}, {4, 6}, {4, 2}, {2, 2}, {2, 6}, {0, 6}};
  scene.add(*make_polygon(u));
  const SceneIndex index = build_or_fail(std::move(scene), 0.75);
  SceneQueryScratch scratch = index.make_scratch();
  const auto hit = index.cast(Ray{{3, 10}, {0, -1}, 20}, scratch);
  ASSERT_TRUE(hit);
  EXPECT_EQ(hit->distance, 8.0);
  EXPECT_TRUE(index.deepest_contact(Circle{{1, 4}, 0.1}, scratch));   // inside an arm
  EXPECT_FALSE(index.deepest_contact(Circle{{3, 4}, 0.5}, scratch));  // in the slot
}

TEST(SceneIndex, BuildRejectsBadInput) {
  for (const double cell : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN(),
                            std::numeric_limits<double>::infinity()}) {
    const SceneIndexBuildResult built = SceneIndex::build(walled_arena_with_circle(), cell);
    EXPECT_FALSE(built.index);
    EXPECT_NE(built.error.find("cell size"), std::string::npos) << built.error;
  }
  StaticScene not_finite;
  not_finite.add(Segment{{0, 0}, {std::numeric_limits<double>::infinity(), 1}});
  auto built = SceneIndex::build(std::move(not_finite), 1.0);
  EXPECT_FALSE(built.index);
  EXPECT_NE(built.error.find("non-finite"), std::string::npos) << built.error;

  StaticScene negative_radius;
  negative_radius.add(Circle{{0, 0}, -1});
  built = SceneIndex::build(std::move(negative_radius), 1.0);
  EXPECT_FALSE(built.index);
  EXPECT_NE(built.error.find("negative radius"), std::string::npos) << built.error;

  built = SceneIndex::build(walled_arena_with_circle(), 1e-4);
  EXPECT_FALSE(built.index);
  EXPECT_NE(built.error.find("exceeds"), std::string::npos) << built.error;
}

TEST(SceneIndex, EmptySceneAndForeignScratchFindNothing) {
  const SceneIndex empty = build_or_fail(StaticScene{}, 1.0);
  SceneQueryScratch scratch = empty.make_scratch();
  EXPECT_EQ(empty.cast(Ray{{0, 0}, {1, 0}, 10}, scratch), std::nullopt);
  EXPECT_EQ(empty.deepest_contact(Circle{{0, 0}, 1}, scratch), std::nullopt);

  const SceneIndex arena = build_or_fail(walled_arena_with_circle(), 1.0);
  SceneQueryScratch too_small;
  EXPECT_EQ(arena.cast(Ray{{1, 5}, {1, 0}, 20}, too_small), std::nullopt);
}

TEST(SceneIndex, CastEqualsBruteForceOnRandomScenes) {
  core::Random random(20260613);
  const StaticScene scene = random_scene(random, 300);
  for (const double cell : {0.7, 4.0, 25.0, 200.0}) {
    SCOPED_TRACE(cell);
    const SceneIndex index = build_or_fail(scene, cell);
    SceneQueryScratch scratch = index.make_scratch();
    int hits = 0;
    for (int i = 0; i < 3000; ++i) {
      const Ray ray = random_ray(random);
      const auto brute = brute_force_cast(scene, ray);
      hits += brute ? 1 : 0;
      expect_same_hit(index.cast(ray, scratch), brute, ray);
      if (::testing::Test::HasFailure())
        return;
    }
    EXPECT_GT(hits, 1000);  // the comparison is not only about misses
  }
}

TEST(SceneIndex, ContactsEqualBruteForceOnRandomScenes) {
  core::Random random(77);
  const StaticScene scene = random_scene(random, 300);
  for (const double cell : {0.7, 4.0, 25.0}) {
    SCOPED_TRACE(cell);
    const SceneIndex index = build_or_fail(scene, cell);
    SceneQueryScratch scratch = index.make_scratch();
    std::array<SceneContact, 64> out{};
    int touching = 0;
    for (int i = 0; i < 3000; ++i) {
      const Circle disc{{random.uniform(-5, 105), random.uniform(-5, 105)},
                        random.uniform(0.1, 2.0)};
      std::size_t brute_count = 0;
      const auto brute = brute_force_deepest(scene, disc, brute_count);
      const auto indexed = index.deepest_contact(disc, scratch);
      ASSERT_EQ(indexed.has_value(), brute.has_value());
      ASSERT_EQ(index.contacts(disc, out, scratch), brute_count);
      if (!brute)
        continue;
      ++touching;
      EXPECT_EQ(indexed->shape, brute->shape);
      EXPECT_EQ(indexed->contact.penetration, brute->contact.penetration);
    }
    EXPECT_GT(touching, 300);
  }
}

TEST(SceneIndex, ThousandObstaclesCastCorrectly) {
  core::Random random(1000);
  StaticScene scene = random_scene(random, 1000);
  scene.add(Segment{{-10, -10}, {110, -10}});  // an arena around them
  scene.add(Segment{{110, -10}, {110, 110}});
  scene.add(Segment{{110, 110}, {-10, 110}});
  scene.add(Segment{{-10, 110}, {-10, -10}});
  ASSERT_EQ(scene.size(), 1004U);
  const SceneIndex index = build_or_fail(scene, 2.0);
  SceneQueryScratch scratch = index.make_scratch();
  for (int i = 0; i < 3000; ++i) {
    const Ray ray = random_ray(random);
    expect_same_hit(index.cast(ray, scratch), brute_force_cast(scene, ray), ray);
    if (::testing::Test::HasFailure())
      return;
  }
}

}  // namespace
}  // namespace swarm::sim
