#include "swarm/firmware_app/control_loop.hpp"

#include <poll.h>

#include <algorithm>
#include <cmath>
#include <ctime>

#include "swarm/drivers/bus_error.hpp"
#include "swarm/drivers/heartbeat_frame.hpp"
#include "swarm/drivers/sync_frame.hpp"

namespace swarm::firmware_app {
namespace {

// Frames read per step at most: a flooded bus cannot hold the loop in the
// drain; what is left is read at the next step (counted in rx_backlog_steps).
constexpr int kMaxFramesPerStep = 256;
// A reading this close (m from the rim) is a touch: the robot has no bumper,
// so the navigator's contact comes from the range sensors.
constexpr double kContactRangeM = 0.02;

constexpr std::int64_t to_ns(double seconds) noexcept {
  return static_cast<std::int64_t>(seconds * 1e9);
}

drivers::NodeState node_state(LoopStatus status) noexcept {
  switch (status) {
    case LoopStatus::kIdle:
      return drivers::NodeState::kBooting;
    case LoopStatus::kDriving:
    case LoopStatus::kAtGoal:
      return drivers::NodeState::kOperational;
    case LoopStatus::kSafeStop:
      return drivers::NodeState::kSafeStop;
    case LoopStatus::kFault:
      return drivers::NodeState::kFault;
  }
  return drivers::NodeState::kFault;
}

std::int64_t realtime_now_ns() noexcept {
  timespec t{};
  clock_gettime(CLOCK_REALTIME, &t);
  return static_cast<std::int64_t>(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
}

}  // namespace

const char* fault_name(std::size_t bit) noexcept {
  static constexpr const char* kNames[kFaultKinds] = {
      "sensor_stale", "sensor_missing", "sensor_error", "pose_stale", "bus_error_state",
      "sync_lost",    "port_failed",    "proximity",    "motor_write"};
  return bit < kFaultKinds ? kNames[bit] : "unknown";
}

ControlLoop::ControlLoop(const FirmwareConfig& config, drivers::CanPort& port,
                         core::RobotSwarmLink* link, StatePublisher* state_publisher)
    : config_(config),
      port_(port),
      state_publisher_(state_publisher),
      snapshot_(std::make_unique<OnboardSnapshot>()),
      wakeup_(std::make_unique<LatencyHistogram>()),
      step_time_(std::make_unique<LatencyHistogram>()),
      sensors_(config.sensors.array),
      motor_(config.safety.motor) {
  core::RobotControllerOptions options;
  options.robot = static_cast<std::uint32_t>(config.robot.id) - 1U;
  options.evaluation = config.learner.evaluation;
  options.share_rules = config.learner.share_rules;
  options.sharing = config.learner.sharing;
  controller_ = std::make_unique<OnboardController>(config.learner.navigator, options, link);
}

ControlLoop::~ControlLoop() = default;

OnboardNavigator::Learner& ControlLoop::learner() noexcept {
  return controller_->navigator().learner();
}

double ControlLoop::seconds(std::int64_t now_ns) const noexcept {
  return static_cast<double>(now_ns - origin_ns_) * 1e-9;
}

ControlLoop::Drain ControlLoop::drain_port(std::int64_t now_ns, bool stop_at_sync) noexcept {
  drivers::ReceivedFrame received;
  for (int k = 0; k < kMaxFramesPerStep; ++k) {
    switch (port_.read(received)) {
      case drivers::ReadStatus::kEmpty:
        return Drain::kDone;
      case drivers::ReadStatus::kFailed:
        io_faults_ |= kFaultPortFailed;
        return Drain::kDone;
      case drivers::ReadStatus::kMalformed:
      case drivers::ReadStatus::kErrorFrame:  // the port keeps bus_state() from these
        continue;
      case drivers::ReadStatus::kFrame:
        break;
    }
    ++counters_.frames_read;
    const can_frame& frame = received.frame;
    if ((frame.can_id & CAN_EFF_FLAG) == 0 &&
        (frame.can_id & CAN_SFF_MASK) == drivers::kSyncFrameId) {
      const drivers::SyncDecodeResult sync = drivers::decode_sync(frame);
      if (!sync) {
        ++counters_.bad_sync_frames;
        continue;
      }
      const std::uint64_t missed_before = sync_sequence_.counters().missed;
      if (sync_sequence_.check(sync.sync.tick) != drivers::DecodeError::kNone)
        continue;  // a repeated or stale SYNC is not a step
      counters_.sync_missed += sync_sequence_.counters().missed - missed_before;
      ++counters_.sync_frames;
      // The plant's clock: tick * period. A first SYNC, or one after the
      // plant restarted, starts from its tick.
      const std::int64_t plant_ns =
          static_cast<std::int64_t>(sync.sync.tick) * sync.sync.period_ns();
      last_sync_ns_ = plant_ns;
      sync_seen_ = true;
      if (stop_at_sync) {
        // The wake-up latency of a SYNC step: the frame's receive stamp
        // (CLOCK_REALTIME, as the kernel stamps) to now.
        wakeup_->record(realtime_now_ns() - received.timestamp_ns);
        return Drain::kSync;
      }
      continue;
    }
    (void)sensors_.accept(frame, now_ns);
  }
  ++counters_.rx_backlog_steps;
  return Drain::kDone;
}

std::uint16_t ControlLoop::check_health(std::int64_t now_ns) noexcept {
  std::uint16_t faults = 0;
  sensors_.snapshot(now_ns, scan_, pose_);
  for (std::size_t k = 0; k < scan_.sensor_count; ++k) {
    switch (scan_.health[k]) {
      case drivers::RangeHealth::kOk:
        break;
      case drivers::RangeHealth::kStale:
        faults |= kFaultSensorStale;
        break;
      case drivers::RangeHealth::kMissing:
        faults |= kFaultSensorMissing;
        break;
      case drivers::RangeHealth::kError:
        faults |= kFaultSensorError;
        break;
    }
    if (config_.safety.min_range_m > 0.0 && scan_.health[k] == drivers::RangeHealth::kOk &&
        scan_.distance_m[k] < config_.safety.min_range_m)
      faults |= kFaultProximity;
  }
  if (!pose_.valid)
    faults |= kFaultPoseStale;
  const drivers::BusState bus = port_.bus_state();
  if (bus == drivers::BusState::kErrorPassive || bus == drivers::BusState::kBusOff)
    faults |= kFaultBusErrorState;
  if (sync_lost_)
    faults |= kFaultSyncLost;
  return faults;
}

core::NavigationObservation ControlLoop::observe(std::int64_t now_ns) noexcept {
  core::NavigationObservation o;
  o.rays = std::min<std::size_t>(scan_.sensor_count, core::kMaxNavigationRays);
  double nearest = config_.sensors.array.max_range_m;
  for (std::size_t k = 0; k < o.rays; ++k) {
    o.range[k] = scan_.distance_m[k];
    o.angle[k] = config_.sensors.angles_rad[k];
    nearest = std::min(nearest, o.range[k]);
  }
  o.max_range = config_.sensors.array.max_range_m;
  o.x = pose_.x_m;
  o.y = pose_.y_m;
  o.heading = pose_.heading_rad;
  o.speed = last_command_.v;
  o.goal_x = config_.robot.goal[0];
  o.goal_y = config_.robot.goal[1];
  o.time = seconds(now_ns);
  o.robot_radius = config_.robot.radius_m;
  o.contact = nearest < kContactRangeM;
  o.at_goal = std::hypot(o.goal_x - o.x, o.goal_y - o.y) <= config_.robot.goal_radius_m;
  return o;
}

void ControlLoop::write_frame(const can_frame& frame, bool motor) noexcept {
  const drivers::WriteStatus written = port_.write(frame);
  if (written == drivers::WriteStatus::kSent) {
    if (motor)
      ++counters_.motor_frames;
    return;
  }
  if (written == drivers::WriteStatus::kFailed)
    io_faults_ |= kFaultPortFailed;
  if (motor) {
    ++counters_.motor_write_failures;
    io_faults_ |= kFaultMotorWrite;
  }
}

void ControlLoop::step(std::int64_t now_ns) noexcept {
  const std::int64_t step_start = monotonic_now_ns();
  if (!started_) {
    started_ = true;
    first_step_ns_.store(step_start, std::memory_order_release);
    origin_ns_ = now_ns;
    healthy_since_ns_ = now_ns;
    next_heartbeat_ns_ = now_ns;
    next_state_ns_ = now_ns;
  }
  if (config_.control.clock == ClockSource::kMonotonic)
    (void)drain_port(now_ns, false);
  // The port and motor-write faults of the last step (and of this step's
  // reads) count in this step's check, once.
  faults_ = static_cast<std::uint16_t>(check_health(now_ns) | io_faults_);
  io_faults_ = 0;
  // At start-up nothing has been heard yet: idle, not a fault, for one stale
  // timeout.
  const bool booting = !faulted_ && status_ == LoopStatus::kIdle &&
                       now_ns - origin_ns_ < config_.sensors.array.range_stale_timeout_ns &&
                       (faults_ & ~(kFaultSensorMissing | kFaultPoseStale)) == 0;
  if (faults_ != 0) {
    for (std::size_t bit = 0; bit < kFaultKinds; ++bit) {
      if ((faults_ >> bit) & 1U)
        ++counters_.fault_steps[bit];
    }
    if (!booting && !faulted_) {
      faulted_ = true;
      ++counters_.fault_entries;
    }
    healthy_since_ns_ = now_ns;
  }
  const bool resuming =
      faulted_ && faults_ == 0 && now_ns - healthy_since_ns_ < to_ns(config_.safety.resume_after_s);
  if (faulted_ && faults_ == 0 && !resuming) {
    faulted_ = false;
    ++counters_.resumes;
    controller_->decide_at_next_step();  // the held command is stale
  }

  if (faults_ != 0 || resuming) {
    status_ = booting        ? LoopStatus::kIdle
              : faults_ != 0 ? LoopStatus::kFault
                             : LoopStatus::kSafeStop;
    last_command_ = {};
    ++counters_.safe_stop_steps;
    write_frame(motor_.safe_stop(now_ns), true);
  } else {
    const core::NavigationObservation o = observe(now_ns);
    if (!episode_running_ && !finished_) {
      controller_->start_episode(o);
      episode_running_ = true;
      ++episode_;
    }
    if (episode_running_ && o.at_goal) {
      controller_->finish_episode(o);
      episode_running_ = false;
      finished_ = true;
      ++counters_.episodes_finished;
    }
    if (finished_) {
      status_ = LoopStatus::kAtGoal;
      last_command_ = {};
    } else {
      const std::uint64_t before = controller_->decisions();
      last_command_ = controller_->step(o).command;
      counters_.decisions += controller_->decisions() - before;
      status_ = LoopStatus::kDriving;
    }
    write_frame(motor_.command(last_command_.v, last_command_.omega, now_ns), true);
  }
  publish(now_ns);

  if (snapshot_requested_.load(std::memory_order_acquire)) {
    snapshot_->capture(controller_->navigator().learner());
    ++counters_.snapshots;
    snapshot_requested_.store(false, std::memory_order_relaxed);
    snapshot_ready_.store(true, std::memory_order_release);
  }
  ++counters_.steps;
  steps_published_.store(counters_.steps, std::memory_order_relaxed);
  status_published_.store(static_cast<std::uint8_t>(status_), std::memory_order_relaxed);
  step_time_->record(monotonic_now_ns() - step_start);
}

void ControlLoop::publish(std::int64_t now_ns) noexcept {
  if (now_ns >= next_heartbeat_ns_) {
    next_heartbeat_ns_ = now_ns + to_ns(config_.can.heartbeat_period_s);
    drivers::Heartbeat heartbeat;
    heartbeat.node = config_.can.heartbeat_node;
    heartbeat.state = node_state(status_);
    heartbeat.sequence = heartbeat_sequence_++;
    heartbeat.fault_flags = faults_;
    write_frame(drivers::encode_heartbeat(heartbeat), false);
    ++counters_.heartbeats;
  }
  if (state_publisher_ == nullptr || now_ns < next_state_ns_)
    return;
  next_state_ns_ = now_ns + to_ns(config_.control.state_period_s);
  const auto& learner = controller_->navigator().learner();
  const core::XcsCounters learned = learner.counters();
  LoopState state;
  state.stamp_s = seconds(now_ns);
  state.x_m = pose_.x_m;
  state.y_m = pose_.y_m;
  state.heading_rad = pose_.heading_rad;
  state.speed_mps = last_command_.v;
  state.turn_rate_radps = last_command_.omega;
  state.status = status_;
  state.fault_flags = faults_;
  state.episode = episode_;
  state.learning_steps = learner.time();
  state.macro_classifiers = static_cast<std::uint32_t>(learned.macro_classifiers);
  state.micro_classifiers = static_cast<std::uint32_t>(learned.micro_classifiers);
  state.loop_steps = counters_.steps;
  state.loop_overruns = overruns_;
  state.loop_wakeup_p99_us = static_cast<double>(wakeup_->quantile_ns(0.99)) * 1e-3;
  state_publisher_->publish_state(state);
  ++counters_.states_published;
}

void ControlLoop::run(const std::atomic<bool>& stop, std::uint64_t max_steps) noexcept {
  if (config_.control.clock == ClockSource::kMonotonic) {
    run_monotonic(stop, max_steps);
  } else {
    run_sync(stop, max_steps);
  }
}

void ControlLoop::run_monotonic(const std::atomic<bool>& stop, std::uint64_t max_steps) noexcept {
  const auto period_ns = static_cast<std::int64_t>(1e9 / config_.control.rate_hz);
  PeriodicWakeup wakeup(period_ns, monotonic_now_ns() + period_ns);
  std::uint64_t steps = 0;
  while (!stop.load(std::memory_order_relaxed) && (max_steps == 0 || steps < max_steps)) {
    wakeup_->record(wakeup.wait());
    step(wakeup.next_deadline_ns());
    wakeup.step_done(monotonic_now_ns());
    overruns_ = wakeup.overruns();
    skipped_deadlines_ = wakeup.skipped_deadlines();
    ++steps;
  }
}

void ControlLoop::run_sync(const std::atomic<bool>& stop, std::uint64_t max_steps) noexcept {
  const int timeout_ms = std::max(1, static_cast<int>(config_.control.sync_timeout_s * 1000.0));
  // The stop flag is looked at at least this often while waiting.
  constexpr int kStopCheckMs = 50;
  std::uint64_t steps = 0;
  std::int64_t waited_ms = 0;
  while (!stop.load(std::memory_order_relaxed) && (max_steps == 0 || steps < max_steps)) {
    // Read everything up to the next SYNC; the frames before it are this
    // step's readings, stamped with the last SYNC's time.
    if (drain_port(last_sync_ns_, true) == Drain::kSync) {
      waited_ms = 0;
      sync_lost_ = false;
      step(last_sync_ns_);
      ++steps;
      continue;
    }
    pollfd fd{port_.poll_fd(), POLLIN, 0};
    const int ready = ::poll(&fd, 1, std::min(kStopCheckMs, timeout_ms));
    if (ready > 0)
      continue;
    waited_ms += std::min(kStopCheckMs, timeout_ms);
    if (waited_ms >= timeout_ms) {
      // The plant went quiet: stop the robot (once per timeout), and say so.
      waited_ms = 0;
      ++counters_.sync_timeouts;
      if (sync_seen_ || started_) {
        sync_lost_ = true;
        step(last_sync_ns_);
        ++steps;
      }
    }
  }
}

void ControlLoop::request_snapshot() noexcept {
  snapshot_ready_.store(false, std::memory_order_relaxed);
  snapshot_requested_.store(true, std::memory_order_release);
}

bool ControlLoop::snapshot_ready() const noexcept {
  return snapshot_ready_.load(std::memory_order_acquire);
}

void ControlLoop::capture_snapshot_now() noexcept {
  snapshot_->capture(controller_->navigator().learner());
  ++counters_.snapshots;
  snapshot_requested_.store(false, std::memory_order_relaxed);
  snapshot_ready_.store(true, std::memory_order_release);
}

}  // namespace swarm::firmware_app
