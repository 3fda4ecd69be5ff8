// The control loop against a plant on a simulated CAN bus: lock-step and
// periodic runs, the control thread's heap operations over 10,000 steps,
// safety (stale and missing sensors, stale pose, bus-off, lost SYNC), the
// motor limits and the population snapshot.
#include "swarm/firmware_app/control_loop.hpp"

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "allocation_counter.hpp"
#include "sim_plant.hpp"
#include "swarm/drivers/bus_error.hpp"
#include "swarm/drivers/heartbeat_frame.hpp"
#include "swarm/drivers/pose_frame.hpp"
#include "swarm/drivers/sim_can_bus.hpp"
#include "swarm/drivers/socketcan_port.hpp"

namespace swarm::firmware_app {
namespace {

constexpr std::int64_t kMs = 1'000'000;

class RecordingLink final : public core::RobotSwarmLink {
 public:
  void publish_rules(std::span<const core::SharedRuleRecord> rules) noexcept override {
    rules_published += rules.size();
  }
  std::size_t take_rules(std::span<core::SharedRuleRecord>) noexcept override {
    ++rule_reads;
    return 0;
  }
  void publish_estimate(const core::SwarmEstimate&) noexcept override { ++estimates; }
  void hear_estimates(core::SwarmFeasibility&, double) noexcept override {}
  std::size_t rules_published = 0;
  std::size_t rule_reads = 0;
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
  std::size_t snapshots = 0;
  for (std::uint32_t tick = 1; tick <= kSteps; ++tick) {
    // As the main thread does at each save interval: ask for a snapshot,
    // which the control thread takes at the end of a step.
    if (tick % 1000 == 500)
      loop.request_snapshot();
    plant.send_readings();
    plant.send_sync(tick);
    const auto command = plant.next_motor();
    ASSERT_TRUE(command) << "no motor command for tick " << tick;
    driving += command->mode == drivers::MotorMode::kDrive ? 1U : 0U;
    if (tick % 1000 == 510) {
      EXPECT_TRUE(loop.snapshot_ready()) << tick;
      snapshots += loop.snapshot_ready() ? 1U : 0U;
    }
  }
  control.join();
  EXPECT_EQ(snapshots, 10U);
  EXPECT_EQ(loop.counters().snapshots, 10U);

  EXPECT_EQ(control_thread_heap_operations.load(), 0);
  EXPECT_EQ(loop.counters().steps, kSteps);
  EXPECT_EQ(loop.counters().sync_frames, kSteps);
  // One motor frame per step, and the stop when the loop ends.
  EXPECT_EQ(loop.counters().motor_frames, kSteps + 1);
  EXPECT_EQ(loop.counters().fault_entries, 0U);
  EXPECT_EQ(driving, kSteps);
  EXPECT_EQ(loop.status(), LoopStatus::kSafeStop);
  const auto last = plant.next_motor();
  ASSERT_TRUE(last);
  EXPECT_EQ(last->mode, drivers::MotorMode::kSafeStop);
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
  EXPECT_EQ(loop.status(), LoopStatus::kSafeStop);  // stopped when the loop ended
  EXPECT_GT(loop.counters().decisions, 0U);
}

// Drives step() by hand on a clock of its own (monotonic mode reads the
// port at each step).
class SteppedLoop {
 public:
  SteppedLoop(ControlLoopTest&, const FirmwareConfig& config, drivers::CanPort& port,
              testing::Plant& plant, core::RobotSwarmLink* link = nullptr)
      : plant_(plant), loop(config, port, link, nullptr) {}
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

// A robot held in a safe stop is still in the swarm: it takes in the rules
// the others publish at each decision period (0.5 s), as it does at its
// goal, so that a bounded link's queue does not overflow meanwhile.
TEST_F(ControlLoopTest, ASafeStoppedRobotStillTakesInTheSwarmsRules) {
  const FirmwareConfig config = test_config(bus_, ClockSource::kMonotonic);
  auto port = open_robot_port(config);
  testing::Plant plant(bus_);
  RecordingLink link;
  SteppedLoop s(*this, config, *port, plant, &link);
  for (int k = 0; k < 50; ++k)
    s.step();
  ASSERT_EQ(s.loop.status(), LoopStatus::kDriving);
  const std::size_t published = link.rules_published;
  const std::size_t reads = link.rule_reads;
  for (int k = 0; k < 250; ++k)  // sensor 5 quiet for 2.5 s: stale after 0.2 s
    s.step(true, 5);
  ASSERT_EQ(s.loop.status(), LoopStatus::kFault);
  // 2.3 s stopped: a read at each of 4-5 decision periods, no publication.
  EXPECT_GE(link.rule_reads - reads, 4U);
  EXPECT_LE(link.rule_reads - reads, 6U);
  EXPECT_EQ(link.rules_published, published);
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

TEST_F(ControlLoopTest, ABusOffBurstOverBeforeTheNextStepIsStillAFault) {
  const FirmwareConfig config = test_config(bus_, ClockSource::kMonotonic);
  auto port = open_robot_port(config);
  testing::Plant plant(bus_);
  SteppedLoop s(*this, config, *port, plant);
  for (int k = 0; k < 30; ++k)
    s.step();
  ASSERT_EQ(s.loop.counters().fault_entries, 0U);
  auto* sim = dynamic_cast<drivers::SimCanPort*>(plant.port.get());
  ASSERT_NE(sim, nullptr);
  // Bus-off for 20 ms while the loop does not step (a lock-step loop hears
  // no SYNC then): by its next step the controller has restarted.
  ASSERT_EQ(sim->inject_bus_off(20 * kMs, "robot"), 1U);
  std::this_thread::sleep_for(std::chrono::milliseconds(60));
  plant.send_readings();
  s.now_ns += 10 * kMs;
  s.loop.step(s.now_ns);
  EXPECT_EQ(port->bus_state(), drivers::BusState::kErrorActive);
  EXPECT_EQ(s.loop.status(), LoopStatus::kFault);
  EXPECT_EQ(s.loop.counters().fault_entries, 1U);
  EXPECT_GE(s.loop.counters().fault_steps[4], 1U);  // bit 4: bus_error_state
  drivers::ReceivedFrame stale;
  while (plant.port->read(stale) == drivers::ReadStatus::kFrame) {
  }
  int driving = 0;
  for (int k = 0; k < 80; ++k)
    driving += s.step().mode == drivers::MotorMode::kDrive ? 1 : 0;
  EXPECT_GE(driving, 20);
  EXPECT_GE(s.loop.counters().resumes, 1U);
}

TEST_F(ControlLoopTest, TheBootGraceKeepsALoopThatHeardNothingIdleNotFaulted) {
  FirmwareConfig config = test_config(bus_, ClockSource::kMonotonic);
  config.safety.boot_grace_s = 1.0;
  auto port = open_robot_port(config);
  testing::Plant plant(bus_);
  SteppedLoop s(*this, config, *port, plant);
  for (int k = 0; k < 60; ++k)  // 0.6 s of nothing: longer than the stale timeouts
    EXPECT_EQ(s.step(false).mode, drivers::MotorMode::kSafeStop);
  EXPECT_EQ(s.loop.status(), LoopStatus::kIdle);
  EXPECT_EQ(s.loop.counters().fault_entries, 0U);
  int driving = 0;
  for (int k = 0; k < 20; ++k)  // the plant comes up: it drives, no fault on the way
    driving += s.step().mode == drivers::MotorMode::kDrive ? 1 : 0;
  EXPECT_GE(driving, 15);
  EXPECT_EQ(s.loop.counters().fault_entries, 0U);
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

TEST_F(ControlLoopTest, LostSyncStopsTheRobotAndKeepsReportingUntilItReturns) {
  const FirmwareConfig config = test_config(bus_, ClockSource::kSync);
  auto port = open_robot_port(config);
  testing::Plant plant(bus_);
  ControlLoop loop(config, *port, nullptr, nullptr);
  std::atomic<bool> stop{false};
  std::thread control([&] { loop.run(stop); });
  std::uint32_t tick = 0;
  for (int k = 0; k < 20; ++k) {
    plant.send_readings();
    plant.send_sync(++tick);
    ASSERT_TRUE(plant.next_motor());
  }
  // The plant goes quiet, but keeps sending sensor frames (other traffic
  // must not hide the loss): after sync_timeout_s (0.2 s) the loop stops
  // the robot and goes on stepping on the wall clock, heartbeat included.
  std::size_t safe_stops = 0;
  std::size_t fault_heartbeats = 0;
  const auto quiet_until = std::chrono::steady_clock::now() + std::chrono::milliseconds(600);
  drivers::ReceivedFrame received;
  while (std::chrono::steady_clock::now() < quiet_until) {
    plant.send_readings();
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    while (plant.port->read(received) == drivers::ReadStatus::kFrame) {
      if (const auto m = drivers::decode_motor(received.frame))
        safe_stops += m.command.mode == drivers::MotorMode::kSafeStop ? 1U : 0U;
      if (const auto h = drivers::decode_heartbeat(received.frame))
        fault_heartbeats += h.heartbeat.state == drivers::NodeState::kFault ? 1U : 0U;
    }
  }
  EXPECT_GE(safe_stops, 10U);       // at the nominal 100 Hz for about 0.4 s
  EXPECT_GE(fault_heartbeats, 2U);  // every 0.1 s
  EXPECT_EQ(loop.status_so_far(), LoopStatus::kFault);
  EXPECT_TRUE(loop.faults_so_far() & kFaultSyncLost);
  // SYNC returns: stopped for resume_after_s (10 ticks), then driving.
  int driving_from = -1;
  for (int k = 0; k < 30; ++k) {
    plant.send_readings();
    plant.send_sync(++tick);
    const auto m = plant.next_motor();
    ASSERT_TRUE(m);
    if (m->mode == drivers::MotorMode::kDrive && driving_from < 0)
      driving_from = k;
  }
  EXPECT_GE(driving_from, 9);
  EXPECT_LE(driving_from, 12);
  stop = true;
  control.join();
  EXPECT_EQ(loop.counters().sync_timeouts, 1U);
  EXPECT_EQ(loop.counters().sync_recoveries, 1U);
  EXPECT_GE(loop.counters().fault_steps[5], 10U);  // sync_lost
  EXPECT_STREQ(fault_name(5), "sync_lost");
}

TEST_F(ControlLoopTest, LockStepJoinsARunningPlantAndSurvivesItsRestart) {
  FirmwareConfig config = test_config(bus_, ClockSource::kSync);
  config.control.sync_timeout_s = 2.0;
  auto port = open_robot_port(config);
  testing::Plant plant(bus_);
  ControlLoop loop(config, *port, nullptr, nullptr);
  std::atomic<bool> stop{false};
  std::thread control([&] { loop.run(stop); });
  // The plant is 100 s into its run when the robot joins: the readings
  // before each SYNC belong to that SYNC's step, so nothing is stale.
  const auto drive = [&](std::uint32_t first, int ticks) {
    for (int k = 0; k < ticks; ++k) {
      plant.send_readings();
      plant.send_sync(first + static_cast<std::uint32_t>(k));
      const auto m = plant.next_motor(0.01, std::chrono::milliseconds(100));
      // A restarted plant's first ticks are taken for stale ones (the
      // sequence check needs a few to accept the restart): no step, no command.
      if (m) {
        EXPECT_EQ(m->mode, drivers::MotorMode::kDrive) << "tick " << first << " + " << k;
      }
    }
  };
  drive(10'000, 50);
  // The plant restarts from tick 1: the loop's clock does not go back.
  drive(1, 50);
  stop = true;
  control.join();
  EXPECT_EQ(loop.counters().fault_entries, 0U);
  EXPECT_GE(loop.counters().steps, 95U);
  EXPECT_EQ(loop.counters().sync_timeouts, 0U);
}

TEST_F(ControlLoopTest, AnEpisodeGoalFrameStartsTheNextEpisode) {
  FirmwareConfig config = test_config(bus_, ClockSource::kSync);
  config.robot.goal = {0.1, 0.0};  // reached at once: the robot stands at (0, 0)
  auto port = open_robot_port(config);
  testing::Plant plant(bus_);
  ControlLoop loop(config, *port, nullptr, nullptr);
  std::atomic<bool> stop{false};
  std::thread control([&] { loop.run(stop); });
  std::uint32_t tick = 0;
  // Steps `ticks` times, sending `before_sync` first at the first step;
  // returns the modes of the motor commands.
  const auto drive = [&](int ticks, std::optional<can_frame> before_sync = std::nullopt) {
    std::vector<drivers::MotorMode> modes;
    for (int k = 0; k < ticks; ++k) {
      plant.send_readings();
      if (before_sync && k == 0)
        testing::Plant::expect_sent(plant.port->write(*before_sync));
      plant.send_sync(++tick);
      const auto m = plant.next_motor(0.0);  // the plant keeps the robot where it is
      EXPECT_TRUE(m);
      modes.push_back(m ? m->mode : drivers::MotorMode::kSafeStop);
    }
    return modes;
  };
  drive(20);
  EXPECT_EQ(loop.status_so_far(), LoopStatus::kAtGoal);
  // Episode 7 with a far goal: the robot drives again.
  drive(20, drivers::encode_goal({50.0, 0.0, 7}));
  EXPECT_EQ(loop.status_so_far(), LoopStatus::kDriving);
  // The same frame again changes nothing; episode 8 interrupts episode 7.
  drive(5, drivers::encode_goal({50.0, 0.0, 7}));
  drive(5, drivers::encode_goal({0.0, 0.2, 8}));
  EXPECT_EQ(loop.status_so_far(), LoopStatus::kAtGoal);
  stop = true;
  control.join();
  EXPECT_EQ(loop.counters().goal_frames, 3U);
  EXPECT_EQ(loop.counters().episodes_finished, 2U);     // the first and episode 8 at its goal
  EXPECT_EQ(loop.counters().episodes_interrupted, 1U);  // episode 7
  EXPECT_EQ(loop.counters().fault_entries, 0U);
}

TEST_F(ControlLoopTest, AWithdrawnSnapshotRequestIsNotCaptured) {
  const FirmwareConfig config = test_config(bus_, ClockSource::kMonotonic);
  auto port = open_robot_port(config);
  testing::Plant plant(bus_);
  SteppedLoop s(*this, config, *port, plant);
  s.loop.request_snapshot();
  EXPECT_TRUE(s.loop.withdraw_snapshot_request());
  s.step();
  EXPECT_FALSE(s.loop.snapshot_ready());
  EXPECT_EQ(s.loop.counters().snapshots, 0U);
  // Ready, released, requested again: one capture per request.
  s.loop.request_snapshot();
  s.step();
  ASSERT_TRUE(s.loop.snapshot_ready());
  EXPECT_FALSE(s.loop.withdraw_snapshot_request());  // already answered: read it
  s.loop.release_snapshot();
  EXPECT_FALSE(s.loop.snapshot_ready());
  s.step();
  EXPECT_EQ(s.loop.counters().snapshots, 1U);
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

// The same loop over the SocketCAN port (what a robot's can0 gives), here on
// a SOCK_SEQPACKET socketpair standing in for the kernel's CAN_RAW socket:
// it drives, and the kernel's bus-off and restarted error frames stop and
// release it.
TEST(ControlLoopOverSocketCan, DrivesAndSafeStopsOnTheKernelsBusOffErrorFrame) {
  std::array<int, 2> fds{};
  ASSERT_EQ(::socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_NONBLOCK | SOCK_CLOEXEC, 0, fds.data()), 0);
  auto port = drivers::SocketCanPort::adopt(fds[0], "can0");
  ASSERT_NE(port, nullptr);
  FirmwareConfig config = test_config("unused", ClockSource::kMonotonic);
  config.can.port = "socketcan:can0";
  ControlLoop loop(config, *port, nullptr, nullptr);
  std::array<std::uint8_t, testing::kPlantSensors> sequence{};
  const auto send = [&](const can_frame& frame) {
    ASSERT_EQ(::write(fds[1], &frame, sizeof frame), static_cast<ssize_t>(sizeof frame));
  };
  // One 10 ms step; returns the mode of the motor frame the loop wrote.
  std::int64_t now = 1'000 * kMs;
  const auto step = [&]() -> std::optional<drivers::MotorMode> {
    for (std::uint8_t k = 0; k < testing::kPlantSensors; ++k)
      send(drivers::encode_range({k, 1500, drivers::RangeStatus::kOk, sequence[k]++}));
    send(drivers::encode_pose({0.0, 0.0, 0.0}));
    now += 10 * kMs;
    loop.step(now);
    std::optional<drivers::MotorMode> mode;
    can_frame frame{};
    while (::read(fds[1], &frame, sizeof frame) == static_cast<ssize_t>(sizeof frame)) {
      const drivers::MotorDecodeResult m = drivers::decode_motor(frame);
      if (m)
        mode = m.command.mode;
    }
    return mode;
  };
  for (int k = 0; k < 20; ++k)
    EXPECT_EQ(step(), drivers::MotorMode::kDrive);
  send(drivers::make_bus_off_frame());
  EXPECT_EQ(step(), drivers::MotorMode::kSafeStop);
  EXPECT_EQ(loop.status(), LoopStatus::kFault);
  EXPECT_TRUE(loop.fault_flags() & kFaultBusErrorState);
  send(drivers::make_restarted_frame());
  int driving = 0;
  for (int k = 0; k < 30; ++k)
    driving += step() == drivers::MotorMode::kDrive ? 1 : 0;
  EXPECT_GE(driving, 15);
  EXPECT_EQ(loop.status(), LoopStatus::kDriving);
  ::close(fds[1]);
}

}  // namespace
}  // namespace swarm::firmware_app
