// Fuzzes the pose and episode goal frame decoders with arbitrary can_frame
// bytes: they must never crash, and every accepted frame must re-encode to
// itself.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "swarm/drivers/pose_frame.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  can_frame frame{};
  std::memcpy(&frame, data, size < sizeof frame ? size : sizeof frame);
  const auto same = [&frame](const can_frame& again) {
    return again.can_id == frame.can_id && again.can_dlc == frame.can_dlc &&
           std::memcmp(again.data, frame.data, frame.can_dlc) == 0;
  };
  if (const auto decoded = swarm::drivers::decode_pose(frame); decoded) {
    if (!same(swarm::drivers::encode_pose(decoded.pose)))
      std::abort();
  }
  // The goal frame's id is one bit away from the pose frame's: the corpus
  // reaches it by mutation.
  if (const auto decoded = swarm::drivers::decode_goal(frame); decoded) {
    if (!same(swarm::drivers::encode_goal(decoded.goal)))
      std::abort();
  }
  return 0;
}
