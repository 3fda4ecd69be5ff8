#include "swarm/sim/maze.hpp"

#include <gtest/gtest.h>

#include <string>

namespace swarm::sim {
namespace {

const std::string kMazes = SWARM_MAZES_DIR;

Maze must_load(const std::string& name) {
  auto result = Maze::load(kMazes + "/" + name);
  EXPECT_TRUE(result.maze.has_value()) << result.error;
  return std::move(*result.maze);
}

// The optimal average steps to food reported in the literature (Lanzi 1999,
// Butz and Wilson 2001, Wilson 1994).
TEST(Maze, ShippedGridsHaveTheLiteratureOptimum) {
  EXPECT_NEAR(must_load("woods1.txt").optimal_average_steps(), 1.6875, 1e-9);
  EXPECT_NEAR(must_load("woods2.txt").optimal_average_steps(), 1.6875, 1e-9);
  EXPECT_NEAR(must_load("maze4.txt").optimal_average_steps(), 3.5, 1e-9);
  EXPECT_NEAR(must_load("maze5.txt").optimal_average_steps(), 4.611, 1e-3);
  EXPECT_NEAR(must_load("maze6.txt").optimal_average_steps(), 5.194, 1e-3);
  EXPECT_NEAR(must_load("woods14.txt").optimal_average_steps(), 9.5, 1e-9);
  EXPECT_EQ(must_load("woods14.txt").free_cells().size(), 18U);
}

TEST(Maze, RejectsBadGridsNamingFileAndLine) {
  EXPECT_EQ(Maze::parse("", "g.txt").error, "g.txt:1: empty grid");
  EXPECT_EQ(Maze::parse("\n\n", "g.txt").error, "g.txt:1: empty grid");
  EXPECT_EQ(Maze::parse("**F\n**\n", "g.txt").error,
            "g.txt:2: row has 2 cells, the first row 3 (grid not rectangular)");
  EXPECT_EQ(Maze::parse("**F\n\n***\n", "g.txt").error, "g.txt:2: empty row inside the grid");
  EXPECT_EQ(Maze::parse("***\n*X*\n", "g.txt").error,
            "g.txt:2: unknown character 'X' in column 2 (expected O Q T obstacle, F G food, * . "
            "free)");
  EXPECT_EQ(Maze::parse("***\n***\n", "g.txt").error, "g.txt:1: grid has no food cell (F or G)");
  EXPECT_EQ(Maze::parse("OOF\nQTG\n", "g.txt").error, "g.txt:1: grid has no free cell (* or .)");
  EXPECT_EQ(Maze::load(kMazes + "/no-such-file.txt").error,
            kMazes + "/no-such-file.txt: cannot open file");
  EXPECT_FALSE(Maze::parse("**F\n**\n", "g.txt").maze.has_value());
}

TEST(Maze, AcceptsWindowsLineEndingsAndDots) {
  const auto result = Maze::parse("..F\r\nO*.\r\n", "g.txt");
  ASSERT_TRUE(result.maze.has_value()) << result.error;
  EXPECT_EQ(result.maze->width(), 3);
  EXPECT_EQ(result.maze->height(), 2);
  EXPECT_EQ(result.maze->free_cells().size(), 4U);
}

TEST(Maze, NeighboursWrapAroundTheTorus) {
  const auto maze = *Maze::parse("*O*\n**F\n*Q*\n", "g.txt").maze;
  EXPECT_EQ(maze.neighbour({0, 0}, 0), (MazePosition{0, 2}));  // N wraps to the bottom
  EXPECT_EQ(maze.neighbour({0, 0}, 7), (MazePosition{2, 2}));  // NW wraps both ways
  EXPECT_EQ(maze.neighbour({2, 1}, 2), (MazePosition{0, 1}));  // E wraps to the left
  EXPECT_EQ(maze.neighbour({1, 1}, 3), (MazePosition{2, 2}));  // SE
}

TEST(Maze, SensesNeighboursClockwiseFromNorth) {
  // Agent at the centre (1,1): N 'O', NE '*', E 'F', SE '*', S 'Q', SW '*', W '*', NW '*'.
  const auto maze = *Maze::parse("*O*\n**F\n*Q*\n", "g.txt").maze;
  MazeEnvironment two_bits(maze, 2, 1);
  two_bits.place({1, 1});
  EXPECT_EQ(two_bits.input_bits(), 16U);
  EXPECT_EQ(two_bits.sense().to_string(16), "0100110001000000");
  MazeEnvironment three_bits(maze, 3, 1);
  three_bits.place({1, 1});
  EXPECT_EQ(three_bits.input_bits(), 24U);
  EXPECT_EQ(three_bits.sense().to_string(24), "010000110000011000000000");
}

TEST(Maze, ObstaclesBlockAndFoodEndsTheTrial) {
  const auto maze = *Maze::parse("*O*\n**F\n*Q*\n", "g.txt").maze;
  MazeEnvironment env(maze, 2, 1);
  env.place({1, 1});
  auto result = env.step(0);  // north into 'O'
  EXPECT_FALSE(result.reached_food);
  EXPECT_EQ(result.reward, 0.0);
  EXPECT_EQ(env.position(), (MazePosition{1, 1}));
  result = env.step(6);  // west onto a free cell
  EXPECT_EQ(env.position(), (MazePosition{0, 1}));
  EXPECT_FALSE(result.reached_food);
  result = env.step(6);  // west again wraps onto the food at (2,1)
  EXPECT_TRUE(result.reached_food);
  EXPECT_EQ(result.reward, Maze::kFoodReward);
}

TEST(Maze, TrialsStartOnFreeCellsDeterministically) {
  const auto maze = must_load("maze5.txt");
  MazeEnvironment a(maze, 2, 77);
  MazeEnvironment b(maze, 2, 77);
  for (int i = 0; i < 200; ++i) {
    a.start_trial();
    b.start_trial();
    ASSERT_EQ(a.position(), b.position());
    ASSERT_EQ(maze.at(a.position()), MazeCell::kFree);
  }
}

}  // namespace
}  // namespace swarm::sim
