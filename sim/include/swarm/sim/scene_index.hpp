// The static obstacles of a world (walls, circles, polygons) and a uniform
// grid over them, so that a range-sensor ray costs about the cells it crosses
// (Amanatides-Woo traversal) and a disc contact query the cells it covers,
// not the number of obstacles.
//
// Life cycle: add shapes to a StaticScene, then SceneIndex::build(scene,
// cell_size) once; that is the only place that allocates. Queries are const
// and allocation-free; each takes a caller-owned SceneQueryScratch (from
// SceneIndex::make_scratch) that remembers which shapes a query has already
// tested, so one index can serve several threads, one scratch per thread.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "swarm/sim/geometry.hpp"

namespace swarm::sim {

// Shapes are numbered 0, 1, 2, ... in the order they were added.
using ShapeId = std::uint32_t;

enum class ShapeKind : std::uint8_t { kSegment, kCircle, kPolygon };

// Most grid cells a SceneIndex accepts (bounds the build's memory).
inline constexpr std::size_t kMaxSceneGridCells = std::size_t{1} << 22;
// Most (shape, cell) entries a SceneIndex accepts, counted over the cells of
// each shape's bounding box and of each polygon edge's (bounds the build's
// memory and keeps its 32-bit offsets from overflowing).
inline constexpr std::size_t kMaxSceneIndexEntries = std::size_t{1} << 24;

// A list of static shapes of mixed kinds; build-time only.
class StaticScene {
 public:
  ShapeId add(const Segment& wall);
  ShapeId add(const Circle& circle);
  ShapeId add(const Polygon& polygon);

  std::size_t size() const noexcept { return refs_.size(); }
  ShapeKind kind(ShapeId id) const noexcept { return refs_[id].kind; }
  // Ray hit and disc contact of one shape (the narrow phase), see geometry.hpp.
  std::optional<double> ray_hit(ShapeId id, const Ray& ray) const noexcept;
  std::optional<Contact> disc_contact(ShapeId id, const Circle& disc) const noexcept;
  Aabb bounding_box(ShapeId id) const noexcept;

 private:
  friend class SceneIndex;
  struct ShapeRef {
    ShapeKind kind;
    std::uint32_t slot;  // index into the vector of that kind
  };
  std::vector<Segment> segments_;
  std::vector<Circle> circles_;
  std::vector<Polygon> polygons_;
  std::vector<ShapeRef> refs_;
};

struct SceneRayHit {
  ShapeId shape = 0;
  double distance = 0.0;
};

struct SceneContact {
  ShapeId shape = 0;
  Contact contact;
};

// Per-query "already tested" marks; sized for one index by make_scratch.
// Precondition of every query: the scratch comes from make_scratch of an
// index with at least as many shapes (a smaller one makes queries find
// nothing rather than read out of bounds).
class SceneQueryScratch {
 public:
  SceneQueryScratch() = default;

 private:
  friend class SceneIndex;
  std::vector<std::uint32_t> stamp_of_shape_;
  std::vector<std::uint32_t> stamp_of_ray_primitive_;
  std::uint32_t current_stamp_ = 0;
};

struct SceneIndexBuildResult;

class SceneIndex {
 public:
  // Fails (with a message) when cell_size is not a positive finite number,
  // a shape has a non-finite coordinate or a negative radius, the grid
  // would exceed kMaxSceneGridCells cells or the entries
  // kMaxSceneIndexEntries.
  static SceneIndexBuildResult build(StaticScene scene, double cell_size);

  const StaticScene& scene() const noexcept { return scene_; }
  double cell_size() const noexcept { return cell_size_; }
  std::size_t columns() const noexcept { return columns_; }
  std::size_t rows() const noexcept { return rows_; }

  // A scratch sized for this index (allocates; do it once, outside the loop).
  SceneQueryScratch make_scratch() const;

  // The nearest shape the ray hits, with the same distance as
  // StaticScene::ray_hit; on equal distances the lower id wins.
  std::optional<SceneRayHit> cast(const Ray& ray, SceneQueryScratch& scratch) const noexcept;

  // The shape the disc penetrates deepest (lower id on ties), if any.
  std::optional<SceneContact> deepest_contact(const Circle& disc,
                                              SceneQueryScratch& scratch) const noexcept;

  // Every shape in contact with the disc, in no particular order: writes up
  // to out.size() of them and returns how many there are in total.
  std::size_t contacts(const Circle& disc, std::span<SceneContact> out,
                       SceneQueryScratch& scratch) const noexcept;

 private:
  SceneIndex() = default;

  struct CellRange {
    std::size_t first_column, last_column, first_row, last_row;
  };
  Aabb grid_box() const noexcept;
  CellRange cells_covering(const Aabb& box) const noexcept;
  // Calls visit(id) once for each shape registered in a cell the disc's
  // bounding box covers (defined and used in scene_index.cpp only).
  template <typename Visit>
  void for_each_shape_near(const Circle& disc, SceneQueryScratch& scratch,
                           Visit&& visit) const noexcept;
  std::span<const ShapeId> shapes_in_cell(std::size_t column, std::size_t row) const noexcept;
  // Next stamp; clears the marks when the counter wraps.
  std::uint32_t begin_query(SceneQueryScratch& scratch) const noexcept;

  StaticScene scene_;
  Vec2 grid_origin_;
  double cell_size_ = 1.0;
  std::size_t columns_ = 0;
  std::size_t rows_ = 0;
  // Compressed rows: cell c holds cell_shapes_[cell_start_[c], cell_start_[c+1]).
  std::vector<std::uint32_t> cell_start_;
  std::vector<ShapeId> cell_shapes_;

  // Ray casts test polygons edge by edge, each edge kept only in the cells
  // it crosses (a large concave polygon costs a ray its nearby edges, not
  // all of them); segments and circles are primitives of their own.
  static constexpr std::uint32_t kWholeShape = 0xFFFFFFFFU;
  struct RayPrimitive {
    ShapeId shape;
    std::uint32_t edge;  // polygon edge, or kWholeShape
  };
  std::vector<RayPrimitive> ray_primitives_;
  std::vector<std::uint32_t> ray_cell_start_;
  std::vector<std::uint32_t> ray_cell_primitives_;
};

// The index, or a message saying why it could not be built.
struct SceneIndexBuildResult {
  std::optional<SceneIndex> index;
  std::string error;
};

}  // namespace swarm::sim
