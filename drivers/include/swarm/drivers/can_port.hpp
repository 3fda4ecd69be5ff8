// A CAN port: one node's view of a classic CAN bus. Two implementations sit
// behind it and a driver cannot tell them apart (the ros2_control habit of a
// mock beside the real backend):
//   socketcan:IFACE   a Linux SocketCAN raw socket bound to IFACE (can0, vcan0)
//   sim:NAME          the userspace simulated bus NAME shared by processes on
//                     this machine (see sim_can_bus.hpp)
// Frames keep the Linux `struct can_frame` layout in both. Reads and writes
// never block; poll_fd() becomes readable when a read may return something.
#pragma once

#include <linux/can.h>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "swarm/drivers/bus_error.hpp"

namespace swarm::drivers {

// Most id filters a port takes (CAN_RAW_FILTER entries).
inline constexpr std::size_t kMaxCanFilters = 16;

// One received frame. `timestamp_ns` is CLOCK_REALTIME in nanoseconds (the
// kernel's SO_TIMESTAMPNS convention and candump's): when the frame entered the
// bus (simulated) or the host's CAN stack (SocketCAN).
struct ReceivedFrame {
  can_frame frame{};
  std::int64_t timestamp_ns = 0;
  BusErrorReport error{};  // decoded error frame, only for ReadStatus::kErrorFrame
};

enum class ReadStatus : std::uint8_t {
  kFrame,       // a data or remote frame
  kErrorFrame,  // an error frame (CAN_ERR_FLAG); `error` says what happened
  kEmpty,       // nothing to read now (would block)
  kMalformed,   // a datagram that is not a classic frame; dropped and counted
  kFailed,      // the port failed (errno in last_errno()); reopen it
};

enum class WriteStatus : std::uint8_t {
  kSent,     // queued for transmission
  kBusy,     // transmit queue full (ENOBUFS on SocketCAN); dropped and counted
  kBusOff,   // the controller is bus-off or the interface down; dropped and counted
  kInvalid,  // not a frame this port can send (dlc > 8, error flag, ...)
  kFailed,   // any other error (errno in last_errno())
};

struct CanPortCounters {
  std::uint64_t frames_received = 0;  // data and remote frames returned by read()
  std::uint64_t error_frames = 0;     // error frames returned by read()
  std::uint64_t frames_sent = 0;
  std::uint64_t rx_lost = 0;       // frames the port knows it missed (overrun)
  std::uint64_t rx_malformed = 0;  // reads that were not a classic frame
  std::uint64_t tx_busy = 0;       // writes refused with kBusy
  std::uint64_t tx_bus_off = 0;    // writes refused with kBusOff
  std::uint64_t tx_invalid = 0;    // writes refused with kInvalid
  std::uint64_t io_errors = 0;     // reads or writes that failed
};

struct CanPortOptions {
  // Receive the frames this port writes (CAN_RAW_RECV_OWN_MSGS). Other ports
  // on the same bus always receive them.
  bool receive_own_frames = false;
  // Id filters as CAN_RAW_FILTER takes them; empty receives every frame.
  std::span<const can_filter> filters{};
  // Receive error frames (every error class); off drops them.
  bool error_frames = true;
};

class CanPort {
 public:
  virtual ~CanPort() = default;
  CanPort() = default;
  CanPort(const CanPort&) = delete;
  CanPort& operator=(const CanPort&) = delete;

  // Reads one frame if one is waiting. Never blocks, never allocates.
  virtual ReadStatus read(ReceivedFrame& out) noexcept = 0;
  // Writes one frame. Never blocks, never allocates.
  virtual WriteStatus write(const can_frame& frame) noexcept = 0;
  // A descriptor that polls readable (POLLIN) when read() may return a frame.
  [[nodiscard]] virtual int poll_fd() const noexcept = 0;
  [[nodiscard]] virtual const CanPortCounters& counters() const noexcept = 0;
  // The controller state as the port last learned it from error frames or
  // write results.
  [[nodiscard]] virtual BusState bus_state() const noexcept = 0;
  // The errno of the last kFailed read or write (0 if none).
  [[nodiscard]] virtual int last_errno() const noexcept = 0;
  // The interface name candump prints (can0, vcan0, or the simulated bus name).
  [[nodiscard]] virtual std::string_view interface_name() const noexcept = 0;
};

struct CanPortOpenResult {
  std::unique_ptr<CanPort> port;
  std::string error;  // empty on success; says what is wrong otherwise
  explicit operator bool() const noexcept { return port != nullptr; }
};

// Opens the port a URI names: `socketcan:IFACE` or `sim:NAME[?key=value&...]`
// (keys in sim_can_bus.hpp). Allocates; call at start-up only.
CanPortOpenResult open_can_port(std::string_view uri, const CanPortOptions& options = {});

}  // namespace swarm::drivers
