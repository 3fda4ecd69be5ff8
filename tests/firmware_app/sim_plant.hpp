// A plant for firmware tests on a simulated CAN bus: it sends range, pose
// and SYNC frames as the HIL plant does, reads the robot's motor commands
// and moves a unicycle with them.
#pragma once

#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>

#include "swarm/drivers/can_port.hpp"
#include "swarm/drivers/motor_frame.hpp"
#include "swarm/drivers/pose_frame.hpp"
#include "swarm/drivers/range_frame.hpp"
#include "swarm/drivers/sync_frame.hpp"

namespace swarm::firmware_app::testing {

inline constexpr std::uint8_t kPlantSensors = 8;

// The plant's side of the bus: range, pose and SYNC frames out, motor
// commands in, a unicycle in between.
class Plant {
 public:
  explicit Plant(const std::string& bus) {
    auto opened = drivers::open_can_port("sim:" + bus + "?node=plant");
    if (!opened)
      throw std::runtime_error(opened.error);
    port = std::move(opened.port);
  }
  void send_readings(double range_m = 1.5, std::uint8_t skip_sensor = 255) {
    for (std::uint8_t k = 0; k < kPlantSensors; ++k) {
      if (k == skip_sensor)
        continue;
      drivers::RangeReading r;
      r.sensor = k;
      r.distance_mm = static_cast<std::uint16_t>(range_m * 1000.0);
      r.sequence = sequence[k]++;
      expect_sent(port->write(drivers::encode_range(r)));
    }
    expect_sent(port->write(drivers::encode_pose({x, y, heading})));
  }
  void send_sync(std::uint32_t tick, std::uint32_t period_us = 10'000) {
    expect_sent(port->write(drivers::encode_sync({tick, period_us})));
  }
  // Waits for the next motor frame (skipping heartbeats); integrates it.
  std::optional<drivers::MotorCommand> next_motor(
      double dt = 0.01, std::chrono::milliseconds timeout = std::chrono::milliseconds(2000)) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    drivers::ReceivedFrame received;
    while (std::chrono::steady_clock::now() < deadline) {
      if (port->read(received) != drivers::ReadStatus::kFrame) {
        std::this_thread::sleep_for(std::chrono::microseconds(20));
        continue;
      }
      const drivers::MotorDecodeResult m = drivers::decode_motor(received.frame);
      if (!m)
        continue;
      x += m.command.v_mps * dt * std::cos(heading);
      y += m.command.v_mps * dt * std::sin(heading);
      heading += m.command.omega_radps * dt;
      return m.command;
    }
    return std::nullopt;
  }
  static void expect_sent(drivers::WriteStatus status) {
    if (status != drivers::WriteStatus::kSent)
      throw std::runtime_error("plant: a frame was not sent");
  }
  std::unique_ptr<drivers::CanPort> port;
  std::array<std::uint8_t, kPlantSensors> sequence{};
  double x = 0.0, y = 0.0, heading = 0.0;
};

}  // namespace swarm::firmware_app::testing
