// Fuzzes the map loader (core/map_codec.hpp) on an 8 x 8 map: arbitrary
// bytes are either rejected with a message, leaving the map unchanged, or
// loaded and then saved back to exactly the same bytes.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <span>
#include <vector>

#include "swarm/core/guidance_map.hpp"
#include "swarm/core/map_codec.hpp"

namespace {

using Map = swarm::core::GuidanceMap<8>;

std::unique_ptr<Map> make_map() {
  auto map = std::make_unique<Map>();
  map->reset(0.0, 0.0, 1.0, 1.0, 0.2, swarm::core::GuidanceSettings{});
  return map;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const swarm::core::GuidanceSettings settings{};
  static const std::vector<std::uint8_t> fresh = swarm::core::save_map(*make_map());
  auto map = make_map();
  const std::span<const std::uint8_t> bytes(data, size);
  const auto result = swarm::core::load_map(*map, bytes, settings);
  const auto after = swarm::core::save_map(*map);
  if (!result) {
    if (result.error.empty() || after != fresh)
      std::abort();  // rejected: unchanged
    return 0;
  }
  if (std::vector<std::uint8_t>(bytes.begin(), bytes.end()) != after)
    std::abort();
  return 0;
}
