// The control loop of the onboard program: drivers -> core robot controller
// -> drivers, at the control rate, with the safety supervisor around it.
// Everything is allocated in the constructor; step() and run() allocate
// nothing, make no DDS, file or console call, take no lock and throw
// nothing (tests/firmware_app/control_loop_test.cpp counts the control
// thread's heap operations over 10,000 steps).
//
// One step:
//   1. drain the CAN port: range and pose frames into the RangeSensorArray,
//      error frames into the bus state, an episode goal frame (0x190) starts
//      the next episode with its goal, SYNC ends the drain in lock-step;
//   2. safety: a stale, missing or failed sensor, a stale pose, the bus
//      error-passive or bus-off, a failed port, lost SYNC (lock-step) or an
//      obstacle nearer than safety.min_range_m is a fault: the robot
//      commands a safe stop every step and reports the fault (heartbeat
//      fault flags, status FAULT in swarm/state); after the last fault it
//      stays stopped (status SAFE_STOP) until it has been healthy for
//      safety.resume_after_s, then decides anew;
//   3. otherwise the core robot controller decides (or holds), and the
//      motor driver clamps the command to the configured speed and
//      acceleration limits and writes the motor frame;
//   4. the heartbeat frame, swarm/state (through the StatePublisher, i.e.
//      the transport's queue), and a population snapshot when the main
//      thread asked for one.
//
// Clock: kMonotonic wakes on absolute CLOCK_MONOTONIC deadlines; kSync
// steps once per SYNC frame, and the loop's time is the plant's (tick *
// period), so that HIL runs lock-step and faster than real time. Frames are
// stamped with the time of the step that reads them.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>

#include "swarm/core/robot_controller.hpp"
#include "swarm/drivers/can_port.hpp"
#include "swarm/drivers/motor_driver.hpp"
#include "swarm/drivers/pose_frame.hpp"
#include "swarm/drivers/range_sensor_array.hpp"
#include "swarm/drivers/sequence_check.hpp"
#include "swarm/firmware_app/firmware_config.hpp"
#include "swarm/firmware_app/loop_timing.hpp"
#include "swarm/firmware_app/population_snapshot.hpp"

namespace swarm::firmware_app {

using OnboardNavigator = FirmwareNavigator;
using OnboardController = core::RobotController<OnboardNavigator>;
using OnboardSnapshot = PopulationSnapshot<OnboardNavigator::Learner>;
using OnboardMap = core::GuidanceMap<>;
using OnboardKeptMap = core::KeptMap<OnboardMap::kSide>;

// Fault flags (the heartbeat's fault_flags and swarm/state's status).
enum FaultFlag : std::uint16_t {
  kFaultSensorStale = 1U << 0U,
  kFaultSensorMissing = 1U << 1U,
  kFaultSensorError = 1U << 2U,
  kFaultPoseStale = 1U << 3U,
  kFaultBusErrorState = 1U << 4U,  // error-passive or bus-off
  kFaultSyncLost = 1U << 5U,
  kFaultPortFailed = 1U << 6U,
  kFaultProximity = 1U << 7U,
  kFaultMotorWrite = 1U << 8U,  // the motor frame could not be written
};
inline constexpr std::size_t kFaultKinds = 9;
// "sensor_stale", ... for flag bit k.
const char* fault_name(std::size_t bit) noexcept;

enum class LoopStatus : std::uint8_t { kIdle, kDriving, kAtGoal, kSafeStop, kFault };

// What the loop publishes in swarm/state.
struct LoopState {
  double stamp_s = 0.0;
  double x_m = 0.0, y_m = 0.0, heading_rad = 0.0;
  double speed_mps = 0.0;
  double turn_rate_radps = 0.0;
  LoopStatus status = LoopStatus::kIdle;
  std::uint16_t fault_flags = 0;
  std::uint32_t episode = 0;
  std::uint64_t learning_steps = 0;
  std::uint32_t macro_classifiers = 0;
  std::uint32_t micro_classifiers = 0;
  std::uint64_t loop_steps = 0;
  std::uint64_t loop_overruns = 0;
  double loop_wakeup_p99_us = 0.0;
};

class StatePublisher {
 public:
  virtual ~StatePublisher() = default;
  // From the control loop: noexcept, non-blocking, allocation-free.
  virtual void publish_state(const LoopState& state) noexcept = 0;
};

struct LoopCounters {
  std::uint64_t steps = 0;
  std::uint64_t decisions = 0;
  // Evaluation: decisions at which commit_motion or stall_recovery chose
  // instead of the learner (core NavigatorSettings).
  std::uint64_t committed_motions = 0;
  std::uint64_t stall_recoveries = 0;
  // learner.crossing_gate: decisions at which the gate chose instead of the
  // learner.
  std::uint64_t gated_decisions = 0;
  std::uint64_t frames_read = 0;
  std::uint64_t sync_frames = 0;
  std::uint64_t sync_missed = 0;            // ticks skipped by the plant's SYNC sequence
  std::uint64_t sync_timeouts = 0;          // times SYNC was lost (none for sync_timeout_s)
  std::uint64_t sync_recoveries = 0;        // times SYNC came back after a loss
  std::uint64_t sync_buffer_overflows = 0;  // frames before a SYNC beyond the buffer
  std::uint64_t bad_sync_frames = 0;        // SYNC id, malformed
  std::uint64_t rx_backlog_steps = 0;       // steps that left frames unread (read limit)
  std::uint64_t motor_frames = 0;
  std::uint64_t motor_write_failures = 0;
  std::uint64_t heartbeats = 0;
  std::uint64_t states_published = 0;
  std::uint64_t safe_stop_steps = 0;                     // steps that commanded a safe stop
  std::uint64_t fault_entries = 0;                       // healthy -> fault transitions
  std::uint64_t resumes = 0;                             // safe stop -> driving transitions
  std::array<std::uint64_t, kFaultKinds> fault_steps{};  // steps with each flag set
  std::uint64_t episodes_finished = 0;                   // reached the goal
  std::uint64_t episodes_interrupted = 0;                // a goal frame started the next one first
  std::uint64_t goal_frames = 0;                         // episode goal frames (0x190) taken
  std::uint64_t bad_goal_frames = 0;
  std::uint64_t snapshots = 0;
};

class ControlLoop {
 public:
  // Precondition: `config` validated (load_firmware_config). `port`,
  // `link` (null: no swarm) and `state_publisher` (null: none) outlive the
  // loop. Allocates the controller, the population snapshot and the
  // histograms.
  ControlLoop(const FirmwareConfig& config, drivers::CanPort& port, core::RobotSwarmLink* link,
              StatePublisher* state_publisher);
  ~ControlLoop();
  ControlLoop(const ControlLoop&) = delete;
  ControlLoop& operator=(const ControlLoop&) = delete;

  // Start-up, before the loop runs: the learner (to load a population into)
  // and the robot's map (to load a saved map into, core/map_codec.hpp).
  OnboardNavigator::Learner& learner() noexcept;
  OnboardMap& guidance_map() noexcept;

  // One step at `now_ns` on the loop's clock (monotonic, or the plant's in
  // lock-step). `sync` is the SYNC frame that triggered it (lock-step) or
  // null.
  void step(std::int64_t now_ns) noexcept;

  // The control thread's body, after its real-time set-up: steps until
  // `stop` is set or `max_steps` steps ran (0: no limit), then commands a
  // safe stop and says so in a heartbeat. kMonotonic wakes on absolute
  // deadlines; kSync waits for SYNC frames (poll on the port); once the
  // plant has sent SYNC, none for control.sync_timeout_s is a fault
  // (kFaultSyncLost) and the loop steps at the nominal rate on the wall
  // clock (safe stop, heartbeat, swarm/state) until SYNC returns.
  void run(const std::atomic<bool>& stop, std::uint64_t max_steps = 0) noexcept;

  // Main thread: ask for a snapshot of the population; the loop takes it at
  // the end of its next step. snapshot_ready() then turns true and the
  // snapshot may be read until release_snapshot(). A request the loop has
  // not answered in time is withdrawn with withdraw_snapshot_request():
  // false when the loop is capturing right now (wait for snapshot_ready()).
  void request_snapshot() noexcept;
  [[nodiscard]] bool snapshot_ready() const noexcept;
  bool withdraw_snapshot_request() noexcept;
  void release_snapshot() noexcept;
  // With the loop stopped (run() returned, or never started): take it now.
  void capture_snapshot_now() noexcept;
  [[nodiscard]] const OnboardSnapshot& snapshot() const noexcept { return *snapshot_; }
  // What the robot's map keeps, taken with the same snapshot.
  [[nodiscard]] const OnboardKeptMap& map_snapshot() const noexcept { return *map_snapshot_; }

  // Read these after run() returned (or from the thread that steps).
  [[nodiscard]] const LoopCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] const LatencyHistogram& wakeup_latency() const noexcept { return *wakeup_; }
  [[nodiscard]] const LatencyHistogram& step_time() const noexcept { return *step_time_; }
  [[nodiscard]] std::uint64_t overruns() const noexcept { return overruns_; }
  // Deadlines skipped after overruns (kMonotonic).
  [[nodiscard]] std::uint64_t skipped_deadlines() const noexcept { return skipped_deadlines_; }
  [[nodiscard]] LoopStatus status() const noexcept { return status_; }
  [[nodiscard]] std::uint16_t fault_flags() const noexcept { return faults_; }
  [[nodiscard]] const OnboardController& controller() const noexcept { return *controller_; }
  [[nodiscard]] const drivers::RangeSensorArray& sensors() const noexcept { return sensors_; }
  [[nodiscard]] const drivers::MotorDriver& motor() const noexcept { return motor_; }
  // Any thread, at any time (relaxed): for the main thread's supervision.
  [[nodiscard]] std::uint64_t steps_so_far() const noexcept {
    return steps_published_.load(std::memory_order_relaxed);
  }
  // CLOCK_MONOTONIC ns at which the first step started; 0 before.
  [[nodiscard]] std::int64_t first_step_at_ns() const noexcept {
    return first_step_ns_.load(std::memory_order_acquire);
  }
  [[nodiscard]] std::uint16_t faults_so_far() const noexcept {
    return faults_published_.load(std::memory_order_relaxed);
  }
  [[nodiscard]] LoopStatus status_so_far() const noexcept {
    return static_cast<LoopStatus>(status_published_.load(std::memory_order_relaxed));
  }

 private:
  enum class Drain : std::uint8_t { kDone, kSync };
  Drain drain_port(std::int64_t now_ns, bool stop_at_sync) noexcept;
  std::uint16_t check_health(std::int64_t now_ns) noexcept;
  core::NavigationObservation observe(std::int64_t now_ns) noexcept;
  void write_frame(const can_frame& frame, bool motor) noexcept;
  void accept_frame(const can_frame& frame, std::int64_t now_ns) noexcept;
  void publish(std::int64_t now_ns) noexcept;
  void run_monotonic(const std::atomic<bool>& stop, std::uint64_t max_steps) noexcept;
  void run_sync(const std::atomic<bool>& stop, std::uint64_t max_steps) noexcept;
  void stop_motors() noexcept;
  void take_requested_snapshot() noexcept;
  [[nodiscard]] double seconds(std::int64_t now_ns) const noexcept;

  FirmwareConfig config_;
  drivers::CanPort& port_;
  core::RobotSwarmLink* link_;
  StatePublisher* state_publisher_;
  std::unique_ptr<OnboardController> controller_;
  std::unique_ptr<OnboardSnapshot> snapshot_;
  std::unique_ptr<OnboardKeptMap> map_snapshot_;
  // The goal: robot.goal until an episode goal frame names another.
  double goal_x_;
  double goal_y_;
  drivers::EpisodeGoal pending_goal_{};
  std::uint16_t goal_episode_ = 0;
  bool goal_episode_known_ = false;
  bool new_episode_pending_ = false;
  std::unique_ptr<LatencyHistogram> wakeup_;
  std::unique_ptr<LatencyHistogram> step_time_;
  drivers::RangeSensorArray sensors_;
  drivers::MotorDriver motor_;
  drivers::SequenceCheck<std::uint32_t> sync_sequence_;
  drivers::RangeScan scan_{};
  drivers::Pose pose_{};
  LoopCounters counters_{};
  std::uint64_t overruns_ = 0;
  std::uint64_t skipped_deadlines_ = 0;

  bool started_ = false;        // the first step ran (time origin set)
  std::int64_t origin_ns_ = 0;  // the loop's time 0
  bool episode_running_ = false;
  bool finished_ = false;  // at the goal, episode over
  LoopStatus status_ = LoopStatus::kIdle;
  std::uint16_t faults_ = 0;
  std::uint16_t io_faults_ = 0;  // port and motor-write faults for the next check
  bool faulted_ = false;         // a fault since the last resume
  std::int64_t healthy_since_ns_ = 0;
  // Lock-step: the loop's clock (see drain_port), the plant's period, the
  // wall time of the last SYNC, and the frames read before the next SYNC.
  std::int64_t sync_time_ns_ = 0;
  std::int64_t sync_period_ns_ = 10'000'000;
  std::int64_t last_sync_wall_ns_ = 0;
  bool sync_seen_ = false;
  bool sync_lost_ = false;
  std::array<can_frame, 256> pending_{};
  std::size_t pending_count_ = 0;
  std::uint8_t heartbeat_sequence_ = 0;
  std::int64_t next_heartbeat_ns_ = 0;
  std::int64_t next_state_ns_ = 0;
  core::VelocityCommand last_command_{};
  std::uint32_t episode_ = 0;

  enum : std::uint8_t { kSnapshotIdle, kSnapshotRequested, kSnapshotCapturing, kSnapshotReady };
  std::atomic<std::uint8_t> snapshot_state_{kSnapshotIdle};
  std::atomic<std::uint16_t> faults_published_{0};
  std::atomic<std::uint64_t> steps_published_{0};
  std::atomic<std::int64_t> first_step_ns_{0};
  std::atomic<std::uint8_t> status_published_{0};
};

}  // namespace swarm::firmware_app
