// Which 11-bit id a CAN frame carries: the test a receiver of the project's
// frames (the firmware's control loop, the HIL plant) makes before it hands
// the frame to that id's codec. Pure functions over Linux `struct can_frame`.
#pragma once

#include <linux/can.h>

namespace swarm::drivers {

// True if the frame has the 11-bit id `id`: CAN_EFF_FLAG clear and the low
// 11 bits equal to `id`. Remote and error frames with those bits count too:
// the id's decoder rejects them (kNotClassicDataFrame) and says why.
constexpr bool has_standard_id(const can_frame& frame, canid_t id) noexcept {
  return (frame.can_id & CAN_EFF_FLAG) == 0 && (frame.can_id & CAN_SFF_MASK) == id;
}

// True if the frame is a data frame (neither remote nor error) with the
// 11-bit id `id`.
constexpr bool is_standard_data_frame(const can_frame& frame, canid_t id) noexcept {
  return (frame.can_id & (CAN_RTR_FLAG | CAN_ERR_FLAG)) == 0 && has_standard_id(frame, id);
}

}  // namespace swarm::drivers
