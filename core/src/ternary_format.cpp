#include "swarm/core/ternary_format.hpp"

namespace swarm::core {

std::string format_ternary(std::span<const std::uint64_t> value,
                           std::span<const std::uint64_t> care, std::size_t length) {
  std::string text(length, '#');
  for (std::size_t i = 0; i < length; ++i) {
    const std::size_t word = i / 64;
    if (word >= care.size() || word >= value.size())
      break;
    const std::uint64_t mask = std::uint64_t{1} << (i % 64);
    if ((care[word] & mask) != 0)
      text[i] = (value[word] & mask) != 0 ? '1' : '0';
  }
  return text;
}

}  // namespace swarm::core
