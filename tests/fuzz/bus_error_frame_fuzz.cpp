// Fuzzes the error-frame decoder with arbitrary can_frame bytes: it must
// never crash, and the state it reports must agree with the frame's classes.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "swarm/drivers/bus_error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  can_frame frame{};
  std::memcpy(&frame, data, size < sizeof frame ? size : sizeof frame);
  frame.can_id |= CAN_ERR_FLAG;
  const auto report = swarm::drivers::decode_error_frame(frame);
  if (report.bus_off && report.state != swarm::drivers::BusState::kBusOff)
    std::abort();
  if (report.classes != (frame.can_id & CAN_ERR_MASK))
    std::abort();
  if (frame.can_dlc < 8 && (report.has_counters || report.controller_flags != 0))
    std::abort();
  return 0;
}
