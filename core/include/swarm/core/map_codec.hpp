// Compact binary form of what a robot's map keeps from one episode to the
// next (guidance_map.hpp: the lasting obstacle cells and the traffic
// counts), with a format version and a CRC-32, so that a robot that
// learned an arena keeps its map beside its population (swarm_sim
// --save-populations, run --load-map). Pure byte buffers: core does no file
// I/O. A buffer that is truncated, corrupt, from another format version or
// for a map of another size is rejected with a message and the map is left
// unchanged.
//
// Layout (version 1, every integer and double little-endian, doubles IEEE 754):
//   0   8  magic "SWMAPGRD"
//   8   2  version (1)
//   10  2  side S (cells per row and column)
//   12  4  reserved, 0
//   16  8  origin x (m, world: the corner of cell 0)
//   24  8  origin y
//   32  8  cell size (m)
//   40  8  robot radius (m) the map was inflated for
//   48     S * S bytes evidence of the lasting obstacle cells (0: free)
//          S * S bytes their hit counts (decisions they were hit at)
//          S * S bytes their mover marks (1: hit by something moving)
//          S * S bytes traffic counts (passages of movers)
//   end-4  4 CRC-32 of every byte before it
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "swarm/core/crc32.hpp"
#include "swarm/core/guidance_map.hpp"
#include "swarm/core/population_codec.hpp"

namespace swarm::core {

inline constexpr std::uint16_t kMapFormatVersion = 1;
inline constexpr std::size_t kMapHeaderBytes = 48;
inline constexpr char kMapMagic[8] = {'S', 'W', 'M', 'A', 'P', 'G', 'R', 'D'};

// Bytes of a saved map of this side.
constexpr std::size_t map_file_bytes(std::size_t side) {
  return kMapHeaderBytes + 4 * side * side + 4;
}

// Serializes a kept map (a map never laid out is written with cell size 0,
// which load_map refuses, so such a file is not read as an empty map).
template <std::size_t Side>
std::vector<std::uint8_t> save_map(const KeptMap<Side>& kept) {
  std::vector<std::uint8_t> bytes;
  bytes.reserve(map_file_bytes(Side));
  detail::ByteWriter out(bytes);
  out.raw(kMapMagic, sizeof kMapMagic);
  out.u16(kMapFormatVersion);
  out.u16(static_cast<std::uint16_t>(Side));
  out.u32(0);
  out.f64(kept.laid ? kept.origin_x : 0.0);
  out.f64(kept.laid ? kept.origin_y : 0.0);
  out.f64(kept.laid ? kept.cell_size : 0.0);
  out.f64(kept.laid ? kept.robot_radius : 0.0);
  for (const auto* cells : {&kept.evidence, &kept.hit_count, &kept.mover, &kept.traffic})
    bytes.insert(bytes.end(), cells->begin(), cells->end());
  out.u32(crc32(bytes));
  return bytes;
}

// What a new episode would keep of `map`, serialized.
template <std::size_t Side>
std::vector<std::uint8_t> save_map(const GuidanceMap<Side>& map) {
  auto kept = std::make_unique<KeptMap<Side>>();
  map.keep_into(*kept);
  return save_map(*kept);
}

struct MapLoadResult {
  std::string error;  // empty on success
  std::size_t obstacle_cells = 0;
  std::size_t traffic_cells = 0;  // cells with at least one passage
  explicit operator bool() const noexcept { return error.empty(); }
};

// Reads a saved map into `kept` after validating the whole buffer (an
// obstacle cell must have been hit at settings.lasting_hits decisions or
// more, as a saved map's are); on any error `kept` is unchanged.
template <std::size_t Side>
MapLoadResult read_map(KeptMap<Side>& kept, std::span<const std::uint8_t> bytes,
                       const GuidanceSettings& settings) {
  constexpr std::size_t cells = KeptMap<Side>::kCells;
  MapLoadResult result;
  auto fail = [&](std::string message) {
    result.error = std::move(message);
    return result;
  };
  detail::ByteReader in(bytes);
  if (std::string why = detail::check_file_opening(bytes, kMapHeaderBytes + 4, kMapMagic,
                                                   kMapFormatVersion, "map", in);
      !why.empty())
    return fail(std::move(why));
  const std::uint16_t side = in.u16();
  if (side != Side) {
    return fail("map size differs: the file has " + std::to_string(side) + " x " +
                std::to_string(side) + " cells, this robot's map " + std::to_string(Side) + " x " +
                std::to_string(Side));
  }
  if (bytes.size() != map_file_bytes(Side)) {
    return fail((bytes.size() < map_file_bytes(Side) ? "truncated: " : "trailing bytes: ") +
                std::to_string(bytes.size()) + " bytes, a " + std::to_string(Side) + " x " +
                std::to_string(Side) + " map needs " + std::to_string(map_file_bytes(Side)));
  }
  if (!crc32_trailer_matches(bytes))
    return fail("checksum mismatch (corrupt file)");
  if (in.u32() != 0)
    return fail("reserved header bytes are not 0");
  const double origin_x = in.f64();
  const double origin_y = in.f64();
  const double cell = in.f64();
  const double radius = in.f64();
  // Bounds that keep every cell centre a finite, distinct number.
  constexpr double kFarthest = 1e7;  // m
  if (!std::isfinite(origin_x) || !std::isfinite(origin_y) || !(std::fabs(origin_x) < kFarthest) ||
      !(std::fabs(origin_y) < kFarthest))
    return fail("origin is not a finite number within 1e7 m");
  if (!std::isfinite(cell) || !(cell >= 1e-3) || !(cell <= 1e3))
    return fail("cell size must be between 0.001 and 1000 m");
  if (!std::isfinite(radius) || !(radius > 0.0) || !(radius <= 1e3))
    return fail("robot radius must be a number in (0, 1000] m");
  if (settings.lasting_hits < 1)
    return fail("guidance.lasting_hits is 0: such a map keeps no obstacle cells");
  const std::span<const std::uint8_t> body = bytes.subspan(kMapHeaderBytes, 4 * cells);
  const auto evidence = body.first<cells>();
  const auto hit_count = body.subspan<cells, cells>();
  const auto mover = body.subspan<2 * cells, cells>();
  const auto traffic = body.last<cells>();
  for (std::size_t c = 0; c < cells; ++c) {
    if (evidence[c] > 0 && hit_count[c] < settings.lasting_hits) {
      return fail("cell " + std::to_string(c) + ": an obstacle cell hit at " +
                  std::to_string(hit_count[c]) + " decisions (a map keeps only cells hit at " +
                  std::to_string(settings.lasting_hits) + " or more)");
    }
    if (evidence[c] == 0 && hit_count[c] != 0)
      return fail("cell " + std::to_string(c) + ": a free cell with a hit count");
    if (mover[c] > 1 || (evidence[c] == 0 && mover[c] != 0))
      return fail("cell " + std::to_string(c) + ": a mover mark that is not 0 or 1 on an obstacle");
    result.obstacle_cells += evidence[c] > 0 ? 1U : 0U;
    result.traffic_cells += traffic[c] > 0 ? 1U : 0U;
  }
  kept.laid = true;
  kept.origin_x = origin_x;
  kept.origin_y = origin_y;
  kept.cell_size = cell;
  kept.robot_radius = radius;
  std::copy(evidence.begin(), evidence.end(), kept.evidence.begin());
  std::copy(hit_count.begin(), hit_count.end(), kept.hit_count.begin());
  std::copy(mover.begin(), mover.end(), kept.mover.begin());
  std::copy(traffic.begin(), traffic.end(), kept.traffic.begin());
  return result;
}

// Validates the whole buffer first (read_map); only then replaces `map`
// with it (GuidanceMap::restore). The next start_episode keeps it when the
// robot has the file's radius and its start and goal lie on it
// (GuidanceMap::start_episode). On any error `map` is unchanged.
template <std::size_t Side>
MapLoadResult load_map(GuidanceMap<Side>& map, std::span<const std::uint8_t> bytes,
                       const GuidanceSettings& settings) {
  auto kept = std::make_unique<KeptMap<Side>>();
  MapLoadResult result = read_map(*kept, bytes, settings);
  if (result)
    map.restore(*kept, settings);
  return result;
}

}  // namespace swarm::core
