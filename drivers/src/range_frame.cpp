#include "swarm/drivers/range_frame.hpp"

#include <algorithm>

namespace swarm::drivers {

can_frame encode_range(const RangeReading& reading) noexcept {
  can_frame frame{};
  const auto sensor = std::min<std::uint8_t>(reading.sensor, kMaxRangeSensors - 1);
  const auto distance = std::min(reading.distance_mm, kMaxRangeMm);
  frame.can_id = kRangeFrameBaseId + sensor;
  frame.can_dlc = kRangeFrameLength;
  frame.data[0] = static_cast<std::uint8_t>(distance & 0xffU);
  frame.data[1] = static_cast<std::uint8_t>(distance >> 8U);
  frame.data[2] = static_cast<std::uint8_t>(reading.status);
  frame.data[3] = reading.sequence;
  return frame;
}

RangeDecodeResult decode_range(const can_frame& frame) noexcept {
  RangeDecodeResult result;
  // Flags, or id bits beyond the 11-bit standard id, are not ours.
  if ((frame.can_id & ~static_cast<canid_t>(CAN_SFF_MASK)) != 0) {
    result.error = DecodeError::kNotClassicDataFrame;
    return result;
  }
  const canid_t id = frame.can_id;
  if (id < kRangeFrameBaseId || id >= kRangeFrameBaseId + kMaxRangeSensors) {
    result.error = DecodeError::kUnknownId;
    return result;
  }
  if (frame.can_dlc != kRangeFrameLength) {
    result.error = DecodeError::kWrongLength;
    return result;
  }
  const auto distance =
      static_cast<std::uint16_t>(frame.data[0] | static_cast<unsigned>(frame.data[1]) << 8U);
  if (distance > kMaxRangeMm) {
    result.error = DecodeError::kValueOutOfRange;
    return result;
  }
  if (frame.data[2] > static_cast<std::uint8_t>(RangeStatus::kSensorFault)) {
    result.error = DecodeError::kUnknownStatus;
    return result;
  }
  result.reading.sensor = static_cast<std::uint8_t>(id - kRangeFrameBaseId);
  result.reading.distance_mm = distance;
  result.reading.status = static_cast<RangeStatus>(frame.data[2]);
  result.reading.sequence = frame.data[3];
  return result;
}

}  // namespace swarm::drivers
