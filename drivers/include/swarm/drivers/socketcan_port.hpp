// The SocketCAN CanPort: a PF_CAN / SOCK_RAW / CAN_RAW socket bound to one
// interface (can0 on a robot, vcan0 in a test). Id filters are the kernel's
// (CAN_RAW_FILTER), error frames arrive through CAN_RAW_ERR_FILTER and are
// decoded into bus errors, receive times are the kernel's (SO_TIMESTAMPNS).
#pragma once

#include <memory>
#include <string>
#include <string_view>

#include "swarm/drivers/can_port.hpp"

namespace swarm::drivers {

class SocketCanPort final : public CanPort {
 public:
  struct OpenResult {
    std::unique_ptr<SocketCanPort> port;
    std::string error;
    explicit operator bool() const noexcept { return port != nullptr; }
  };

  // Opens a raw CAN socket on `interface` with `options` applied.
  static OpenResult open(std::string_view interface, const CanPortOptions& options);

  // Takes ownership of a descriptor that carries one `struct can_frame` per
  // datagram (a SOCK_SEQPACKET socketpair in tests, a socket someone else
  // configured). Socket options of CAN_RAW are not applied: the descriptor's
  // owner filtered it. Receive timestamps are requested with SO_TIMESTAMPNS.
  static std::unique_ptr<SocketCanPort> adopt(int fd, std::string_view interface);

  ~SocketCanPort() override;

  ReadStatus read(ReceivedFrame& out) noexcept override;
  WriteStatus write(const can_frame& frame) noexcept override;
  [[nodiscard]] int poll_fd() const noexcept override { return fd_; }
  [[nodiscard]] const CanPortCounters& counters() const noexcept override { return counters_; }
  [[nodiscard]] BusState bus_state() const noexcept override { return state_; }
  [[nodiscard]] int last_errno() const noexcept override { return last_errno_; }
  [[nodiscard]] std::string_view interface_name() const noexcept override { return interface_; }

 private:
  SocketCanPort(int fd, std::string_view interface);

  int fd_ = -1;
  std::string interface_;
  CanPortCounters counters_;
  BusState state_ = BusState::kErrorActive;
  bool bus_off_from_interface_down_ = false;  // bus-off learned from ENETDOWN, not an error frame
  std::uint32_t kernel_drops_ = 0;            // the last SO_RXQ_OVFL count
  int last_errno_ = 0;
};

// Checks a frame before it is sent: dlc at most 8, no error flag, id within
// its 11- or 29-bit width. Empty when it can be sent, else what is wrong.
std::string_view invalid_frame_reason(const can_frame& frame) noexcept;

// True if `frame` passes `filters` with CAN_RAW's rule: a frame matches a
// filter when (id & mask) == (filter id & mask), inverted by CAN_INV_FILTER;
// it passes when any filter matches, or when there are no filters.
bool passes_filters(const can_frame& frame, std::span<const can_filter> filters) noexcept;

}  // namespace swarm::drivers
