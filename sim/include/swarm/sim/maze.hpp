// Maze and woods environments for multistep XCS (Wilson 1994, Lanzi 1999):
// a toroidal grid read from text, an agent that senses its 8 neighbours and
// moves to one of them, food that ends a trial with reward 1000.
//
// Grid text, one row per line: 'O', 'Q', 'T' obstacle; 'F', 'G' food; '*' or
// '.' free. All rows equally long; at least one food and one free cell.
// Sensing, clockwise from north (N, NE, E, SE, S, SW, W, NW), neighbour k at
// input bits [k*b, k*b + b), most significant code bit first:
//   2 bits: free 00, obstacle 01, food 11
//   3 bits: free 000, O 010, Q 011, F 110, G 111, T as O
// Action k moves to neighbour k; into an obstacle, the agent stays.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "swarm/core/random.hpp"
#include "swarm/core/ternary.hpp"

namespace swarm::sim {

enum class MazeCell : std::uint8_t { kFree, kObstacleO, kObstacleQ, kObstacleT, kFoodF, kFoodG };

constexpr bool is_obstacle(MazeCell c) noexcept {
  return c == MazeCell::kObstacleO || c == MazeCell::kObstacleQ || c == MazeCell::kObstacleT;
}
constexpr bool is_food(MazeCell c) noexcept {
  return c == MazeCell::kFoodF || c == MazeCell::kFoodG;
}

struct MazePosition {
  int x = 0;
  int y = 0;
  friend bool operator==(const MazePosition&, const MazePosition&) = default;
};

struct MazeParseResult;

class Maze {
 public:
  static constexpr int kDirections = 8;
  static constexpr double kFoodReward = 1000.0;

  // Parses grid text; `source` names it in error messages (a file name).
  static MazeParseResult parse(std::string_view text, std::string_view source);
  // Reads and parses a file.
  static MazeParseResult load(const std::string& path);

  int width() const noexcept { return width_; }
  int height() const noexcept { return height_; }
  MazeCell at(MazePosition p) const noexcept { return cells_[index(p)]; }
  // Row-major index of a cell (0 <= x < width, 0 <= y < height).
  std::size_t index(MazePosition p) const noexcept {
    return static_cast<std::size_t>(p.y) * static_cast<std::size_t>(width_) +
           static_cast<std::size_t>(p.x);
  }
  const std::vector<MazePosition>& free_cells() const noexcept { return free_cells_; }

  // The neighbour in direction k (0 = N, clockwise), on the torus.
  MazePosition neighbour(MazePosition p, int direction) const noexcept;

  // Fewest moves from each free cell to food (breadth-first search on the
  // torus; -1 where food cannot be reached), in free_cells() order.
  std::vector<int> steps_to_food() const;
  // Mean of steps_to_food() over free cells from which food is reachable:
  // the optimal average trial length of the literature.
  double optimal_average_steps() const;

 private:
  Maze() = default;
  int width_ = 0;
  int height_ = 0;
  std::vector<MazeCell> cells_;
  std::vector<MazePosition> free_cells_;
};

struct MazeParseResult {
  std::optional<Maze> maze;  // set on success
  std::string error;         // "SOURCE:LINE: what is wrong" otherwise
};

// The reinforcement-learning environment over a Maze: trials start on a
// uniformly random free cell drawn from the environment's own generator.
class MazeEnvironment {
 public:
  static constexpr std::size_t kWords = 1;
  using Input = core::BitString<kWords>;

  struct StepResult {
    double reward = 0.0;
    bool reached_food = false;
  };

  // bits_per_sensor is 2 or 3 (checked by the caller; 2 otherwise).
  MazeEnvironment(const Maze& maze, int bits_per_sensor, std::uint64_t seed);

  std::size_t input_bits() const noexcept {
    return static_cast<std::size_t>(Maze::kDirections) * static_cast<std::size_t>(bits_per_sensor_);
  }
  static constexpr int actions() noexcept { return Maze::kDirections; }

  void start_trial() noexcept;
  void place(MazePosition p) noexcept { position_ = p; }
  MazePosition position() const noexcept { return position_; }
  Input sense() const noexcept;
  StepResult step(int action) noexcept;

 private:
  std::uint64_t code(MazeCell c) const noexcept;

  const Maze& maze_;
  int bits_per_sensor_;
  core::Random rng_;
  MazePosition position_{};
};

}  // namespace swarm::sim
