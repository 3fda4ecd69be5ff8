// Fuzzes the maze grid parser: any text gives a maze or a "source:line:"
// error, never a crash; an accepted maze has a consistent optimum.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "swarm/sim/maze.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 4096)
    return 0;  // grids are small; keep the search fast
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const auto result = swarm::sim::Maze::parse(text, "fuzz.txt");
  if (result.maze.has_value() == !result.error.empty())
    std::abort();
  if (!result.maze) {
    if (result.error.rfind("fuzz.txt:", 0) != 0)
      std::abort();
    return 0;
  }
  const double optimum = result.maze->optimal_average_steps();
  if (optimum < 0.0 || result.maze->free_cells().empty())
    std::abort();
  return 0;
}
