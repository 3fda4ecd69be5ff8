// The read-decode and encode-write paths allocate nothing after start-up:
// counted over 10,000 steps of a plant and a robot on the simulated bus and
// over a SocketCAN port on an injected descriptor.
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <filesystem>

#include "allocation_counter.hpp"
#include "swarm/drivers/range_frame.hpp"
#include "swarm/drivers/sim_can_bus.hpp"
#include "swarm/drivers/socketcan_port.hpp"

namespace swarm::drivers {
namespace {

constexpr int kSteps = 10'000;
constexpr std::uint8_t kSensors = 8;

// One step of each side: the plant encodes and writes a scan, the robot
// reads and decodes what arrived. Returns the readings decoded.
int exchange_scan(CanPort& plant, CanPort& robot, int step) {
  for (std::uint8_t sensor = 0; sensor < kSensors; ++sensor) {
    const RangeReading reading{sensor, static_cast<std::uint16_t>(100 * sensor + step % 100),
                               RangeStatus::kOk, static_cast<std::uint8_t>(step)};
    if (plant.write(encode_range(reading)) != WriteStatus::kSent)
      return -1;
  }
  int decoded = 0;
  ReceivedFrame received;
  for (int reads = 0; reads < 4 * kSensors; ++reads) {
    const ReadStatus status = robot.read(received);
    if (status == ReadStatus::kEmpty)
      break;
    if (status == ReadStatus::kFrame && decode_range(received.frame))
      ++decoded;
  }
  return decoded;
}

TEST(CanPathAllocation, SimulatedBusReadDecodeAndEncodeWriteAllocateNothing) {
  const auto directory =
      std::filesystem::temp_directory_path() / ("swarm-can-alloc-" + std::to_string(::getpid()));
  SimCanPortSettings settings;
  settings.directory = directory.string();
  auto plant = SimCanPort::open("alloc", {}, settings);
  auto robot = SimCanPort::open("alloc", {}, settings);
  ASSERT_TRUE(plant && robot);
  ASSERT_EQ(exchange_scan(*plant.port, *robot.port, 0), kSensors);  // warm-up
  int decoded = 0;
  const long before = swarm::testing::heap_operations();
  for (int step = 1; step <= kSteps; ++step)
    decoded += exchange_scan(*plant.port, *robot.port, step);
  // The error-frame path too: a bus-off burst read and its restart.
  ASSERT_EQ(plant.port->inject_bus_off(1, {}), 1U);
  const long after_steps = swarm::testing::heap_operations();
  ReceivedFrame received;
  int error_frames = 0;
  for (int reads = 0; reads < 100000 && error_frames < 2; ++reads) {
    if (robot.port->read(received) == ReadStatus::kErrorFrame)
      ++error_frames;
  }
  const long after = swarm::testing::heap_operations();
  EXPECT_EQ(after_steps - before, 0) << "heap operations in " << kSteps << " steps";
  EXPECT_EQ(after - after_steps, 0) << "heap operations reading error frames";
  EXPECT_EQ(decoded, kSteps * kSensors);
  EXPECT_EQ(error_frames, 2);
  plant.port.reset();
  robot.port.reset();
  std::filesystem::remove_all(directory);
}

TEST(CanPathAllocation, SocketCanReadDecodeAndEncodeWriteAllocateNothing) {
  std::array<int, 2> fds{};
  ASSERT_EQ(::socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_NONBLOCK, 0, fds.data()), 0);
  auto plant = SocketCanPort::adopt(fds[0], "can0");
  auto robot = SocketCanPort::adopt(fds[1], "can0");
  ASSERT_EQ(exchange_scan(*plant, *robot, 0), kSensors);
  int decoded = 0;
  const long before = swarm::testing::heap_operations();
  for (int step = 1; step <= kSteps; ++step)
    decoded += exchange_scan(*plant, *robot, step);
  const long after = swarm::testing::heap_operations();
  EXPECT_EQ(after - before, 0);
  EXPECT_EQ(decoded, kSteps * kSensors);
}

}  // namespace
}  // namespace swarm::drivers
