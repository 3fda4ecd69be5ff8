#include "swarm/drivers/socketcan_port.hpp"

#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>

namespace swarm::drivers {
namespace {

std::int64_t realtime_now_ns() noexcept {
  timespec now{};
  clock_gettime(CLOCK_REALTIME, &now);
  return static_cast<std::int64_t>(now.tv_sec) * 1'000'000'000 + now.tv_nsec;
}

std::string errno_text(const char* what, int error) {
  return std::string(what) + ": " + std::strerror(error);
}

}  // namespace

std::string_view invalid_frame_reason(const can_frame& frame) noexcept {
  if (frame.can_dlc > CAN_MAX_DLEN)
    return "dlc above 8";
  if ((frame.can_id & CAN_ERR_FLAG) != 0)
    return "error frames are made by controllers, not sent";
  if ((frame.can_id & CAN_EFF_FLAG) != 0) {
    if ((frame.can_id & ~(CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_EFF_MASK)) != 0)
      return "id above 29 bits";
  } else if ((frame.can_id & ~(CAN_RTR_FLAG | CAN_SFF_MASK)) != 0) {
    return "standard id above 11 bits";
  }
  return {};
}

bool passes_filters(const can_frame& frame, std::span<const can_filter> filters) noexcept {
  if (filters.empty())
    return true;
  for (const can_filter& filter : filters) {
    const bool inverted = (filter.can_id & CAN_INV_FILTER) != 0;
    const canid_t wanted = filter.can_id & ~static_cast<canid_t>(CAN_INV_FILTER);
    const bool match = (frame.can_id & filter.can_mask) == (wanted & filter.can_mask);
    if (match != inverted)
      return true;
  }
  return false;
}

SocketCanPort::SocketCanPort(int fd, std::string_view interface) : fd_(fd), interface_(interface) {}

SocketCanPort::~SocketCanPort() {
  if (fd_ >= 0)
    ::close(fd_);
}

SocketCanPort::OpenResult SocketCanPort::open(std::string_view interface,
                                              const CanPortOptions& options) {
  OpenResult result;
  if (interface.empty() || interface.size() >= IFNAMSIZ) {
    result.error = "socketcan: interface name must have 1 to " + std::to_string(IFNAMSIZ - 1) +
                   " characters, got '" + std::string(interface) + "'";
    return result;
  }
  if (options.filters.size() > kMaxCanFilters) {
    result.error = "socketcan: at most " + std::to_string(kMaxCanFilters) + " id filters, got " +
                   std::to_string(options.filters.size());
    return result;
  }
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) {
    result.error =
        errno_text("socketcan: socket(PF_CAN, SOCK_RAW, CAN_RAW)", errno) +
        (errno == EAFNOSUPPORT ? " (this kernel has no CAN support; load can and can_raw)" : "");
    return result;
  }
  auto port = std::unique_ptr<SocketCanPort>(new SocketCanPort(fd, interface));
  const std::string name(interface);
  const unsigned index = if_nametoindex(name.c_str());
  if (index == 0) {
    result.error = errno_text(("socketcan: interface '" + name + "'").c_str(), errno);
    return result;
  }
  const auto set = [&](int level, int option, const void* value, socklen_t size,
                       const char* what) -> bool {
    if (setsockopt(fd, level, option, value, size) == 0)
      return true;
    result.error = errno_text(what, errno);
    return false;
  };
  // An empty filter list receives everything (the kernel's default filter).
  if (!options.filters.empty() &&
      !set(SOL_CAN_RAW, CAN_RAW_FILTER, options.filters.data(),
           static_cast<socklen_t>(options.filters.size_bytes()), "socketcan: CAN_RAW_FILTER")) {
    return result;
  }
  const can_err_mask_t error_mask = options.error_frames ? CAN_ERR_MASK : 0U;
  const int own = options.receive_own_frames ? 1 : 0;
  const int on = 1;
  if (!set(SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &error_mask, sizeof error_mask,
           "socketcan: CAN_RAW_ERR_FILTER") ||
      !set(SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &own, sizeof own,
           "socketcan: CAN_RAW_RECV_OWN_MSGS") ||
      !set(SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on, "socketcan: SO_TIMESTAMPNS") ||
      !set(SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on, "socketcan: SO_RXQ_OVFL")) {
    return result;
  }
  sockaddr_can address{};
  address.can_family = AF_CAN;
  address.can_ifindex = static_cast<int>(index);
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0) {
    result.error = errno_text(("socketcan: bind to '" + name + "'").c_str(), errno);
    return result;
  }
  result.port = std::move(port);
  return result;
}

std::unique_ptr<SocketCanPort> SocketCanPort::adopt(int fd, std::string_view interface) {
  const int on = 1;
  // Best effort: a descriptor without timestamps gets the read time instead.
  (void)setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on);
  (void)setsockopt(fd, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on);
  return std::unique_ptr<SocketCanPort>(new SocketCanPort(fd, interface));
}

ReadStatus SocketCanPort::read(ReceivedFrame& out) noexcept {
  // One byte more than a classic frame, so that an oversized datagram (a
  // CAN FD frame, or anything else) shows as oversized instead of truncated.
  alignas(can_frame) unsigned char buffer[sizeof(can_frame) + 1];
  alignas(cmsghdr) unsigned char
      control[CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(std::uint32_t))];
  iovec vector{buffer, sizeof buffer};
  msghdr message{};
  message.msg_iov = &vector;
  message.msg_iovlen = 1;
  message.msg_control = control;
  message.msg_controllen = sizeof control;
  const ssize_t got = ::recvmsg(fd_, &message, MSG_DONTWAIT | MSG_TRUNC);
  if (got < 0) {
    if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)
      return ReadStatus::kEmpty;
    last_errno_ = errno;
    if (errno == ENETDOWN) {
      if (state_ != BusState::kBusOff)
        bus_off_from_interface_down_ = true;
      state_ = BusState::kBusOff;
    }
    ++counters_.io_errors;
    return ReadStatus::kFailed;
  }
  if (got == 0 && message.msg_flags == 0) {
    // A stream peer (an adopted descriptor) closed; a CAN socket never reads 0.
    last_errno_ = ECONNRESET;
    ++counters_.io_errors;
    return ReadStatus::kFailed;
  }
  can_frame frame{};
  std::memcpy(&frame, buffer, sizeof frame);
  if (static_cast<std::size_t>(got) != sizeof(can_frame) || frame.can_dlc > CAN_MAX_DLEN) {
    ++counters_.rx_malformed;
    return ReadStatus::kMalformed;
  }
  out.frame = frame;
  out.timestamp_ns = 0;
  for (cmsghdr* header = CMSG_FIRSTHDR(&message); header != nullptr;
       header = CMSG_NXTHDR(&message, header)) {
    if (header->cmsg_level == SOL_SOCKET && header->cmsg_type == SCM_TIMESTAMPNS &&
        header->cmsg_len >= CMSG_LEN(sizeof(timespec))) {
      timespec stamp{};
      std::memcpy(&stamp, CMSG_DATA(header), sizeof stamp);
      out.timestamp_ns = static_cast<std::int64_t>(stamp.tv_sec) * 1'000'000'000 + stamp.tv_nsec;
    } else if (header->cmsg_level == SOL_SOCKET && header->cmsg_type == SO_RXQ_OVFL &&
               header->cmsg_len >= CMSG_LEN(sizeof(std::uint32_t))) {
      // The socket's cumulative count of frames dropped for a full receive
      // buffer (a loop that stalled): the growth since the last read is lost.
      std::uint32_t dropped = 0;
      std::memcpy(&dropped, CMSG_DATA(header), sizeof dropped);
      counters_.rx_lost += static_cast<std::uint32_t>(dropped - kernel_drops_);
      kernel_drops_ = dropped;
    }
  }
  if (out.timestamp_ns == 0)
    out.timestamp_ns = realtime_now_ns();
  if (is_error_frame(frame)) {
    out.error = decode_error_frame(frame);
    if (out.error.state_known) {
      state_ = out.error.state;
      bus_off_from_interface_down_ = false;
    }
    ++counters_.error_frames;
    return ReadStatus::kErrorFrame;
  }
  out.error = {};
  ++counters_.frames_received;
  return ReadStatus::kFrame;
}

WriteStatus SocketCanPort::write(const can_frame& frame) noexcept {
  if (!invalid_frame_reason(frame).empty()) {
    ++counters_.tx_invalid;
    return WriteStatus::kInvalid;
  }
  const ssize_t sent = ::send(fd_, &frame, sizeof frame, MSG_DONTWAIT | MSG_NOSIGNAL);
  if (sent == static_cast<ssize_t>(sizeof frame)) {
    ++counters_.frames_sent;
    // Only a bus-off learned from ENETDOWN ends with a write that goes
    // through (the interface is up again). A controller that reported
    // bus-off by an error frame stops its carrier but may still queue
    // writes: it leaves bus-off with a restarted (or back-to-active) frame.
    if (state_ == BusState::kBusOff && bus_off_from_interface_down_) {
      state_ = BusState::kErrorActive;
      bus_off_from_interface_down_ = false;
    }
    return WriteStatus::kSent;
  }
  const int error = sent < 0 ? errno : EMSGSIZE;
  if (error == ENOBUFS || error == EAGAIN || error == EWOULDBLOCK) {
    ++counters_.tx_busy;
    return WriteStatus::kBusy;
  }
  if (error == ENETDOWN || error == ENXIO) {
    // The interface is down (ip link set down, or a driver that takes it
    // down at bus-off): writes fail until it is up again.
    if (state_ != BusState::kBusOff)
      bus_off_from_interface_down_ = true;
    state_ = BusState::kBusOff;
    ++counters_.tx_bus_off;
    return WriteStatus::kBusOff;
  }
  last_errno_ = error;
  ++counters_.io_errors;
  return WriteStatus::kFailed;
}

}  // namespace swarm::drivers
