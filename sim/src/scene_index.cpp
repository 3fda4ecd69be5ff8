// StaticScene (shapes by id) and SceneIndex (uniform grid, ray traversal and
// disc queries) of scene_index.hpp.
#include "swarm/sim/scene_index.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace swarm::sim {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

// Cells are widened by this share of the cell size when shapes are
// registered, so that rounding in the traversal never misses a shape that
// touches a cell boundary.
constexpr double kCellSlackShare = 1e-6;

bool is_finite(const Aabb& box) noexcept {
  return std::isfinite(box.min.x) && std::isfinite(box.min.y) && std::isfinite(box.max.x) &&
         std::isfinite(box.max.y);
}

Aabb widened(const Aabb& box, double slack) noexcept {
  const Vec2 s{slack, slack};
  return {box.min - s, box.max + s};
}

bool segment_touches_box(const Segment& segment, const Aabb& box) noexcept {
  const Vec2 e = segment.b - segment.a;
  const double len = length(e);
  if (len == 0.0)
    return overlaps(box, Aabb{segment.a, segment.a});
  return ray_box_interval(Ray{segment.a, (1.0 / len) * e, len}, box).has_value();
}

bool circle_touches_box(const Circle& circle, const Aabb& box) noexcept {
  const Vec2 nearest{std::clamp(circle.center.x, box.min.x, box.max.x),
                     std::clamp(circle.center.y, box.min.y, box.max.y)};
  return length(circle.center - nearest) <= circle.radius;
}

// Index of the grid line interval holding x, clamped to [0, count - 1].
std::size_t clamped_cell(double x, double origin, double cell_size, std::size_t count) noexcept {
  const double cell = std::floor((x - origin) / cell_size);
  if (!(cell > 0.0))
    return 0;  // also NaN
  const auto last = static_cast<double>(count - 1);
  return cell >= last ? count - 1 : static_cast<std::size_t>(cell);
}

}  // namespace

ShapeId StaticScene::add(const Segment& wall) {
  segments_.push_back(wall);
  refs_.push_back({ShapeKind::kSegment, static_cast<std::uint32_t>(segments_.size() - 1)});
  return static_cast<ShapeId>(refs_.size() - 1);
}

ShapeId StaticScene::add(const Circle& circle) {
  circles_.push_back(circle);
  refs_.push_back({ShapeKind::kCircle, static_cast<std::uint32_t>(circles_.size() - 1)});
  return static_cast<ShapeId>(refs_.size() - 1);
}

ShapeId StaticScene::add(const Polygon& polygon) {
  polygons_.push_back(polygon);
  refs_.push_back({ShapeKind::kPolygon, static_cast<std::uint32_t>(polygons_.size() - 1)});
  return static_cast<ShapeId>(refs_.size() - 1);
}

std::optional<double> StaticScene::ray_hit(ShapeId id, const Ray& ray) const noexcept {
  const ShapeRef ref = refs_[id];
  switch (ref.kind) {
    case ShapeKind::kSegment:
      return sim::ray_hit(ray, segments_[ref.slot]);
    case ShapeKind::kCircle:
      return sim::ray_hit(ray, circles_[ref.slot]);
    case ShapeKind::kPolygon:
      return sim::ray_hit(ray, polygons_[ref.slot]);
  }
  return std::nullopt;
}

std::optional<Contact> StaticScene::disc_contact(ShapeId id, const Circle& disc) const noexcept {
  const ShapeRef ref = refs_[id];
  switch (ref.kind) {
    case ShapeKind::kSegment:
      return sim::disc_contact(disc, segments_[ref.slot]);
    case ShapeKind::kCircle:
      return sim::disc_contact(disc, circles_[ref.slot]);
    case ShapeKind::kPolygon:
      return sim::disc_contact(disc, polygons_[ref.slot]);
  }
  return std::nullopt;
}

Aabb StaticScene::bounding_box(ShapeId id) const noexcept {
  const ShapeRef ref = refs_[id];
  switch (ref.kind) {
    case ShapeKind::kSegment:
      return sim::bounding_box(segments_[ref.slot]);
    case ShapeKind::kCircle:
      return sim::bounding_box(circles_[ref.slot]);
    case ShapeKind::kPolygon:
      return sim::bounding_box(polygons_[ref.slot]);
  }
  return {};
}

SceneIndexBuildResult SceneIndex::build(StaticScene scene, double cell_size) {
  SceneIndexBuildResult result;
  if (!std::isfinite(cell_size) || !(cell_size > 0.0)) {
    result.error = "cell size must be a positive finite number, got " + std::to_string(cell_size);
    return result;
  }
  const std::size_t shape_count = scene.size();
  if (shape_count > std::numeric_limits<std::uint32_t>::max()) {
    result.error = "too many shapes";
    return result;
  }
  Aabb world{{0.0, 0.0}, {0.0, 0.0}};
  for (ShapeId id = 0; id < shape_count; ++id) {
    const Aabb box = scene.bounding_box(id);
    if (!is_finite(box)) {
      result.error = "shape " + std::to_string(id) + " has a non-finite coordinate";
      return result;
    }
    if (box.min.x > box.max.x || box.min.y > box.max.y) {
      result.error = "shape " + std::to_string(id) + " has a negative radius";
      return result;
    }
    world = id == 0 ? box : merge(world, box);
  }
  const double columns = std::floor((world.max.x - world.min.x) / cell_size) + 1.0;
  const double rows = std::floor((world.max.y - world.min.y) / cell_size) + 1.0;
  if (columns * rows > static_cast<double>(kMaxSceneGridCells)) {
    result.error = "grid of " + std::to_string(columns) + " x " + std::to_string(rows) +
                   " cells exceeds " + std::to_string(kMaxSceneGridCells) +
                   "; use a larger cell size";
    return result;
  }

  SceneIndex index;
  index.grid_origin_ = world.min;
  index.cell_size_ = cell_size;
  index.columns_ = static_cast<std::size_t>(columns);
  index.rows_ = static_cast<std::size_t>(rows);
  const std::size_t cell_count = index.columns_ * index.rows_;
  // An upper bound of the entries (every cell of each bounding box) before
  // anything is allocated.
  {
    const auto cells_of = [&index](const Aabb& box) {
      const CellRange r = index.cells_covering(box);
      return static_cast<double>(r.last_column - r.first_column + 1) *
             static_cast<double>(r.last_row - r.first_row + 1);
    };
    double entries = 0.0;
    for (ShapeId id = 0; id < shape_count; ++id) {
      entries += cells_of(scene.bounding_box(id));
      if (scene.kind(id) == ShapeKind::kPolygon) {
        const Polygon& polygon = scene.polygons_[scene.refs_[id].slot];
        for (std::size_t e = 0; e < polygon.vertex_count; ++e)
          entries += cells_of(sim::bounding_box(polygon.edge(e)));
      } else {
        entries += cells_of(scene.bounding_box(id));
      }
      if (entries > static_cast<double>(kMaxSceneIndexEntries)) {
        result.error = "shapes 0 to " + std::to_string(id) + " cover more than " +
                       std::to_string(kMaxSceneIndexEntries) + " cells of " +
                       std::to_string(cell_size) + " m; use fewer or smaller shapes";
        return result;
      }
    }
  }
  const double slack = kCellSlackShare * cell_size;

  // Does this shape touch cell (column, row)? Polygons are kept in every
  // cell of their bounding box.
  const auto touches = [&](ShapeId id, std::size_t column, std::size_t row) {
    const Vec2 low = index.grid_origin_ + Vec2{static_cast<double>(column) * cell_size,
                                               static_cast<double>(row) * cell_size};
    const Aabb cell = widened(Aabb{low, low + Vec2{cell_size, cell_size}}, slack);
    switch (scene.kind(id)) {
      case ShapeKind::kSegment:
        return segment_touches_box(scene.segments_[scene.refs_[id].slot], cell);
      case ShapeKind::kCircle:
        return circle_touches_box(scene.circles_[scene.refs_[id].slot], cell);
      case ShapeKind::kPolygon:
        return true;
    }
    return true;
  };
  // Two passes over the same cells: count, then fill (compressed rows).
  const auto for_each_cell_of = [&](ShapeId id, auto&& visit) {
    const CellRange range = index.cells_covering(widened(scene.bounding_box(id), slack));
    for (std::size_t row = range.first_row; row <= range.last_row; ++row)
      for (std::size_t column = range.first_column; column <= range.last_column; ++column)
        if (touches(id, column, row))
          visit(row * index.columns_ + column);
  };
  std::vector<std::uint32_t> counts(cell_count + 1, 0);
  for (ShapeId id = 0; id < shape_count; ++id)
    for_each_cell_of(id, [&](std::size_t cell) { ++counts[cell + 1]; });
  for (std::size_t cell = 0; cell < cell_count; ++cell)
    counts[cell + 1] += counts[cell];
  index.cell_shapes_.resize(counts[cell_count]);
  std::vector<std::uint32_t> next(counts.begin(), counts.end() - 1);
  for (ShapeId id = 0; id < shape_count; ++id)
    for_each_cell_of(id, [&](std::size_t cell) { index.cell_shapes_[next[cell]++] = id; });
  index.cell_start_ = std::move(counts);

  // The ray primitives and their cells, the same way.
  for (ShapeId id = 0; id < shape_count; ++id) {
    if (scene.kind(id) == ShapeKind::kPolygon) {
      const Polygon& polygon = scene.polygons_[scene.refs_[id].slot];
      for (std::uint32_t e = 0; e < polygon.vertex_count; ++e)
        index.ray_primitives_.push_back({id, e});
    } else {
      index.ray_primitives_.push_back({id, kWholeShape});
    }
  }
  const auto for_each_cell_of_primitive = [&](const RayPrimitive& primitive, auto&& visit) {
    if (primitive.edge == kWholeShape) {
      for_each_cell_of(primitive.shape, visit);
      return;
    }
    const Segment edge = scene.polygons_[scene.refs_[primitive.shape].slot].edge(primitive.edge);
    const CellRange range = index.cells_covering(widened(sim::bounding_box(edge), slack));
    for (std::size_t row = range.first_row; row <= range.last_row; ++row) {
      for (std::size_t column = range.first_column; column <= range.last_column; ++column) {
        const Vec2 low = index.grid_origin_ + Vec2{static_cast<double>(column) * cell_size,
                                                   static_cast<double>(row) * cell_size};
        if (segment_touches_box(edge, widened(Aabb{low, low + Vec2{cell_size, cell_size}}, slack)))
          visit(row * index.columns_ + column);
      }
    }
  };
  std::vector<std::uint32_t> ray_counts(cell_count + 1, 0);
  for (const RayPrimitive& primitive : index.ray_primitives_)
    for_each_cell_of_primitive(primitive, [&](std::size_t cell) { ++ray_counts[cell + 1]; });
  for (std::size_t cell = 0; cell < cell_count; ++cell)
    ray_counts[cell + 1] += ray_counts[cell];
  index.ray_cell_primitives_.resize(ray_counts[cell_count]);
  std::vector<std::uint32_t> ray_next(ray_counts.begin(), ray_counts.end() - 1);
  for (std::uint32_t p = 0; p < index.ray_primitives_.size(); ++p) {
    for_each_cell_of_primitive(index.ray_primitives_[p], [&](std::size_t cell) {
      index.ray_cell_primitives_[ray_next[cell]++] = p;
    });
  }
  index.ray_cell_start_ = std::move(ray_counts);
  index.scene_ = std::move(scene);
  result.index = std::move(index);
  return result;
}

SceneQueryScratch SceneIndex::make_scratch() const {
  SceneQueryScratch scratch;
  scratch.stamp_of_shape_.assign(scene_.size(), 0);
  scratch.stamp_of_ray_primitive_.assign(ray_primitives_.size(), 0);
  return scratch;
}

SceneIndex::CellRange SceneIndex::cells_covering(const Aabb& box) const noexcept {
  return {clamped_cell(box.min.x, grid_origin_.x, cell_size_, columns_),
          clamped_cell(box.max.x, grid_origin_.x, cell_size_, columns_),
          clamped_cell(box.min.y, grid_origin_.y, cell_size_, rows_),
          clamped_cell(box.max.y, grid_origin_.y, cell_size_, rows_)};
}

std::span<const ShapeId> SceneIndex::shapes_in_cell(std::size_t column,
                                                    std::size_t row) const noexcept {
  const std::size_t cell = row * columns_ + column;
  return {cell_shapes_.data() + cell_start_[cell], cell_start_[cell + 1] - cell_start_[cell]};
}

std::uint32_t SceneIndex::begin_query(SceneQueryScratch& scratch) const noexcept {
  if (++scratch.current_stamp_ == 0) {
    std::fill(scratch.stamp_of_shape_.begin(), scratch.stamp_of_shape_.end(), 0U);
    std::fill(scratch.stamp_of_ray_primitive_.begin(), scratch.stamp_of_ray_primitive_.end(), 0U);
    scratch.current_stamp_ = 1;
  }
  return scratch.current_stamp_;
}

std::optional<SceneRayHit> SceneIndex::cast(const Ray& ray,
                                            SceneQueryScratch& scratch) const noexcept {
  if (scratch.stamp_of_ray_primitive_.size() < ray_primitives_.size() || scene_.size() == 0)
    return std::nullopt;
  const std::optional<RayInterval> inside = ray_box_interval(ray, grid_box());
  if (!inside)
    return std::nullopt;
  const std::uint32_t stamp = begin_query(scratch);

  // Amanatides-Woo: t_next_* is the ray parameter of the next vertical
  // (horizontal) grid line, t_step_* the parameter distance between lines.
  const Vec2 entry = ray.origin + inside->t_enter * ray.direction;
  std::size_t column = clamped_cell(entry.x, grid_origin_.x, cell_size_, columns_);
  std::size_t row = clamped_cell(entry.y, grid_origin_.y, cell_size_, rows_);
  const auto first_line = [&](double direction, double origin, double grid_origin,
                              std::size_t cell) {
    if (direction == 0.0)
      return kInfinity;
    const double line =
        grid_origin + static_cast<double>(direction > 0.0 ? cell + 1 : cell) * cell_size_;
    return (line - origin) / direction;
  };
  double t_next_x = first_line(ray.direction.x, ray.origin.x, grid_origin_.x, column);
  double t_next_y = first_line(ray.direction.y, ray.origin.y, grid_origin_.y, row);
  const double t_step_x =
      ray.direction.x == 0.0 ? kInfinity : cell_size_ / std::abs(ray.direction.x);
  const double t_step_y =
      ray.direction.y == 0.0 ? kInfinity : cell_size_ / std::abs(ray.direction.y);

  std::optional<SceneRayHit> nearest;
  for (;;) {
    const std::size_t cell = row * columns_ + column;
    for (std::uint32_t k = ray_cell_start_[cell]; k < ray_cell_start_[cell + 1]; ++k) {
      const std::uint32_t p = ray_cell_primitives_[k];
      if (scratch.stamp_of_ray_primitive_[p] == stamp)
        continue;
      scratch.stamp_of_ray_primitive_[p] = stamp;
      const RayPrimitive primitive = ray_primitives_[p];
      const ShapeId id = primitive.shape;
      const std::optional<double> t =
          primitive.edge == kWholeShape
              ? scene_.ray_hit(id, ray)
              : sim::ray_hit(ray, scene_.polygons_[scene_.refs_[id].slot].edge(primitive.edge));
      if (t &&
          (!nearest || *t < nearest->distance || (*t == nearest->distance && id < nearest->shape)))
        nearest = SceneRayHit{id, *t};
    }
    const double t_leave = std::min(t_next_x, t_next_y);
    if (t_leave >= inside->t_exit || (nearest && nearest->distance < t_leave))
      return nearest;
    if (t_next_x < t_next_y) {
      if (ray.direction.x > 0.0 ? column + 1 >= columns_ : column == 0)
        return nearest;
      column = ray.direction.x > 0.0 ? column + 1 : column - 1;
      t_next_x += t_step_x;
    } else {
      if (ray.direction.y > 0.0 ? row + 1 >= rows_ : row == 0)
        return nearest;
      row = ray.direction.y > 0.0 ? row + 1 : row - 1;
      t_next_y += t_step_y;
    }
  }
}

Aabb SceneIndex::grid_box() const noexcept {
  const Vec2 extent{static_cast<double>(columns_) * cell_size_,
                    static_cast<double>(rows_) * cell_size_};
  return {grid_origin_, grid_origin_ + extent};
}

template <typename Visit>
void SceneIndex::for_each_shape_near(const Circle& disc, SceneQueryScratch& scratch,
                                     Visit&& visit) const noexcept {
  if (scratch.stamp_of_shape_.size() < scene_.size() || scene_.size() == 0)
    return;
  const Aabb query = bounding_box(disc);
  if (!overlaps(query, grid_box()))
    return;
  const std::uint32_t stamp = begin_query(scratch);
  const CellRange range = cells_covering(query);
  for (std::size_t row = range.first_row; row <= range.last_row; ++row) {
    for (std::size_t column = range.first_column; column <= range.last_column; ++column) {
      for (const ShapeId id : shapes_in_cell(column, row)) {
        if (scratch.stamp_of_shape_[id] == stamp)
          continue;
        scratch.stamp_of_shape_[id] = stamp;
        visit(id);
      }
    }
  }
}

std::size_t SceneIndex::contacts(const Circle& disc, std::span<SceneContact> out,
                                 SceneQueryScratch& scratch) const noexcept {
  std::size_t found = 0;
  for_each_shape_near(disc, scratch, [&](ShapeId id) {
    const std::optional<Contact> contact = scene_.disc_contact(id, disc);
    if (!contact)
      return;
    if (found < out.size())
      out[found] = SceneContact{id, *contact};
    ++found;
  });
  return found;
}

std::optional<SceneContact> SceneIndex::deepest_contact(const Circle& disc,
                                                        SceneQueryScratch& scratch) const noexcept {
  std::optional<SceneContact> deepest;
  for_each_shape_near(disc, scratch, [&](ShapeId id) {
    const std::optional<Contact> contact = scene_.disc_contact(id, disc);
    if (contact && (!deepest || contact->penetration > deepest->contact.penetration ||
                    (contact->penetration == deepest->contact.penetration && id < deepest->shape)))
      deepest = SceneContact{id, *contact};
  });
  return deepest;
}

}  // namespace swarm::sim
