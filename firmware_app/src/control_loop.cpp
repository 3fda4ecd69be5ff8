#include "swarm/firmware_app/control_loop.hpp"

#include <poll.h>

#include <algorithm>
#include <cmath>
#include <ctime>

#include "swarm/drivers/bus_error.hpp"
#include "swarm/drivers/frame_id.hpp"
#include "swarm/drivers/heartbeat_frame.hpp"
#include "swarm/drivers/pose_frame.hpp"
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
      link_(link),
      state_publisher_(state_publisher),
      snapshot_(std::make_unique<OnboardSnapshot>()),
      map_snapshot_(std::make_unique<OnboardKeptMap>()),
      goal_x_(config.robot.goal[0]),
      goal_y_(config.robot.goal[1]),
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

OnboardMap& ControlLoop::guidance_map() noexcept {
  return controller_->navigator().guidance_map();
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
        continue;
      case drivers::ReadStatus::kErrorFrame:
        // The port keeps bus_state() from these. A bus-off or error-passive
        // report is a fault of this step even if the controller is back by
        // the time the loop looks (a burst shorter than a step, or a
        // lock-step loop that heard no SYNC while it lasted).
        if (received.error.is_bus_off_or_error_passive())
          io_faults_ |= kFaultBusErrorState;
        continue;
      case drivers::ReadStatus::kFrame:
        break;
    }
    ++counters_.frames_read;
    const can_frame& frame = received.frame;
    if (drivers::has_standard_id(frame, drivers::kSyncFrameId)) {
      const drivers::SyncDecodeResult sync = drivers::decode_sync(frame);
      if (!sync) {
        ++counters_.bad_sync_frames;
        continue;
      }
      const drivers::SequenceCounters before = sync_sequence_.counters();
      if (sync_sequence_.check(sync.sync.tick) != drivers::DecodeError::kNone)
        continue;  // a repeated or stale SYNC is not a step
      const drivers::SequenceCounters& after = sync_sequence_.counters();
      const std::uint64_t missed = after.missed - before.missed;
      counters_.sync_missed += missed;
      ++counters_.sync_frames;
      sync_period_ns_ = sync.sync.period_ns();
      // The loop's clock in lock-step: the plant's time at the first SYNC
      // (tick * period), then one period per tick, the skipped ones
      // included. A plant that restarts (its ticks jump back; the sequence
      // check resyncs) moves it on by one period: the clock never goes back.
      if (!sync_seen_) {
        sync_time_ns_ = static_cast<std::int64_t>(sync.sync.tick) * sync_period_ns_;
      } else if (after.resyncs != before.resyncs) {
        sync_time_ns_ += sync_period_ns_;
      } else {
        sync_time_ns_ += static_cast<std::int64_t>(missed + 1) * sync_period_ns_;
      }
      sync_seen_ = true;
      last_sync_wall_ns_ = monotonic_now_ns();
      if (stop_at_sync) {
        // The frames that came before this SYNC are this step's readings.
        for (std::size_t i = 0; i < pending_count_; ++i)
          accept_frame(pending_[i], sync_time_ns_);
        pending_count_ = 0;
        // The wake-up latency of a SYNC step: the frame's receive stamp
        // (CLOCK_REALTIME, as the kernel stamps) to now.
        wakeup_->record(realtime_now_ns() - received.timestamp_ns);
        return Drain::kSync;
      }
      continue;
    }
    if (stop_at_sync) {
      if (pending_count_ < pending_.size()) {
        pending_[pending_count_++] = frame;
        continue;
      }
      ++counters_.sync_buffer_overflows;  // taken now, on the last step's time
    }
    accept_frame(frame, now_ns);
  }
  ++counters_.rx_backlog_steps;
  return Drain::kDone;
}

void ControlLoop::accept_frame(const can_frame& frame, std::int64_t now_ns) noexcept {
  if (drivers::has_standard_id(frame, drivers::kGoalFrameId)) {
    const drivers::GoalDecodeResult goal = drivers::decode_goal(frame);
    if (!goal) {
      ++counters_.bad_goal_frames;
      return;
    }
    ++counters_.goal_frames;
    // A new episode number: that episode, with that goal, starts at the
    // next healthy step; the same number again is a repeat.
    if (!goal_episode_known_ || goal.goal.episode != goal_episode_) {
      goal_episode_known_ = true;
      goal_episode_ = goal.goal.episode;
      pending_goal_ = goal.goal;
      new_episode_pending_ = true;
    }
    return;
  }
  (void)sensors_.accept(frame, now_ns);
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
  if (drivers::is_bus_off_or_error_passive(port_.bus_state()))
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
  o.goal_x = goal_x_;
  o.goal_y = goal_y_;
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
  // The swarm's estimates are stamped as they arrive, not when a decision
  // next looks (the robot may stand still for long).
  if (link_ != nullptr)
    link_->receive(seconds(now_ns));
  // The port and motor-write faults of the last step (and of this step's
  // reads) count in this step's check, once.
  faults_ = static_cast<std::uint16_t>(check_health(now_ns) | io_faults_);
  io_faults_ = 0;
  // At start-up nothing has been heard yet: idle, not a fault, for
  // safety.boot_grace_s (default: the longer of the two stale timeouts).
  const std::int64_t grace_ns = config_.safety.boot_grace_s >= 0.0
                                    ? to_ns(config_.safety.boot_grace_s)
                                    : std::max(config_.sensors.array.range_stale_timeout_ns,
                                               config_.sensors.array.pose_stale_timeout_ns);
  const bool booting = !faulted_ && status_ == LoopStatus::kIdle &&
                       now_ns - origin_ns_ < grace_ns &&
                       (faults_ & ~(kFaultSensorMissing | kFaultPoseStale)) == 0;
  if (faults_ != 0) {
    for (std::size_t bit = 0; !booting && bit < kFaultKinds; ++bit) {
      if (((static_cast<unsigned>(faults_) >> bit) & 1U) != 0U)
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
    // Stopped, but still a member of the swarm: the rules the others
    // publish meanwhile are taken in, not left to overflow the link's queue.
    controller_->listen_between_decisions(seconds(now_ns));
  } else {
    if (new_episode_pending_) {
      // The plant (or a mission planner) starts another episode: the
      // running one ends here (its pending decision is dropped, as at a
      // step limit), and the new one starts with its goal below.
      new_episode_pending_ = false;
      if (episode_running_) {
        core::NavigationObservation last = observe(now_ns);
        last.at_goal = false;
        controller_->finish_episode(last);
        episode_running_ = false;
        ++counters_.episodes_interrupted;
      }
      goal_x_ = pending_goal_.x_m;
      goal_y_ = pending_goal_.y_m;
      finished_ = false;
    }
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
      controller_->listen_between_decisions(o.time);  // takes in the swarm's rules
    } else {
      const std::uint64_t before = controller_->decisions();
      last_command_ = controller_->step(o).command;
      counters_.decisions += controller_->decisions() - before;
      counters_.committed_motions = controller_->navigator().committed_motions();
      counters_.stall_recoveries = controller_->navigator().stall_recoveries();
      counters_.gated_decisions = controller_->navigator().gated_decisions();
      status_ = LoopStatus::kDriving;
    }
    write_frame(motor_.command(last_command_.v, last_command_.omega, now_ns), true);
  }
  publish(now_ns);

  take_requested_snapshot();
  ++counters_.steps;
  steps_published_.store(counters_.steps, std::memory_order_relaxed);
  status_published_.store(static_cast<std::uint8_t>(status_), std::memory_order_relaxed);
  faults_published_.store(faults_, std::memory_order_relaxed);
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
  stop_motors();
}

void ControlLoop::stop_motors() noexcept {
  // The loop no longer drives: stop the motors now rather than leave the
  // last command until the motor controller's receive timeout.
  const std::int64_t now_ns =
      config_.control.clock == ClockSource::kMonotonic ? monotonic_now_ns() : sync_time_ns_;
  status_ = LoopStatus::kSafeStop;
  last_command_ = {};
  write_frame(motor_.safe_stop(now_ns), true);
  next_heartbeat_ns_ = now_ns;  // say so at once
  publish(now_ns);
  status_published_.store(static_cast<std::uint8_t>(status_), std::memory_order_relaxed);
}

void ControlLoop::run_monotonic(const std::atomic<bool>& stop, std::uint64_t max_steps) noexcept {
  const auto period_ns = static_cast<std::int64_t>(1e9 / config_.control.rate_hz);
  PeriodicWakeup wakeup(period_ns, monotonic_now_ns() + period_ns);
  std::uint64_t steps = 0;
  while (!stop.load(std::memory_order_relaxed) && (max_steps == 0 || steps < max_steps)) {
    const std::int64_t deadline = wakeup.next_deadline_ns();  // this step's time
    wakeup_->record(wakeup.wait());
    step(deadline);
    wakeup.step_done(monotonic_now_ns());
    overruns_ = wakeup.overruns();
    skipped_deadlines_ = wakeup.skipped_deadlines();
    ++steps;
  }
}

void ControlLoop::run_sync(const std::atomic<bool>& stop, std::uint64_t max_steps) noexcept {
  const std::int64_t timeout_ns = to_ns(config_.control.sync_timeout_s);
  // While SYNC is lost the loop steps at the nominal rate on the monotonic
  // clock, so that the safe stop, the heartbeat and swarm/state go on.
  const auto nominal_ns = static_cast<std::int64_t>(1e9 / config_.control.rate_hz);
  // The stop flag is looked at at least this often while waiting.
  constexpr std::int64_t kStopCheckNs = 50'000'000;
  std::uint64_t steps = 0;
  std::int64_t last_lost_step_ns = 0;
  while (!stop.load(std::memory_order_relaxed) && (max_steps == 0 || steps < max_steps)) {
    if (drain_port(sync_time_ns_, true) == Drain::kSync) {
      if (sync_lost_)
        ++counters_.sync_recoveries;
      sync_lost_ = false;
      const std::int64_t started = monotonic_now_ns();
      step(sync_time_ns_);
      // An overrun in lock-step: a step longer than the plant's period.
      if (monotonic_now_ns() - started > sync_period_ns_)
        ++overruns_;
      ++steps;
      continue;
    }
    const std::int64_t now = monotonic_now_ns();
    // Waiting for the plant's first SYNC is not a fault (nothing to drive yet).
    if (sync_seen_ && now - last_sync_wall_ns_ >= timeout_ns &&
        now - last_lost_step_ns >= nominal_ns) {
      const bool was_lost = sync_lost_;
      if (!was_lost)
        ++counters_.sync_timeouts;
      sync_lost_ = true;
      // The clock moves on with the wall clock while the plant is silent.
      sync_time_ns_ += now - (was_lost ? last_lost_step_ns : last_sync_wall_ns_);
      last_lost_step_ns = now;
      step(sync_time_ns_);
      ++steps;
      continue;
    }
    // Sleep until a frame comes, the SYNC timeout or the next lost step is
    // due, or the stop flag is to be looked at.
    std::int64_t wait_ns = kStopCheckNs;
    if (sync_seen_) {
      const std::int64_t due =
          sync_lost_ ? last_lost_step_ns + nominal_ns : last_sync_wall_ns_ + timeout_ns;
      wait_ns = std::clamp<std::int64_t>(due - now, 0, kStopCheckNs);
    }
    pollfd fd{port_.poll_fd(), POLLIN, 0};
    const int ready = ::poll(&fd, 1, static_cast<int>((wait_ns + 999'999) / 1'000'000));
    if (ready > 0 && (fd.revents & (POLLERR | POLLHUP | POLLNVAL)) != 0) {
      // A failed descriptor polls ready for ever: do not spin on it.
      io_faults_ |= kFaultPortFailed;
      const timespec pause{0, 10'000'000};
      clock_nanosleep(CLOCK_MONOTONIC, 0, &pause, nullptr);
    }
  }
}

// The snapshot hand-over: the main thread moves kIdle/kReady -> kRequested
// and kReady -> kIdle; the loop moves kRequested -> kCapturing -> kReady.
// Whoever wins the compare-and-swap owns the snapshot, so a capture never
// runs while the main thread reads it.
void ControlLoop::request_snapshot() noexcept {
  std::uint8_t expected = kSnapshotIdle;
  if (!snapshot_state_.compare_exchange_strong(expected, kSnapshotRequested,
                                               std::memory_order_acq_rel)) {
    if (expected == kSnapshotReady)
      snapshot_state_.store(kSnapshotRequested, std::memory_order_release);
  }
}

bool ControlLoop::snapshot_ready() const noexcept {
  return snapshot_state_.load(std::memory_order_acquire) == kSnapshotReady;
}

bool ControlLoop::withdraw_snapshot_request() noexcept {
  std::uint8_t expected = kSnapshotRequested;
  return snapshot_state_.compare_exchange_strong(expected, kSnapshotIdle,
                                                 std::memory_order_acq_rel) ||
         expected == kSnapshotIdle;
}

void ControlLoop::release_snapshot() noexcept {
  std::uint8_t expected = kSnapshotReady;
  snapshot_state_.compare_exchange_strong(expected, kSnapshotIdle, std::memory_order_acq_rel);
}

void ControlLoop::take_requested_snapshot() noexcept {
  std::uint8_t expected = kSnapshotRequested;
  if (!snapshot_state_.compare_exchange_strong(expected, kSnapshotCapturing,
                                               std::memory_order_acquire))
    return;
  capture_snapshot_now();
}

// The population and the map, then kSnapshotReady (the supervisor may read
// them from then on).
void ControlLoop::capture_snapshot_now() noexcept {
  snapshot_->capture(controller_->navigator().learner());
  controller_->navigator().guidance_map().keep_into(*map_snapshot_);
  ++counters_.snapshots;
  snapshot_state_.store(kSnapshotReady, std::memory_order_release);
}

}  // namespace swarm::firmware_app
