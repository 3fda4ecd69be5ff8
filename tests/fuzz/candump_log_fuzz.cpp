// Fuzzes the candump line and frame-token parsers with arbitrary bytes: they
// must never crash, a rejected line must leave nothing half-parsed, and every
// accepted line must format and parse back to the same frame, timestamp and
// interface.
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string_view>

#include "swarm/drivers/candump_log.hpp"

namespace {

using swarm::drivers::CandumpParseResult;
using swarm::drivers::kCandumpLineCapacity;

bool same_frame(const can_frame& a, const can_frame& b) {
  if (a.can_id != b.can_id || a.can_dlc != b.can_dlc || a.len8_dlc != b.len8_dlc)
    return false;
  if ((a.can_id & CAN_RTR_FLAG) != 0)
    return true;
  return std::memcmp(a.data, b.data, a.can_dlc) == 0;
}

bool all_zero(const can_frame& frame) {
  const can_frame zero{};
  return std::memcmp(&frame, &zero, sizeof frame) == 0;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view input(reinterpret_cast<const char*>(data), size);

  const auto token = swarm::drivers::parse_can_frame_token(input);
  if (!token && (!all_zero(token.frame) || token.column == 0 || token.column > size + 1)) {
    std::abort();
  }

  const CandumpParseResult parsed = swarm::drivers::parse_candump_line(input);
  if (!parsed) {
    if (!all_zero(parsed.frame) || parsed.timestamp_ns != 0 || !parsed.interface.empty() ||
        parsed.column == 0 || parsed.column > size + 1 || parsed.message[0] == '\0') {
      std::abort();
    }
    return 0;
  }
  std::array<char, kCandumpLineCapacity> line{};
  const std::size_t length = swarm::drivers::format_candump_line(parsed.frame, parsed.timestamp_ns,
                                                                 parsed.interface, line);
  if (length == 0)
    std::abort();  // whatever parses must be writable
  const CandumpParseResult again = swarm::drivers::parse_candump_line({line.data(), length});
  if (!again || !same_frame(again.frame, parsed.frame) ||
      again.timestamp_ns != parsed.timestamp_ns || again.interface != parsed.interface) {
    std::abort();
  }
  return 0;
}
