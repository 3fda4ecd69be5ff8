#include "swarm/sim/path_planner.hpp"

#include <cmath>
#include <functional>
#include <limits>
#include <numeric>
#include <queue>
#include <utility>

namespace swarm::sim {
namespace {

struct Move {
  int dx;
  int dy;
  double length;  // in cells
};

// Every (dx, dy) with |dx|, |dy| <= 3 and gcd(|dx|, |dy|) = 1: 32 directions.
std::vector<Move> moves() {
  std::vector<Move> out;
  for (int dx = -3; dx <= 3; ++dx) {
    for (int dy = -3; dy <= 3; ++dy) {
      if ((dx == 0 && dy == 0) || std::gcd(dx, dy) != 1)
        continue;
      out.push_back({dx, dy, std::hypot(static_cast<double>(dx), static_cast<double>(dy))});
    }
  }
  return out;
}

}  // namespace

Vec2 ShortestPathField::centre(std::size_t column, std::size_t row) const noexcept {
  return {(static_cast<double>(column) + 0.5) * request_.resolution,
          (static_cast<double>(row) + 0.5) * request_.resolution};
}

PathFieldBuildResult ShortestPathField::build(const StaticScene& scene,
                                              const PathFieldRequest& request) {
  PathFieldBuildResult result;
  const auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!positive(request.arena_width) || !positive(request.arena_height) ||
      !positive(request.resolution) || !positive(request.robot_radius) ||
      !(std::isfinite(request.goal_radius) && request.goal_radius >= 0.0) ||
      !std::isfinite(request.goal.x) || !std::isfinite(request.goal.y)) {
    result.error = "path planner: arena, resolution and robot radius must be positive and finite";
    return result;
  }
  const double columns_real = std::ceil(request.arena_width / request.resolution);
  const double rows_real = std::ceil(request.arena_height / request.resolution);
  if (columns_real * rows_real > static_cast<double>(kMaxCells)) {
    result.error = "path planner: more than " + std::to_string(kMaxCells) +
                   " grid cells (raise the resolution)";
    return result;
  }
  auto built = SceneIndex::build(scene, 0.5);
  if (!built.index) {
    result.error = "path planner: " + built.error;
    return result;
  }
  const SceneIndex& index = *built.index;
  SceneQueryScratch scratch = index.make_scratch();

  ShortestPathField field;
  field.request_ = request;
  field.columns_ = static_cast<std::size_t>(columns_real);
  field.rows_ = static_cast<std::size_t>(rows_real);
  const std::size_t cells = field.columns_ * field.rows_;
  field.free_.assign(cells, 0);
  field.distance_.assign(cells, std::numeric_limits<double>::infinity());
  const double r = request.robot_radius;
  for (std::size_t row = 0; row < field.rows_; ++row) {
    for (std::size_t column = 0; column < field.columns_; ++column) {
      const Vec2 c = field.centre(column, row);
      const bool inside =
          c.x >= r && c.y >= r && c.x <= request.arena_width - r && c.y <= request.arena_height - r;
      const bool clear = inside && !index.deepest_contact(Circle{c, r}, scratch).has_value();
      field.free_[row * field.columns_ + column] = clear ? 1 : 0;
    }
  }

  // Dijkstra from the goal area.
  using Entry = std::pair<double, std::size_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open;
  for (std::size_t i = 0; i < cells; ++i) {
    if (field.free_[i] == 0)
      continue;
    const Vec2 c = field.centre(i % field.columns_, i / field.columns_);
    if (std::hypot(c.x - request.goal.x, c.y - request.goal.y) <= request.goal_radius) {
      field.distance_[i] = 0.0;
      open.push({0.0, i});
    }
  }
  if (open.empty()) {
    result.error = "path planner: no free cell within goal_radius of the goal";
    return result;
  }
  const std::vector<Move> directions = moves();
  const auto columns = static_cast<long>(field.columns_);
  const auto rows = static_cast<long>(field.rows_);
  // A move is allowed when every cell its segment passes through is free
  // (sampled at a quarter cell).
  const auto clear_move = [&](long x0, long y0, const Move& m) {
    const int samples = static_cast<int>(std::ceil(m.length * 4.0));
    for (int k = 1; k <= samples; ++k) {
      const double t = static_cast<double>(k) / static_cast<double>(samples);
      const auto x = static_cast<long>(std::floor(static_cast<double>(x0) + 0.5 + t * m.dx));
      const auto y = static_cast<long>(std::floor(static_cast<double>(y0) + 0.5 + t * m.dy));
      if (x < 0 || y < 0 || x >= columns || y >= rows)
        return false;
      if (field.free_[static_cast<std::size_t>(y * columns + x)] == 0)
        return false;
    }
    return true;
  };
  while (!open.empty()) {
    const auto [d, i] = open.top();
    open.pop();
    if (d > field.distance_[i])
      continue;
    const auto x = static_cast<long>(i % field.columns_);
    const auto y = static_cast<long>(i / field.columns_);
    for (const Move& m : directions) {
      const long nx = x + m.dx;
      const long ny = y + m.dy;
      if (nx < 0 || ny < 0 || nx >= columns || ny >= rows)
        continue;
      const auto n = static_cast<std::size_t>(ny * columns + nx);
      const double candidate = d + m.length * request.resolution;
      if (field.free_[n] == 0 || candidate >= field.distance_[n] || !clear_move(x, y, m))
        continue;
      field.distance_[n] = candidate;
      open.push({candidate, n});
    }
  }
  result.field = std::move(field);
  return result;
}

std::optional<double> ShortestPathField::length_from(Vec2 start) const noexcept {
  if (!std::isfinite(start.x) || !std::isfinite(start.y))
    return std::nullopt;
  const double res = request_.resolution;
  const auto cx = static_cast<long>(std::floor(start.x / res));
  const auto cy = static_cast<long>(std::floor(start.y / res));
  // The cell of the start, or the nearest reachable cell within two cells
  // (discretisation can mark a start that touches nothing as blocked).
  double best = std::numeric_limits<double>::infinity();
  for (long dy = -2; dy <= 2; ++dy) {
    for (long dx = -2; dx <= 2; ++dx) {
      const long x = cx + dx;
      const long y = cy + dy;
      if (x < 0 || y < 0 || x >= static_cast<long>(columns_) || y >= static_cast<long>(rows_))
        continue;
      const auto i = static_cast<std::size_t>(y) * columns_ + static_cast<std::size_t>(x);
      if (free_[i] == 0 || !std::isfinite(distance_[i]))
        continue;
      const Vec2 c = centre(static_cast<std::size_t>(x), static_cast<std::size_t>(y));
      const double total = distance_[i] + std::hypot(c.x - start.x, c.y - start.y);
      // Prefer the start's own cell; a neighbour only when that one is out.
      if (dx == 0 && dy == 0)
        return total;
      best = std::min(best, total);
    }
  }
  if (!std::isfinite(best))
    return std::nullopt;
  return best;
}

}  // namespace swarm::sim
