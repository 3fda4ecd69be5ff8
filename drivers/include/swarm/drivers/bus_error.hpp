// CAN error frames (CAN_ERR_FLAG, linux/can/error.h) decoded into what a
// robot acts on: is the controller bus-off, error-passive, did a transmission
// time out. A pure function pair; SocketCAN delivers these frames from the
// kernel and the simulated bus synthesises the same ones for injected faults.
#pragma once

#include <linux/can.h>

#include <cstdint>
#include <string_view>

namespace swarm::drivers {

// The CAN fault-confinement state of a controller.
enum class BusState : std::uint8_t {
  kErrorActive = 0,
  kErrorWarning,
  kErrorPassive,
  kBusOff,
};

std::string_view describe(BusState state) noexcept;

// True for the states in which a robot must not rely on its bus: the
// controller is error-passive (its error counters are high, it is close to
// bus-off) or bus-off (it does not transmit at all). The firmware faults on
// these (bus_error_state).
constexpr bool is_bus_off_or_error_passive(BusState state) noexcept {
  return state == BusState::kBusOff || state == BusState::kErrorPassive;
}

// What one error frame reports. `classes` is the frame's CAN_ERR_* class mask
// (can_id without CAN_ERR_FLAG).
struct BusErrorReport {
  std::uint32_t classes = 0;
  bool tx_timeout = false;            // CAN_ERR_TX_TIMEOUT
  bool lost_arbitration = false;      // CAN_ERR_LOSTARB
  bool controller_problem = false;    // CAN_ERR_CRTL (details in controller_flags)
  bool protocol_violation = false;    // CAN_ERR_PROT
  bool transceiver_problem = false;   // CAN_ERR_TRX
  bool no_ack = false;                // CAN_ERR_ACK
  bool bus_off = false;               // CAN_ERR_BUSOFF
  bool bus_error = false;             // CAN_ERR_BUSERROR
  bool restarted = false;             // CAN_ERR_RESTARTED: the controller left bus-off
  std::uint8_t controller_flags = 0;  // data[1] for CAN_ERR_CRTL
  std::uint8_t tx_error_count = 0;    // data[6] when CAN_ERR_CNT is set
  std::uint8_t rx_error_count = 0;    // data[7] when CAN_ERR_CNT is set
  bool has_counters = false;
  // The state this frame moves the controller to, if it says (else `known` false).
  BusState state = BusState::kErrorActive;
  bool state_known = false;

  // True if the frame reports bus-off, or moves the controller to bus-off
  // or error-passive.
  [[nodiscard]] constexpr bool is_bus_off_or_error_passive() const noexcept {
    return bus_off || (state_known && drivers::is_bus_off_or_error_passive(state));
  }
};

// True if the frame is an error frame.
constexpr bool is_error_frame(const can_frame& frame) noexcept {
  return (frame.can_id & CAN_ERR_FLAG) != 0;
}

// Decodes an error frame (the caller checked is_error_frame).
BusErrorReport decode_error_frame(const can_frame& frame) noexcept;

// The error frame a controller emits when it goes bus-off, and when it
// restarts; what the simulated bus sends for an injected bus-off burst.
can_frame make_bus_off_frame() noexcept;
can_frame make_restarted_frame() noexcept;

}  // namespace swarm::drivers
