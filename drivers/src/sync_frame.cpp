#include "swarm/drivers/sync_frame.hpp"

#include <algorithm>

namespace swarm::drivers {
namespace {

void put_u32(std::uint8_t* bytes, std::uint32_t value) noexcept {
  bytes[0] = static_cast<std::uint8_t>(value & 0xffU);
  bytes[1] = static_cast<std::uint8_t>((value >> 8U) & 0xffU);
  bytes[2] = static_cast<std::uint8_t>((value >> 16U) & 0xffU);
  bytes[3] = static_cast<std::uint8_t>(value >> 24U);
}

std::uint32_t get_u32(const std::uint8_t* bytes) noexcept {
  return static_cast<std::uint32_t>(bytes[0]) | static_cast<std::uint32_t>(bytes[1]) << 8U |
         static_cast<std::uint32_t>(bytes[2]) << 16U | static_cast<std::uint32_t>(bytes[3]) << 24U;
}

}  // namespace

can_frame encode_sync(const SyncTick& sync) noexcept {
  can_frame frame{};
  frame.can_id = kSyncFrameId;
  frame.can_dlc = kSyncFrameLength;
  put_u32(&frame.data[0], sync.tick);
  put_u32(&frame.data[4], std::clamp(sync.period_us, kMinSyncPeriodUs, kMaxSyncPeriodUs));
  return frame;
}

SyncDecodeResult decode_sync(const can_frame& frame) noexcept {
  SyncDecodeResult result;
  if ((frame.can_id & ~static_cast<canid_t>(CAN_SFF_MASK)) != 0) {
    result.error = DecodeError::kNotClassicDataFrame;
    return result;
  }
  if (frame.can_id != kSyncFrameId) {
    result.error = DecodeError::kUnknownId;
    return result;
  }
  if (frame.can_dlc != kSyncFrameLength) {
    result.error = DecodeError::kWrongLength;
    return result;
  }
  const std::uint32_t period_us = get_u32(&frame.data[4]);
  if (period_us < kMinSyncPeriodUs || period_us > kMaxSyncPeriodUs) {
    result.error = DecodeError::kValueOutOfRange;
    return result;
  }
  result.sync.tick = get_u32(&frame.data[0]);
  result.sync.period_us = period_us;
  return result;
}

}  // namespace swarm::drivers
