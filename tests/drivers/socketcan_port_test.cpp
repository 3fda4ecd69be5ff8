// The SocketCAN port without a CAN kernel: a SOCK_SEQPACKET socketpair
// carries one struct can_frame per datagram, as a CAN_RAW socket does, so
// every path but the kernel's socket options runs here. VcanInterface runs
// the real thing when vcan0 exists and says how to make it when it does not.
#include "swarm/drivers/socketcan_port.hpp"

#include <gtest/gtest.h>
#include <linux/can/error.h>
#include <net/if.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <ctime>

namespace swarm::drivers {
namespace {

std::int64_t realtime_ns() {
  timespec now{};
  clock_gettime(CLOCK_REALTIME, &now);
  return static_cast<std::int64_t>(now.tv_sec) * 1'000'000'000 + now.tv_nsec;
}

can_frame data_frame(canid_t id, std::uint8_t dlc, std::uint8_t fill = 0x11) {
  can_frame frame{};
  frame.can_id = id;
  frame.can_dlc = dlc;
  for (std::uint8_t i = 0; i < dlc; ++i)
    frame.data[i] = static_cast<std::uint8_t>(fill + i);
  return frame;
}

class InjectedSocketCan : public ::testing::Test {
 protected:
  void SetUp() override {
    std::array<int, 2> fds{};
    ASSERT_EQ(::socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_NONBLOCK | SOCK_CLOEXEC, 0, fds.data()),
              0);
    port_ = SocketCanPort::adopt(fds[0], "can0");
    peer_ = fds[1];
  }
  void TearDown() override {
    if (peer_ >= 0)
      ::close(peer_);
  }
  void inject(const void* bytes, std::size_t size) const {
    ASSERT_EQ(::send(peer_, bytes, size, 0), static_cast<ssize_t>(size));
  }
  void inject(const can_frame& frame) const { inject(&frame, sizeof frame); }

  std::unique_ptr<SocketCanPort> port_;
  int peer_ = -1;
};

TEST_F(InjectedSocketCan, ReadsOneFrameWithItsReceiveTime) {
  ReceivedFrame received;
  EXPECT_EQ(port_->read(received), ReadStatus::kEmpty);
  const std::int64_t before = realtime_ns();
  inject(data_frame(0x123, 8));
  ASSERT_EQ(port_->read(received), ReadStatus::kFrame);
  const std::int64_t after = realtime_ns();
  EXPECT_EQ(received.frame.can_id, 0x123U);
  EXPECT_EQ(received.frame.can_dlc, 8);
  EXPECT_EQ(received.frame.data[7], 0x18);
  EXPECT_GE(received.timestamp_ns, before);
  EXPECT_LE(received.timestamp_ns, after);
  EXPECT_EQ(port_->read(received), ReadStatus::kEmpty);
  EXPECT_EQ(port_->counters().frames_received, 1U);
  EXPECT_EQ(port_->interface_name(), "can0");
}

TEST_F(InjectedSocketCan, ErrorFramesMoveTheBusState) {
  ReceivedFrame received;
  can_frame frame{};
  frame.can_id = CAN_ERR_FLAG | CAN_ERR_CRTL;
  frame.can_dlc = CAN_ERR_DLC;
  frame.data[1] = CAN_ERR_CRTL_TX_PASSIVE;
  inject(frame);
  ASSERT_EQ(port_->read(received), ReadStatus::kErrorFrame);
  EXPECT_TRUE(received.error.controller_problem);
  EXPECT_EQ(port_->bus_state(), BusState::kErrorPassive);
  inject(make_bus_off_frame());
  ASSERT_EQ(port_->read(received), ReadStatus::kErrorFrame);
  EXPECT_TRUE(received.error.bus_off);
  EXPECT_EQ(port_->bus_state(), BusState::kBusOff);
  frame.can_id = CAN_ERR_FLAG | CAN_ERR_TX_TIMEOUT;
  inject(frame);
  ASSERT_EQ(port_->read(received), ReadStatus::kErrorFrame);
  EXPECT_TRUE(received.error.tx_timeout);
  EXPECT_EQ(port_->bus_state(), BusState::kBusOff);  // a timeout says nothing of the state
  inject(make_restarted_frame());
  ASSERT_EQ(port_->read(received), ReadStatus::kErrorFrame);
  EXPECT_EQ(port_->bus_state(), BusState::kErrorActive);
  EXPECT_EQ(port_->counters().error_frames, 4U);
  EXPECT_EQ(port_->counters().frames_received, 0U);
}

TEST_F(InjectedSocketCan, BusOffLastsUntilTheRestartNotUntilTheNextWrite) {
  ReceivedFrame received;
  inject(make_bus_off_frame());
  ASSERT_EQ(port_->read(received), ReadStatus::kErrorFrame);
  // A controller off the bus may still queue writes: that is no recovery.
  EXPECT_EQ(port_->write(data_frame(0x200, 6)), WriteStatus::kSent);
  EXPECT_EQ(port_->bus_state(), BusState::kBusOff);
  inject(make_restarted_frame());
  ASSERT_EQ(port_->read(received), ReadStatus::kErrorFrame);
  EXPECT_EQ(port_->bus_state(), BusState::kErrorActive);
}

TEST_F(InjectedSocketCan, DatagramsThatAreNotClassicFramesAreCountedAndDropped) {
  ReceivedFrame received;
  received.frame = data_frame(0x42, 2);
  const std::array<std::uint8_t, 10> truncated{};
  inject(truncated.data(), truncated.size());
  EXPECT_EQ(port_->read(received), ReadStatus::kMalformed);
  const std::array<std::uint8_t, 72> fd_sized{};  // a CAN FD frame's size
  inject(fd_sized.data(), fd_sized.size());
  EXPECT_EQ(port_->read(received), ReadStatus::kMalformed);
  can_frame long_dlc = data_frame(0x42, 8);
  long_dlc.can_dlc = 9;
  inject(long_dlc);
  EXPECT_EQ(port_->read(received), ReadStatus::kMalformed);
  EXPECT_EQ(port_->counters().rx_malformed, 3U);
  EXPECT_EQ(received.frame.can_id, 0x42U) << "a rejected datagram must not touch the output";
  inject(data_frame(0x43, 1));
  EXPECT_EQ(port_->read(received), ReadStatus::kFrame) << "the port keeps working";
}

TEST_F(InjectedSocketCan, WritesOneFrameAndRefusesInvalidOnes) {
  const can_frame frame = data_frame(0x7ff, 3);
  ASSERT_EQ(port_->write(frame), WriteStatus::kSent);
  can_frame got{};
  ASSERT_EQ(::recv(peer_, &got, sizeof got, 0), static_cast<ssize_t>(sizeof got));
  EXPECT_EQ(got.can_id, 0x7ffU);
  EXPECT_EQ(got.can_dlc, 3);
  EXPECT_EQ(got.data[2], 0x13);
  EXPECT_EQ(port_->write(data_frame(0x800, 1)), WriteStatus::kInvalid);
  can_frame too_long = frame;
  too_long.can_dlc = 9;
  EXPECT_EQ(port_->write(too_long), WriteStatus::kInvalid);
  EXPECT_EQ(port_->write(make_bus_off_frame()), WriteStatus::kInvalid);
  EXPECT_EQ(port_->write(data_frame(CAN_EFF_FLAG | 0x1fffffff, 8)), WriteStatus::kSent);
  EXPECT_EQ(port_->write(data_frame(CAN_EFF_FLAG | 0x20000000, 8)), WriteStatus::kInvalid);
  EXPECT_EQ(port_->counters().tx_invalid, 4U);
  EXPECT_EQ(port_->counters().frames_sent, 2U);
}

TEST_F(InjectedSocketCan, FullTransmitQueueIsBusyNotBlocking) {
  const can_frame frame = data_frame(0x100, 8);
  WriteStatus status = WriteStatus::kSent;
  int sent = 0;
  for (; sent < 1'000'000 && status == WriteStatus::kSent; ++sent)
    status = port_->write(frame);
  EXPECT_EQ(status, WriteStatus::kBusy);
  EXPECT_EQ(port_->counters().tx_busy, 1U);
  EXPECT_GT(port_->counters().frames_sent, 0U);
}

TEST_F(InjectedSocketCan, ClosedPeerFailsWithItsErrno) {
  ::close(peer_);
  peer_ = -1;
  ReceivedFrame received;
  EXPECT_EQ(port_->read(received), ReadStatus::kFailed);
  EXPECT_EQ(port_->write(data_frame(0x1, 1)), WriteStatus::kFailed);
  EXPECT_EQ(port_->last_errno(), EPIPE);
  EXPECT_EQ(port_->counters().io_errors, 2U);
}

TEST(CanFilters, FollowCanRawRules) {
  const can_frame frame = data_frame(0x123, 1);
  EXPECT_TRUE(passes_filters(frame, {}));
  const std::array<can_filter, 1> exact{{{0x123, CAN_SFF_MASK}}};
  EXPECT_TRUE(passes_filters(frame, exact));
  const std::array<can_filter, 1> other{{{0x124, CAN_SFF_MASK}}};
  EXPECT_FALSE(passes_filters(frame, other));
  const std::array<can_filter, 1> range{{{0x100, 0x700}}};  // 0x100..0x1ff
  EXPECT_TRUE(passes_filters(frame, range));
  EXPECT_FALSE(passes_filters(data_frame(0x200, 1), range));
  const std::array<can_filter, 1> inverted{{{0x123 | CAN_INV_FILTER, CAN_SFF_MASK}}};
  EXPECT_FALSE(passes_filters(frame, inverted));
  EXPECT_TRUE(passes_filters(data_frame(0x124, 1), inverted));
  const std::array<can_filter, 2> either{{{0x080, CAN_SFF_MASK}, {0x123, CAN_SFF_MASK}}};
  EXPECT_TRUE(passes_filters(frame, either));
  // Extended frames do not match a standard filter whose mask includes the EFF bit.
  const std::array<can_filter, 1> standard_only{{{0x123, CAN_EFF_FLAG | CAN_SFF_MASK}}};
  EXPECT_FALSE(passes_filters(data_frame(CAN_EFF_FLAG | 0x123, 1), standard_only));
}

TEST(SocketCanOpen, ErrorsNameWhatIsWrong) {
  const CanPortOptions options;
  auto opened = SocketCanPort::open("", options);
  EXPECT_FALSE(opened);
  EXPECT_NE(opened.error.find("interface name"), std::string::npos) << opened.error;
  opened = SocketCanPort::open("a-name-longer-than-ifnamsiz", options);
  EXPECT_NE(opened.error.find("interface name"), std::string::npos) << opened.error;
  opened = SocketCanPort::open("nocan7", options);
  ASSERT_FALSE(opened);
  // Either this kernel has no CAN (socket fails) or the interface is missing.
  EXPECT_TRUE(opened.error.find("no CAN support") != std::string::npos ||
              opened.error.find("nocan7") != std::string::npos)
      << opened.error;
  std::array<can_filter, kMaxCanFilters + 1> filters{};
  CanPortOptions too_many;
  too_many.filters = filters;
  opened = SocketCanPort::open("can0", too_many);
  EXPECT_NE(opened.error.find("id filters"), std::string::npos) << opened.error;
}

TEST(CanPortUri, SchemesAreChecked) {
  auto opened = open_can_port("can0");
  EXPECT_FALSE(opened);
  EXPECT_NE(opened.error.find("no scheme"), std::string::npos) << opened.error;
  opened = open_can_port("serial:/dev/ttyS0");
  EXPECT_NE(opened.error.find("unknown scheme 'serial'"), std::string::npos) << opened.error;
  opened = open_can_port("socketcan:nocan7");
  EXPECT_FALSE(opened);
  EXPECT_FALSE(opened.error.empty());
}

// The real kernel path. Needs vcan0:
//   modprobe vcan && ip link add dev vcan0 type vcan && ip link set up vcan0
TEST(VcanInterface, ExchangesFramesThroughTheKernel) {
  const int probe = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (probe < 0) {
    GTEST_SKIP() << "this kernel has no SocketCAN (socket(PF_CAN) failed: " << std::strerror(errno)
                 << "); the injected-descriptor tests cover the port's own code";
  }
  ::close(probe);
  if (if_nametoindex("vcan0") == 0) {
    GTEST_SKIP() << "no vcan0 interface; create it with: modprobe vcan && ip link add dev vcan0 "
                    "type vcan && ip link set up vcan0";
  }
  const std::array<can_filter, 1> only_0x123{{{0x123, CAN_SFF_MASK}}};
  CanPortOptions filtered;
  filtered.filters = only_0x123;
  CanPortOptions own;
  own.receive_own_frames = true;
  auto reader = SocketCanPort::open("vcan0", filtered);
  auto writer = SocketCanPort::open("vcan0", own);
  ASSERT_TRUE(reader) << reader.error;
  ASSERT_TRUE(writer) << writer.error;
  ASSERT_EQ(writer.port->write(data_frame(0x321, 2)), WriteStatus::kSent);
  ASSERT_EQ(writer.port->write(data_frame(0x123, 4)), WriteStatus::kSent);
  ReceivedFrame received;
  int got = 0;
  for (int tries = 0; tries < 1000 && got < 1; ++tries) {
    if (reader.port->read(received) == ReadStatus::kFrame)
      ++got;
    ::usleep(100);
  }
  ASSERT_EQ(got, 1);
  EXPECT_EQ(received.frame.can_id, 0x123U) << "the filter lets only 0x123 through";
  EXPECT_GT(received.timestamp_ns, 0);
  int own_frames = 0;
  for (int tries = 0; tries < 1000 && own_frames < 2; ++tries) {
    if (writer.port->read(received) == ReadStatus::kFrame)
      ++own_frames;
    ::usleep(100);
  }
  EXPECT_EQ(own_frames, 2) << "CAN_RAW_RECV_OWN_MSGS returns our own frames";
}

}  // namespace
}  // namespace swarm::drivers
