// The shortest collision-free path of a robot to its goal among the static
// obstacles, for path-quality figures (the robot's path length over the
// shortest one): a grid planner.
//
// The free space is a grid (default 5 cm): a cell is free when a disc of the
// robot's radius at its centre touches no static obstacle and stays inside
// the arena. From the goal (the free cells within goal_radius of it, where an
// episode ends for the robot) a Dijkstra search over 32 move directions
// (every (dx, dy) with |dx|, |dy| <= 3 and gcd 1, each move checked cell by
// cell along its segment) gives every free cell its path length to the goal.
// With 32 directions a straight path in any direction is overestimated by at
// most 1.4% (half the widest angle between two directions, 18.4 / 2
// degrees); obstacles are resolved to the cell size. Moving obstacles and
// other robots are not part of it.
//
// Building allocates (once per goal); lookups are const and allocation-free.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "swarm/sim/geometry.hpp"
#include "swarm/sim/scene_index.hpp"

namespace swarm::sim {

struct PathFieldRequest {
  double arena_width = 10.0;
  double arena_height = 10.0;
  double robot_radius = 0.2;
  Vec2 goal;
  double goal_radius = 0.3;
  double resolution = 0.05;  // m per grid cell
};

struct PathFieldBuildResult;

class ShortestPathField {
 public:
  // Most grid cells a field accepts (bounds the build's memory).
  static constexpr std::size_t kMaxCells = std::size_t{1} << 24;

  // Fails (with a message) on a bad request (non-positive sizes, too many
  // cells) or when no free cell lies within goal_radius of the goal.
  static PathFieldBuildResult build(const StaticScene& scene, const PathFieldRequest& request);

  // Length of the shortest collision-free path from `start` to the goal
  // area; nullopt when the start (or the free cell nearest to it, within
  // two cells) cannot reach it.
  std::optional<double> length_from(Vec2 start) const noexcept;

  bool free(std::size_t column, std::size_t row) const noexcept {
    return free_[row * columns_ + column] != 0;
  }
  std::size_t columns() const noexcept { return columns_; }
  std::size_t rows() const noexcept { return rows_; }
  const PathFieldRequest& request() const noexcept { return request_; }

 private:
  ShortestPathField() = default;
  Vec2 centre(std::size_t column, std::size_t row) const noexcept;

  PathFieldRequest request_;
  std::size_t columns_ = 0;
  std::size_t rows_ = 0;
  std::vector<std::uint8_t> free_;
  std::vector<double> distance_;  // to the goal area; +inf unreachable
};

struct PathFieldBuildResult {
  std::optional<ShortestPathField> field;  // nullopt on failure
  std::string error;
};

}  // namespace swarm::sim
