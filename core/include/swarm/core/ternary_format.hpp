// Text form of conditions for logs, tests and tools: "01#1" strings.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

namespace swarm::core {

// Writes the first `length` positions of a condition given as care/value
// words ('#' where care is 0). Words beyond the spans are treated as '#'.
std::string format_ternary(std::span<const std::uint64_t> value,
                           std::span<const std::uint64_t> care, std::size_t length);

}  // namespace swarm::core
