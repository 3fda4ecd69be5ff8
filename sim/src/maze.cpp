#include "swarm/sim/maze.hpp"

#include <deque>
#include <numeric>
#include <sstream>

#include "whole_file.hpp"

namespace swarm::sim {
namespace {

constexpr int kDx[Maze::kDirections] = {0, 1, 1, 1, 0, -1, -1, -1};
constexpr int kDy[Maze::kDirections] = {-1, -1, 0, 1, 1, 1, 0, -1};

std::optional<MazeCell> cell_from_char(char c) {
  switch (c) {
    case '*':
    case '.':
      return MazeCell::kFree;
    case 'O':
      return MazeCell::kObstacleO;
    case 'Q':
      return MazeCell::kObstacleQ;
    case 'T':
      return MazeCell::kObstacleT;
    case 'F':
      return MazeCell::kFoodF;
    case 'G':
      return MazeCell::kFoodG;
    default:
      return std::nullopt;
  }
}

std::string where(std::string_view source, std::size_t line) {
  return std::string(source) + ":" + std::to_string(line) + ": ";
}

}  // namespace

MazeParseResult Maze::parse(std::string_view text, std::string_view source) {
  MazeParseResult result;
  std::vector<std::string_view> rows;
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos)
      end = text.size();
    std::string_view row = text.substr(start, end - start);
    if (!row.empty() && row.back() == '\r')
      row.remove_suffix(1);
    rows.push_back(row);
    start = end + 1;
  }
  while (!rows.empty() && rows.back().empty())
    rows.pop_back();  // trailing blank lines
  if (rows.empty()) {
    result.error = std::string(source) + ":1: empty grid";
    return result;
  }
  Maze maze;
  maze.width_ = static_cast<int>(rows.front().size());
  maze.height_ = static_cast<int>(rows.size());
  bool has_food = false;
  for (std::size_t line = 0; line < rows.size(); ++line) {
    const std::string_view row = rows[line];
    if (row.empty()) {
      result.error = where(source, line + 1) + "empty row inside the grid";
      return result;
    }
    if (row.size() != rows.front().size()) {
      result.error = where(source, line + 1) + "row has " + std::to_string(row.size()) +
                     " cells, the first row " + std::to_string(rows.front().size()) +
                     " (grid not rectangular)";
      return result;
    }
    for (std::size_t column = 0; column < row.size(); ++column) {
      const auto cell = cell_from_char(row[column]);
      if (!cell) {
        result.error = where(source, line + 1) + "unknown character '" +
                       std::string(1, row[column]) + "' in column " + std::to_string(column + 1) +
                       " (expected O Q T obstacle, F G food, * . free)";
        return result;
      }
      maze.cells_.push_back(*cell);
      has_food = has_food || is_food(*cell);
      if (*cell == MazeCell::kFree) {
        maze.free_cells_.push_back({static_cast<int>(column), static_cast<int>(line)});
      }
    }
  }
  if (!has_food) {
    result.error = std::string(source) + ":1: grid has no food cell (F or G)";
    return result;
  }
  if (maze.free_cells_.empty()) {
    result.error = std::string(source) + ":1: grid has no free cell (* or .)";
    return result;
  }
  result.maze = std::move(maze);
  return result;
}

MazeParseResult Maze::load(const std::string& path) {
  const std::optional<std::string> text = read_whole_file(path);
  if (!text) {
    MazeParseResult result;
    result.error = path + ": cannot open file";
    return result;
  }
  return parse(*text, path);
}

MazePosition Maze::neighbour(MazePosition p, int direction) const noexcept {
  return {(p.x + kDx[direction] + width_) % width_, (p.y + kDy[direction] + height_) % height_};
}

std::vector<int> Maze::steps_to_food() const {
  // Breadth-first search backwards from every food cell: a move from cell c
  // to a food cell f in one step exists when f is a neighbour of c. Moves
  // are symmetric on the torus (direction k and k + 4 are inverse).
  std::vector<int> distance(cells_.size(), -1);
  std::deque<MazePosition> frontier;
  for (int y = 0; y < height_; ++y) {
    for (int x = 0; x < width_; ++x) {
      if (is_food(at({x, y}))) {
        distance[index({x, y})] = 0;
        frontier.push_back({x, y});
      }
    }
  }
  while (!frontier.empty()) {
    const MazePosition p = frontier.front();
    frontier.pop_front();
    const int d = distance[index(p)];
    for (int k = 0; k < kDirections; ++k) {
      const MazePosition q = neighbour(p, k);
      const std::size_t cell = index(q);
      if (at(q) != MazeCell::kFree || distance[cell] >= 0)
        continue;
      distance[cell] = d + 1;
      frontier.push_back(q);
    }
  }
  std::vector<int> steps;
  steps.reserve(free_cells_.size());
  for (const MazePosition p : free_cells_) {
    steps.push_back(distance[index(p)]);
  }
  return steps;
}

double Maze::optimal_average_steps() const {
  const std::vector<int> steps = steps_to_food();
  double sum = 0.0;
  int reachable = 0;
  for (int s : steps) {
    if (s < 0)
      continue;
    sum += s;
    ++reachable;
  }
  return reachable == 0 ? 0.0 : sum / reachable;
}

MazeEnvironment::MazeEnvironment(const Maze& maze, int bits_per_sensor, std::uint64_t seed)
    : maze_(maze), bits_per_sensor_(bits_per_sensor == 3 ? 3 : 2), rng_(seed) {
  start_trial();
}

void MazeEnvironment::start_trial() noexcept {
  const auto& free = maze_.free_cells();
  position_ = free[rng_.index(free.size())];
}

std::uint64_t MazeEnvironment::code(MazeCell c) const noexcept {
  if (bits_per_sensor_ == 2) {
    if (is_obstacle(c))
      return 0b01;
    if (is_food(c))
      return 0b11;
    return 0b00;
  }
  switch (c) {
    case MazeCell::kFree:
      return 0b000;
    case MazeCell::kObstacleO:
    case MazeCell::kObstacleT:
      return 0b010;
    case MazeCell::kObstacleQ:
      return 0b011;
    case MazeCell::kFoodF:
      return 0b110;
    case MazeCell::kFoodG:
      return 0b111;
  }
  return 0;
}

MazeEnvironment::Input MazeEnvironment::sense() const noexcept {
  Input input;
  const auto b = static_cast<unsigned>(bits_per_sensor_);
  for (int k = 0; k < Maze::kDirections; ++k) {
    const std::uint64_t c = code(maze_.at(maze_.neighbour(position_, k)));
    // Most significant code bit first: code bit j (from the top) at k*b + j.
    for (unsigned j = 0; j < b; ++j) {
      const bool on = ((c >> (b - 1 - j)) & 1U) != 0;
      input.set_bit(static_cast<std::size_t>(k) * b + j, on);
    }
  }
  return input;
}

MazeEnvironment::StepResult MazeEnvironment::step(int action) noexcept {
  StepResult result;
  const MazePosition target = maze_.neighbour(position_, action);
  const MazeCell cell = maze_.at(target);
  if (is_obstacle(cell))
    return result;  // bumps, stays in place
  position_ = target;
  if (is_food(cell)) {
    result.reward = Maze::kFoodReward;
    result.reached_food = true;
  }
  return result;
}

}  // namespace swarm::sim
