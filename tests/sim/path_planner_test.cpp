#include "swarm/sim/path_planner.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace swarm::sim {
namespace {

PathFieldRequest open_arena(Vec2 goal) {
  PathFieldRequest r;
  r.arena_width = 10.0;
  r.arena_height = 10.0;
  r.robot_radius = 0.2;
  r.goal = goal;
  r.goal_radius = 0.3;
  return r;
}

TEST(ShortestPathField, InTheOpenItIsTheStraightLineWithinOnePointFivePercent) {
  const StaticScene empty;
  auto built = ShortestPathField::build(empty, open_arena({9.0, 9.0}));
  ASSERT_TRUE(built.field) << built.error;
  // Straight to the goal area: |start - goal| - goal_radius, in several
  // directions (the 32-direction grid overestimates by at most 1.4%).
  for (const Vec2 start : {Vec2{1.0, 1.0}, Vec2{1.0, 9.0}, Vec2{4.0, 2.0}, Vec2{8.7, 1.3}}) {
    const double straight = std::hypot(9.0 - start.x, 9.0 - start.y) - 0.3;
    const std::optional<double> planned = built.field->length_from(start);
    ASSERT_TRUE(planned);
    EXPECT_GE(*planned, straight - 0.05);
    EXPECT_LE(*planned, straight * 1.015 + 0.05) << start.x << "," << start.y;
  }
}

TEST(ShortestPathField, AWallMakesTheRobotGoAroundItsEnd) {
  StaticScene scene;
  scene.add(Segment{{5.0, 0.0}, {5.0, 8.0}});  // a wall from the bottom to y = 8
  auto built = ShortestPathField::build(scene, open_arena({8.0, 1.0}));
  ASSERT_TRUE(built.field) << built.error;
  const Vec2 start{2.0, 1.0};
  // Around the wall's end, keeping the robot's radius: via (5, 8.2).
  const double around =
      std::hypot(3.0, 7.2) + std::hypot(3.0, 7.2) - 0.3;  // start -> (5, 8.2) -> goal
  const std::optional<double> planned = built.field->length_from(start);
  ASSERT_TRUE(planned);
  EXPECT_GT(*planned, around - 0.1);
  EXPECT_LT(*planned, around * 1.015 + 0.1);
  EXPECT_FALSE(built.field->free(100, 20));  // on the wall (x = 5.0, y = 1.0)
}

TEST(ShortestPathField, AClosedBoxIsUnreachable) {
  StaticScene scene;
  const Vec2 box[] = {{6.0, 6.0}, {9.0, 6.0}, {9.0, 9.0}, {6.0, 9.0}};
  scene.add(make_polygon(box).value());
  scene.add(Segment{{1.0, 3.0}, {3.0, 3.0}});
  // The goal inside a solid box: no free cell near it.
  auto inside = ShortestPathField::build(scene, open_arena({7.5, 7.5}));
  EXPECT_FALSE(inside.field);
  EXPECT_NE(inside.error.find("no free cell"), std::string::npos);
  // A ring of walls around the start: the goal cannot be reached from it.
  StaticScene ring;
  ring.add(Segment{{1.0, 1.0}, {3.0, 1.0}});
  ring.add(Segment{{3.0, 1.0}, {3.0, 3.0}});
  ring.add(Segment{{3.0, 3.0}, {1.0, 3.0}});
  ring.add(Segment{{1.0, 3.0}, {1.0, 1.0}});
  auto built = ShortestPathField::build(ring, open_arena({8.0, 8.0}));
  ASSERT_TRUE(built.field) << built.error;
  EXPECT_FALSE(built.field->length_from({2.0, 2.0}));
  EXPECT_TRUE(built.field->length_from({5.0, 5.0}));
}

TEST(ShortestPathField, BadRequestsNameWhatIsWrong) {
  const StaticScene empty;
  PathFieldRequest r = open_arena({5.0, 5.0});
  r.resolution = 0.0;
  EXPECT_NE(ShortestPathField::build(empty, r).error.find("resolution"), std::string::npos);
  r = open_arena({5.0, 5.0});
  r.resolution = 1e-4;  // 1e10 cells
  EXPECT_NE(ShortestPathField::build(empty, r).error.find("grid cells"), std::string::npos);
  r = open_arena({5.0, 5.0});
  r.robot_radius = std::nan("");
  EXPECT_FALSE(ShortestPathField::build(empty, r).field);
}

}  // namespace
}  // namespace swarm::sim
