// Fuzzes the pose frame decoder with arbitrary can_frame bytes: it must never
// crash, and every accepted frame must re-encode to itself.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "swarm/drivers/pose_frame.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  can_frame frame{};
  std::memcpy(&frame, data, size < sizeof frame ? size : sizeof frame);
  const auto decoded = swarm::drivers::decode_pose(frame);
  if (decoded) {
    const can_frame again = swarm::drivers::encode_pose(decoded.pose);
    if (again.can_id != frame.can_id || again.can_dlc != frame.can_dlc ||
        std::memcmp(again.data, frame.data, frame.can_dlc) != 0) {
      std::abort();
    }
  }
  return 0;
}
