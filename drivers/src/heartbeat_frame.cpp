#include "swarm/drivers/heartbeat_frame.hpp"

#include <algorithm>

namespace swarm::drivers {

can_frame encode_heartbeat(const Heartbeat& heartbeat) noexcept {
  can_frame frame{};
  const auto node = std::clamp(heartbeat.node, kMinNodeId, kMaxNodeId);
  const auto state = heartbeat.state > NodeState::kSafeStop ? NodeState::kFault : heartbeat.state;
  frame.can_id = kHeartbeatBaseId + node;
  frame.can_dlc = kHeartbeatFrameLength;
  frame.data[0] = static_cast<std::uint8_t>(state);
  frame.data[1] = heartbeat.sequence;
  frame.data[2] = static_cast<std::uint8_t>(heartbeat.fault_flags & 0xffU);
  frame.data[3] = static_cast<std::uint8_t>(heartbeat.fault_flags >> 8U);
  return frame;
}

HeartbeatDecodeResult decode_heartbeat(const can_frame& frame) noexcept {
  HeartbeatDecodeResult result;
  if ((frame.can_id & ~static_cast<canid_t>(CAN_SFF_MASK)) != 0) {
    result.error = DecodeError::kNotClassicDataFrame;
    return result;
  }
  const canid_t id = frame.can_id;
  if (id < kHeartbeatBaseId + kMinNodeId || id > kHeartbeatBaseId + kMaxNodeId) {
    result.error = DecodeError::kUnknownId;
    return result;
  }
  if (frame.can_dlc != kHeartbeatFrameLength) {
    result.error = DecodeError::kWrongLength;
    return result;
  }
  if (frame.data[0] > static_cast<std::uint8_t>(NodeState::kSafeStop)) {
    result.error = DecodeError::kUnknownStatus;
    return result;
  }
  result.heartbeat.node = static_cast<std::uint8_t>(id - kHeartbeatBaseId);
  result.heartbeat.state = static_cast<NodeState>(frame.data[0]);
  result.heartbeat.sequence = frame.data[1];
  result.heartbeat.fault_flags =
      static_cast<std::uint16_t>(frame.data[2] | static_cast<unsigned>(frame.data[3]) << 8U);
  return result;
}

}  // namespace swarm::drivers
