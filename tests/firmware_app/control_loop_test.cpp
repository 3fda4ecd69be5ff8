// The control loop against a plant on a simulated CAN bus: lock-step and
// periodic runs, the control thread's heap operations over 10,000 steps,
// safety (stale and missing sensors, stale pose, bus-off, lost SYNC), the
// motor limits and the population snapshot.
#include "swarm/firmware_app/control_loop.hpp"

#include <gtest/gtest.h>
#include <stdlib.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>

#include "allocation_counter.hpp"
#include "sim_plant.hpp"
#include "swarm/drivers/sim_can_bus.hpp"

namespace swarm::firmware_app {
namespace {

constexpr std::int64_t kMs = 1'000'000;

class RecordingLink final : public core::RobotSwarmLink {
 public:
  void publish_rules(std::span<const core::SharedRuleRecord> rules) noexcept override {
    rules_published += rules.size();
  }
  std::size_t take_rules(std::span<core::SharedRuleRecord>) noexcept override { return 0; }
  void publish_estimate(const core::SwarmEstimate&) noexcept override { ++estimates; }
  void hear_estimates(core::SwarmFeasibility&, double) noexcept override {}
  std::size_t rules_published = 0;
  std::size_t estimates = 0;
};

class CountingStatePublisher final : public StatePublisher {
 public:
  void publish_state(const LoopState& state) noexcept override {
    last = state;
    ++count;
  }
  LoopState last;
  std::size_t count = 0;
};

FirmwareConfig test_config(const std::string& bus, ClockSource clock) {
  FirmwareConfig config;
  config.robot.id = 3;
  config.robot.goal = {50.0, 0.0};  // far: the robot drives the whole test
  config.can.port = "sim:" + bus + "?node=robot";
  config.sensors.array.sensor_count = testing::kPlantSensors;
  config.sensors.array.max_range_m = 2.0;
  for (std::size_t k = 0; k < testing::kPlantSensors; ++k)
    config.sensors.angles_rad[k] =
        2.0 * std::numbers::pi * static_cast<double>(k) / testing::kPlantSensors;
  config.dds.enabled = false;
  config.control.clock = clock;
  config.control.rate_hz = 100.0;
  config.control.sync_timeout_s = 0.2;
  config.learner.navigator.max_speed = 0.5;
  config.safety.motor.max_speed_mps = 0.5;
  config.safety.resume_after_s = 0.1;
  return config;
}

class ControlLoopTest : public ::testing::Test {
 protected:
  void SetUp() override {
    directory_ = std::filesystem::temp_directory_path() /
                 ("swarm-firmware-test-" + std::to_string(::getpid()));
    std::filesystem::create_directories(directory_);
    ::setenv("SWARM_CAN_SIM_DIR", directory_.c_str(), 1);
    bus_ =
        std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()).substr(0, 40);
  }
  void TearDown() override {
    ::unsetenv("SWARM_CAN_SIM_DIR");
    std::filesystem::remove_all(directory_);
  }
  static std::unique_ptr<drivers::CanPort> open_robot_port(const FirmwareConfig& config) {
    auto opened = drivers::open_can_port(config.can.port);
    if (!opened)
      throw std::runtime_error(opened.error);
    return std::move(opened.port);
  }
  std::filesystem::path directory_;
  std::string bus_;
};

TEST_F(ControlLoopTest, LockStepTenThousandStepsWithoutAHeapOperationOnTheControlThread) {
  const FirmwareConfig config = test_config(bus_, ClockSource::kSync);
  auto port = open_robot_port(config);
  testing::Plant plant(bus_);
  RecordingLink link;
  CountingStatePublisher states;
  ControlLoop loop(config, *port, &link, &states);

  constexpr std::uint64_t kSteps = 10'000;
  std::atomic<bool> stop{false};
  std::atomic<long> control_thread_heap_operations{-1};
  std::thread control([&] {
    const long before = swarm::testing::heap_operations_on_this_thread();
    loop.run(stop, kSteps);
    control_thread_heap_operations = swarm::testing::heap_operations_on_this_thread() - before;
  });
  std::size_t driving = 0;
  for (std::uint32_t tick = 1; tick <= kSteps; ++tick) {
    plant.send_readings();
    plant.send_sync(tick);
    const auto command = plant.next_motor();
    ASSERT_TRUE(command) << "no motor command for tick " << tick;
    driving += command->mode == drivers::MotorMode::kDrive ? 1U : 0U;
  }
  control.join();

  EXPECT_EQ(control_thread_heap_operations.load(), 0);
  EXPECT_EQ(loop.counters().steps, kSteps);
  EXPECT_EQ(loop.counters().sync_frames, kSteps);
  EXPECT_EQ(loop.counters().motor_frames, kSteps);
  EXPECT_EQ(loop.counters().fault_entries, 0U);
  EXPECT_EQ(driving, kSteps);
  EXPECT_EQ(loop.status(), LoopStatus::kDriving);
  // 100 s of plant time, a decision every 0.5 s (and when the shield asks).
  EXPECT_GE(loop.counters().decisions, 200U);
  EXPECT_GE(link.estimates, 200U);
  EXPECT_GT(std::hypot(plant.x, plant.y), 1.0);  // it drove
  // swarm/state every 0.1 s of plant time, with the loop's statistics.
  EXPECT_NEAR(static_cast<double>(states.count), 1000.0, 2.0);
  EXPECT_EQ(states.last.status, LoopStatus::kDriving);
  EXPECT_GT(states.last.loop_steps, 9000U);
  EXPECT_GT(loop.controller().navigator().learner().time(), 100U);
}

TEST_F(ControlLoopTest, PeriodicLoopWakesOnAbsoluteDeadlinesWithoutAllocating) {
  FirmwareConfig config = test_config(bus_, ClockSource::kMonotonic);
  config.control.rate_hz = 1000.0;
  auto port = open_robot_port(config);
  testing::Plant plant(bus_);
  ControlLoop loop(config, *port, nullptr, nullptr);
  std::atomic<bool> stop{false};
  std::atomic<long> heap_operations{-1};
  std::thread control([&] {
    const long before = swarm::testing::heap_operations_on_this_thread();
    loop.run(stop, 1000);
    heap_operations = swarm::testing::heap_operations_on_this_thread() - before;
  });
  // The plant sends at 200 Hz while the loop runs at 1 kHz for 1 s.
  const auto start = std::chrono::steady_clock::now();
  while (loop.steps_so_far() < 1000 &&
         std::chrono::steady_clock::now() - start < std::chrono::seconds(10)) {
    plant.send_readings();
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  control.join();
  const auto elapsed = std::chrono::steady_clock::now() - start;
  EXPECT_EQ(heap_operations.load(), 0);
  EXPECT_EQ(loop.counters().steps, 1000U);
  EXPECT_EQ(loop.wakeup_latency().count(), 1000U);
  // 1000 periods of 1 ms on absolute deadlines: about 1 s, skipped deadlines
  // (overruns) aside.
  EXPECT_GE(elapsed, std::chrono::milliseconds(990));
  EXPECT_EQ(loop.status(), LoopStatus::kDriving);
}

// Drives step() by hand on a clock of its own (monotonic mode reads the
// port at each step).
class SteppedLoop {
 public:
  SteppedLoop(ControlLoopTest&, const FirmwareConfig& config, drivers::CanPort& port,
              testing::Plant& plant)
      : plant_(plant), loop(config, port, nullptr, nullptr) {}
  // One 10 ms step: the plant sends (unless told not to), the loop steps,
  // and the motor frame it wrote is returned.
  drivers::MotorCommand step(bool send = true, std::uint8_t skip_sensor = 255,
                             double range_m = 1.5) {
    if (send)
      plant_.send_readings(range_m, skip_sensor);
    now_ns += 10 * kMs;
    loop.step(now_ns);
    const auto command = plant_.next_motor();
    EXPECT_TRUE(command);
    return command.value_or(drivers::MotorCommand{});
  }
  testing::Plant& plant_;
  ControlLoop loop;
  std::int64_t now_ns = 1'000 * kMs;
};

TEST_F(ControlLoopTest, AStaleSensorSafeStopsAndTheRobotResumesWhenHealthy) {
  const FirmwareConfig config = test_config(bus_, ClockSource::kMonotonic);
  auto port = open_robot_port(config);
  testing::Plant plant(bus_);
  SteppedLoop s(*this, config, *port, plant);
  for (int k = 0; k < 50; ++k)
    EXPECT_EQ(s.step().mode, drivers::MotorMode::kDrive);
  EXPECT_EQ(s.loop.status(), LoopStatus::kDriving);
  // Sensor 5 goes quiet: stale after 200 ms.
  int stopped_at = -1;
  for (int k = 0; k < 40; ++k) {
    if (s.step(true, 5).mode == drivers::MotorMode::kSafeStop && stopped_at < 0)
      stopped_at = k;
  }
  EXPECT_GE(stopped_at, 19);
  EXPECT_LE(stopped_at, 21);
  EXPECT_EQ(s.loop.status(), LoopStatus::kFault);
  EXPECT_TRUE(s.loop.fault_flags() & kFaultSensorStale);
  EXPECT_EQ(s.loop.counters().fault_entries, 1U);
  // Healthy again: stopped for resume_after_s (0.1 s), then driving.
  EXPECT_EQ(s.step().mode, drivers::MotorMode::kSafeStop);
  EXPECT_EQ(s.loop.status(), LoopStatus::kSafeStop);
  int resumed_at = -1;
  for (int k = 0; k < 20; ++k) {
    if (s.step().mode == drivers::MotorMode::kDrive && resumed_at < 0)
      resumed_at = k;
  }
  EXPECT_GE(resumed_at, 8);
  EXPECT_LE(resumed_at, 10);
  EXPECT_EQ(s.loop.status(), LoopStatus::kDriving);
  EXPECT_EQ(s.loop.counters().resumes, 1U);
}

TEST_F(ControlLoopTest, NothingHeardIsIdleAtStartAndAFaultAfterTheStaleTimeout) {
  const FirmwareConfig config = test_config(bus_, ClockSource::kMonotonic);
  auto port = open_robot_port(config);
  testing::Plant plant(bus_);
  SteppedLoop s(*this, config, *port, plant);
  EXPECT_EQ(s.step(false).mode, drivers::MotorMode::kSafeStop);
  EXPECT_EQ(s.loop.status(), LoopStatus::kIdle);
  for (int k = 0; k < 25; ++k)
    s.step(false);
  EXPECT_EQ(s.loop.status(), LoopStatus::kFault);
  EXPECT_TRUE(s.loop.fault_flags() & kFaultSensorMissing);
  EXPECT_TRUE(s.loop.fault_flags() & kFaultPoseStale);
}

TEST_F(ControlLoopTest, BusOffSafeStopsUntilTheControllerRestarts) {
  const FirmwareConfig config = test_config(bus_, ClockSource::kMonotonic);
  auto port = open_robot_port(config);
  testing::Plant plant(bus_);
  SteppedLoop s(*this, config, *port, plant);
  for (int k = 0; k < 30; ++k)
    s.step();
  auto* sim = dynamic_cast<drivers::SimCanPort*>(plant.port.get());
  ASSERT_NE(sim, nullptr);
  ASSERT_EQ(sim->inject_bus_off(150 * kMs, "robot"), 1U);
  // Bus-off: the robot's writes are refused, so the plant hears nothing;
  // step by hand and look at the loop.
  plant.send_readings();
  s.now_ns += 10 * kMs;
  s.loop.step(s.now_ns);
  EXPECT_EQ(s.loop.status(), LoopStatus::kFault);
  EXPECT_TRUE(s.loop.fault_flags() & kFaultBusErrorState);
  // After the restart frame (150 ms of wall time) and resume_after_s it drives.
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  drivers::ReceivedFrame stale;
  while (plant.port->read(stale) == drivers::ReadStatus::kFrame) {
  }
  int driving = 0;
  for (int k = 0; k < 30; ++k)
    driving += s.step().mode == drivers::MotorMode::kDrive ? 1 : 0;
  EXPECT_GE(driving, 15) << "faults " << s.loop.fault_flags() << " bus "
                         << static_cast<int>(port->bus_state());
  EXPECT_EQ(s.loop.status(), LoopStatus::kDriving);
  EXPECT_GE(s.loop.counters().resumes, 1U);
}

TEST_F(ControlLoopTest, MotorCommandsAreClampedToTheConfiguredLimits) {
  FirmwareConfig config = test_config(bus_, ClockSource::kMonotonic);
  config.learner.navigator.max_speed = 2.0;  // the learner asks for more than allowed
  config.learner.navigator.max_turn_rate = 6.0;
  config.safety.motor.max_speed_mps = 0.2;
  config.safety.motor.max_omega_radps = 0.5;
  auto port = open_robot_port(config);
  testing::Plant plant(bus_);
  SteppedLoop s(*this, config, *port, plant);
  double fastest = 0.0;
  double fastest_turn = 0.0;
  for (int k = 0; k < 300; ++k) {
    const drivers::MotorCommand c = s.step();
    fastest = std::max(fastest, std::abs(c.v_mps));
    fastest_turn = std::max(fastest_turn, std::abs(c.omega_radps));
  }
  EXPECT_LE(fastest, 0.2 + 1e-3);
  EXPECT_LE(fastest_turn, 0.5 + 1e-3);
  EXPECT_GT(fastest, 0.1);
  EXPECT_GT(s.loop.motor().counters().clamped, 0U);
}

TEST_F(ControlLoopTest, AnObstacleInsideTheMinimumRangeIsAProximityFault) {
  FirmwareConfig config = test_config(bus_, ClockSource::kMonotonic);
  config.safety.min_range_m = 0.1;
  auto port = open_robot_port(config);
  testing::Plant plant(bus_);
  SteppedLoop s(*this, config, *port, plant);
  for (int k = 0; k < 10; ++k)
    s.step();
  EXPECT_EQ(s.step(true, 255, 0.05).mode, drivers::MotorMode::kSafeStop);
  EXPECT_TRUE(s.loop.fault_flags() & kFaultProximity);
}

TEST_F(ControlLoopTest, LostSyncStopsTheRobot) {
  const FirmwareConfig config = test_config(bus_, ClockSource::kSync);
  auto port = open_robot_port(config);
  testing::Plant plant(bus_);
  ControlLoop loop(config, *port, nullptr, nullptr);
  std::atomic<bool> stop{false};
  std::thread control([&] { loop.run(stop, 30); });
  for (std::uint32_t tick = 1; tick <= 20; ++tick) {
    plant.send_readings();
    plant.send_sync(tick);
    ASSERT_TRUE(plant.next_motor());
  }
  // The plant stops: after sync_timeout_s (0.2 s) the loop commands a stop.
  const auto command = plant.next_motor(0.01, std::chrono::milliseconds(1500));
  ASSERT_TRUE(command);
  EXPECT_EQ(command->mode, drivers::MotorMode::kSafeStop);
  stop = true;
  control.join();
  EXPECT_GE(loop.counters().sync_timeouts, 1U);
  EXPECT_GE(loop.counters().fault_steps[5], 1U);  // sync_lost
  EXPECT_STREQ(fault_name(5), "sync_lost");
}

TEST_F(ControlLoopTest, ASnapshotIsTakenAtTheEndOfTheNextStep) {
  const FirmwareConfig config = test_config(bus_, ClockSource::kMonotonic);
  auto port = open_robot_port(config);
  testing::Plant plant(bus_);
  SteppedLoop s(*this, config, *port, plant);
  for (int k = 0; k < 200; ++k)
    s.step();
  s.loop.request_snapshot();
  EXPECT_FALSE(s.loop.snapshot_ready());
  s.step();
  ASSERT_TRUE(s.loop.snapshot_ready());
  const auto live = s.loop.controller().navigator().learner().counters().macro_classifiers;
  EXPECT_GT(live, 0U);
  EXPECT_EQ(s.loop.snapshot().size(), live);
}

}  // namespace
}  // namespace swarm::firmware_app
