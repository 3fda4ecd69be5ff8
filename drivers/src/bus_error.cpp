#include "swarm/drivers/bus_error.hpp"

#include <linux/can/error.h>

namespace swarm::drivers {

std::string_view describe(BusState state) noexcept {
  switch (state) {
    case BusState::kErrorActive:
      return "error-active";
    case BusState::kErrorWarning:
      return "error-warning";
    case BusState::kErrorPassive:
      return "error-passive";
    case BusState::kBusOff:
      return "bus-off";
  }
  return "unknown bus state";
}

BusErrorReport decode_error_frame(const can_frame& frame) noexcept {
  BusErrorReport report;
  report.classes = frame.can_id & CAN_ERR_MASK;
  const std::uint32_t classes = report.classes;
  report.tx_timeout = (classes & CAN_ERR_TX_TIMEOUT) != 0;
  report.lost_arbitration = (classes & CAN_ERR_LOSTARB) != 0;
  report.controller_problem = (classes & CAN_ERR_CRTL) != 0;
  report.protocol_violation = (classes & CAN_ERR_PROT) != 0;
  report.transceiver_problem = (classes & CAN_ERR_TRX) != 0;
  report.no_ack = (classes & CAN_ERR_ACK) != 0;
  report.bus_off = (classes & CAN_ERR_BUSOFF) != 0;
  report.bus_error = (classes & CAN_ERR_BUSERROR) != 0;
  report.restarted = (classes & CAN_ERR_RESTARTED) != 0;
  // Error frames always carry CAN_ERR_DLC bytes; a shorter one (only a
  // hand-made or corrupted frame) has no details beyond its classes.
  const bool has_details = frame.can_dlc >= CAN_ERR_DLC;
  if (report.controller_problem && has_details)
    report.controller_flags = frame.data[1];
  if ((classes & CAN_ERR_CNT) != 0 && has_details) {
    report.has_counters = true;
    report.tx_error_count = frame.data[6];
    report.rx_error_count = frame.data[7];
  }
  // The state the frame moves the controller to; bus-off wins over the
  // controller flags, a restart returns to error-active.
  const std::uint8_t flags = report.controller_flags;
  if (report.bus_off) {
    report.state = BusState::kBusOff;
    report.state_known = true;
  } else if (report.restarted || (flags & CAN_ERR_CRTL_ACTIVE) != 0) {
    report.state = BusState::kErrorActive;
    report.state_known = true;
  } else if ((flags & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) != 0) {
    report.state = BusState::kErrorPassive;
    report.state_known = true;
  } else if ((flags & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) != 0) {
    report.state = BusState::kErrorWarning;
    report.state_known = true;
  }
  return report;
}

can_frame make_bus_off_frame() noexcept {
  can_frame frame{};
  frame.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF;
  frame.can_dlc = CAN_ERR_DLC;
  return frame;
}

can_frame make_restarted_frame() noexcept {
  can_frame frame{};
  frame.can_id = CAN_ERR_FLAG | CAN_ERR_RESTARTED;
  frame.can_dlc = CAN_ERR_DLC;
  return frame;
}

}  // namespace swarm::drivers
