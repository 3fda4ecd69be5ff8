// The read-decode and encode-write paths allocate nothing after start-up:
// counted over 10,000 HIL steps (SYNC, 24 range frames and a pose to the
// robot's sensor array, a motor command back) on the simulated bus and on a
// SocketCAN port over an injected descriptor.
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <filesystem>

#include "allocation_counter.hpp"
#include "swarm/drivers/motor_driver.hpp"
#include "swarm/drivers/pose_frame.hpp"
#include "swarm/drivers/range_frame.hpp"
#include "swarm/drivers/range_sensor_array.hpp"
#include "swarm/drivers/sim_can_bus.hpp"
#include "swarm/drivers/socketcan_port.hpp"
#include "swarm/drivers/sync_frame.hpp"

namespace swarm::drivers {
namespace {

constexpr int kSteps = 10'000;
constexpr std::uint8_t kSensors = 24;
constexpr std::int64_t kStepNs = 10'000'000;  // 100 Hz

// Both ends of one robot's bus, as in HIL: the plant encodes and writes a
// SYNC tick, a scan and a pose; the robot reads and decodes them into its
// sensor array, takes a snapshot, and its motor driver encodes and writes a
// command, which the plant reads and decodes. Returns the frames the robot
// accepted plus the commands the plant accepted.
struct HilStep {
  RangeSensorArray sensors{RangeSensorArrayConfig{}};
  MotorDriver motor{MotorLimits{}};
  MotorCommandReceiver plant_motor{100'000'000};
  RangeScan scan;
  Pose pose;

  int run(CanPort& plant, CanPort& robot, int step) {
    const std::int64_t now = static_cast<std::int64_t>(step) * kStepNs;
    if (plant.write(encode_sync({static_cast<std::uint32_t>(step), 10'000})) != WriteStatus::kSent)
      return -1;
    for (std::uint8_t sensor = 0; sensor < kSensors; ++sensor) {
      const RangeReading reading{sensor, static_cast<std::uint16_t>(100 * sensor + step % 100),
                                 RangeStatus::kOk, static_cast<std::uint8_t>(step)};
      if (plant.write(encode_range(reading)) != WriteStatus::kSent)
        return -1;
    }
    if (plant.write(encode_pose({0.001 * step, 2.0, 0.5})) != WriteStatus::kSent)
      return -1;
    int accepted = 0;
    ReceivedFrame received;
    for (int reads = 0; reads < 4 * kSensors; ++reads) {
      const ReadStatus status = robot.read(received);
      if (status == ReadStatus::kEmpty)
        break;
      if (status == ReadStatus::kFrame && sensors.accept(received.frame, now) == DecodeError::kNone)
        ++accepted;
    }
    sensors.snapshot(now, scan, pose);
    const double v = sensors.healthy(now) ? 0.3 : 0.0;
    if (robot.write(motor.command(v, 0.1, now)) != WriteStatus::kSent)
      return -1;
    for (int reads = 0; reads < 8; ++reads) {
      const ReadStatus status = plant.read(received);
      if (status == ReadStatus::kEmpty)
        break;
      if (status == ReadStatus::kFrame &&
          plant_motor.accept(received.frame, now) == DecodeError::kNone)
        ++accepted;
    }
    return accepted;
  }
};

// Frames accepted per step: the scan, the pose and the motor command (the
// SYNC frame is not the sensor array's).
constexpr int kAcceptedPerStep = kSensors + 2;

TEST(CanPathAllocation, SimulatedBusReadDecodeAndEncodeWriteAllocateNothing) {
  const auto directory =
      std::filesystem::temp_directory_path() / ("swarm-can-alloc-" + std::to_string(::getpid()));
  SimCanPortSettings settings;
  settings.directory = directory.string();
  auto plant = SimCanPort::open("alloc", {}, settings);
  auto robot = SimCanPort::open("alloc", {}, settings);
  ASSERT_TRUE(plant && robot);
  HilStep hil;
  ASSERT_EQ(hil.run(*plant.port, *robot.port, 1), kAcceptedPerStep);  // warm-up
  int accepted = 0;
  const long before = swarm::testing::heap_operations();
  for (int step = 2; step <= kSteps + 1; ++step) {
    accepted += hil.run(*plant.port, *robot.port, step);
  }
  // The error-frame path too: a bus-off burst read and its restart.
  ASSERT_EQ(plant.port->inject_bus_off(1, {}), 1U);
  const long after_steps = swarm::testing::heap_operations();
  ReceivedFrame received;
  int error_frames = 0;
  for (int reads = 0; reads < 100000 && error_frames < 2; ++reads) {
    if (robot.port->read(received) == ReadStatus::kErrorFrame) {
      ++error_frames;
    }
  }
  const long after = swarm::testing::heap_operations();
  EXPECT_EQ(after_steps - before, 0) << "heap operations in " << kSteps << " steps";
  EXPECT_EQ(after - after_steps, 0) << "heap operations reading error frames";
  EXPECT_EQ(accepted, kSteps * kAcceptedPerStep);
  EXPECT_TRUE(hil.sensors.healthy(static_cast<std::int64_t>(kSteps + 1) * kStepNs));
  EXPECT_GT(hil.plant_motor.active_command((kSteps + 1) * kStepNs).v_mps, 0.29);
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
  HilStep hil;
  ASSERT_EQ(hil.run(*plant, *robot, 1), kAcceptedPerStep);
  int accepted = 0;
  const long before = swarm::testing::heap_operations();
  for (int step = 2; step <= kSteps + 1; ++step)
    accepted += hil.run(*plant, *robot, step);
  const long after = swarm::testing::heap_operations();
  EXPECT_EQ(after - before, 0);
  EXPECT_EQ(accepted, kSteps * kAcceptedPerStep);
}

}  // namespace
}  // namespace swarm::drivers
