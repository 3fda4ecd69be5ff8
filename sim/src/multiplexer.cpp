#include "swarm/sim/multiplexer.hpp"

namespace swarm::sim {

std::optional<Multiplexer> Multiplexer::with_bits(std::size_t bits, std::uint64_t seed) {
  for (std::size_t k = 1; k <= 6; ++k) {
    if (k + (std::size_t{1} << k) == bits)
      return Multiplexer(k, seed);
  }
  return std::nullopt;
}

const Multiplexer::Input& Multiplexer::next_problem() noexcept {
  const auto mask = core::low_bits_mask<kWords>(bits());
  for (std::size_t w = 0; w < kWords; ++w)
    current_.words[w] = rng_() & mask[w];
  return current_;
}

int Multiplexer::correct_action(const Input& input) const noexcept {
  std::size_t address = 0;
  for (std::size_t i = 0; i < address_bits_; ++i) {
    address = (address << 1U) | (input.bit(i) ? 1U : 0U);
  }
  return input.bit(address_bits_ + address) ? 1 : 0;
}

}  // namespace swarm::sim
