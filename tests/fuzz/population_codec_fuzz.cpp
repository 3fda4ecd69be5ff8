// Fuzzes the population loader: arbitrary bytes are either rejected with a
// message, leaving the learner unchanged, or loaded and then saved back to
// exactly the same bytes.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <span>
#include <vector>

#include "swarm/core/population_codec.hpp"
#include "swarm/core/xcs.hpp"

namespace {

using Learner = swarm::core::TernaryXcs<1, 512>;

std::unique_ptr<Learner> make_learner() {
  swarm::core::XcsParameters p;
  p.population_size = 400;
  p.condition_length = 6;
  p.number_of_actions = 2;
  return std::make_unique<Learner>(p);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static auto learner = make_learner();
  static const std::vector<std::uint8_t> empty = swarm::core::save_population(*make_learner());
  learner->clear_population(0);
  const std::span<const std::uint8_t> bytes(data, size);
  const auto result = swarm::core::load_population(*learner, bytes);
  const auto after = swarm::core::save_population(*learner);
  if (!result) {
    if (result.error.empty() || after != empty)
      std::abort();  // rejected: unchanged
    return 0;
  }
  if (std::vector<std::uint8_t>(bytes.begin(), bytes.end()) != after)
    std::abort();
  return 0;
}
