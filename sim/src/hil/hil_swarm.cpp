#include "swarm/sim/hil/hil_swarm.hpp"

#include <poll.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <ctime>

#include "swarm/drivers/frame_id.hpp"
#include "swarm/drivers/motor_frame.hpp"
#include "swarm/drivers/pose_frame.hpp"
#include "swarm/drivers/range_frame.hpp"
#include "swarm/drivers/sim_can_bus.hpp"
#include "swarm/drivers/sync_frame.hpp"

namespace swarm::sim::hil {
namespace {

std::int64_t monotonic_now_ns() noexcept {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<std::int64_t>(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
}

// How often a robot that has not answered since it (re)joined gets its
// step's frames again.
constexpr std::int64_t kResendIntervalNs = 100'000'000;

std::int64_t to_ns(double seconds) noexcept {
  return static_cast<std::int64_t>(std::llround(seconds * 1e9));
}

// The frames the plant itself writes (it hears them back for the log).
bool sent_by_plant(const can_frame& frame) noexcept {
  using drivers::is_standard_data_frame;
  if (is_standard_data_frame(frame, drivers::kSyncFrameId) ||
      is_standard_data_frame(frame, drivers::kPoseFrameId) ||
      is_standard_data_frame(frame, drivers::kGoalFrameId))
    return true;
  const canid_t id = frame.can_id & CAN_SFF_MASK;
  return is_standard_data_frame(frame, id) && id >= drivers::kRangeFrameBaseId &&
         id < drivers::kRangeFrameBaseId + drivers::kMaxRangeSensors;
}

void sleep_until_ns(std::int64_t deadline_ns) noexcept {
  timespec t{};
  t.tv_sec = static_cast<time_t>(deadline_ns / 1'000'000'000);
  t.tv_nsec = static_cast<long>(deadline_ns % 1'000'000'000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, nullptr) == EINTR) {
  }
}

}  // namespace

struct HilSwarm::RobotBus {
  explicit RobotBus(std::int64_t command_timeout_ns) : receiver(command_timeout_ns) {}
  HilRobotBusSettings settings;
  std::unique_ptr<drivers::CanPort> port;
  drivers::MotorCommandReceiver receiver;
  drivers::CandumpWriter log;
  std::array<std::uint8_t, drivers::kMaxRangeSensors> range_sequence{};
  HilRobotCounters counters;
  bool answered = false;          // a motor frame came since the last SYNC
  bool waiting_first = true;      // no answer yet since it (re)joined
  bool timed_out_last = false;    // the last SYNC was not answered in time
  Observation last_observation;   // of this step, sent again to a robot that (re)joins
  std::int64_t last_sent_ns = 0;  // wall time this step's frames last went out
};

HilSwarm::HilSwarm(const HilSwarmSettings& settings) : settings_(settings) {
  episode_number_ = static_cast<std::uint16_t>(settings.first_episode_number - 1U);
}

HilSwarm::~HilSwarm() = default;

HilSwarm::CreateResult HilSwarm::create(const HilSwarmSettings& settings,
                                        std::span<const HilRobotBusSettings> robots) {
  CreateResult result;
  if (!(settings.period_s >= 1e-6 && settings.period_s <= 1.0)) {
    result.error = "the step period must be in [1 us, 1 s]";
    return result;
  }
  std::unique_ptr<HilSwarm> swarm(new HilSwarm(settings));
  drivers::CanPortOptions options;
  options.receive_own_frames = true;  // the log holds the plant's frames too
  for (std::size_t i = 0; i < robots.size(); ++i) {
    auto bus = std::make_unique<RobotBus>(to_ns(settings.command_timeout_s));
    bus->settings = robots[i];
    drivers::CanPortOpenResult opened = drivers::open_can_port(robots[i].port_uri, options);
    if (!opened) {
      result.error = "robot " + std::to_string(i + 1) + ": " + opened.error;
      return result;
    }
    bus->port = std::move(opened.port);
    if (!robots[i].candump_path.empty() && !bus->log.open(robots[i].candump_path)) {
      result.error = std::string(bus->log.error());
      return result;
    }
    swarm->buses_.push_back(std::move(bus));
  }
  swarm->poll_set_.reserve(swarm->buses_.size());
  result.swarm = std::move(swarm);
  return result;
}

const HilRobotCounters& HilSwarm::counters(std::size_t robot) const noexcept {
  return buses_[robot]->counters;
}

drivers::CanPort& HilSwarm::port(std::size_t robot) noexcept {
  return *buses_[robot]->port;
}

void HilSwarm::robot_restarted(std::size_t robot) noexcept {
  buses_[robot]->waiting_first = true;
}

std::int64_t HilSwarm::plant_now_ns() const noexcept {
  return settings_.clock == HilClock::kLockStep ? sim_ns_ : monotonic_now_ns();
}

std::string HilSwarm::wait_for_robots(double timeout_s) {
  const std::int64_t deadline = monotonic_now_ns() + to_ns(timeout_s);
  for (;;) {
    std::size_t missing = buses_.size();
    std::size_t first_missing = 0;
    for (std::size_t i = buses_.size(); i-- > 0;) {
      auto* sim_port = dynamic_cast<drivers::SimCanPort*>(buses_[i]->port.get());
      // A SocketCAN bus cannot tell who listens: take it as joined.
      if (sim_port == nullptr || sim_port->bus_statistics().live_nodes >= 2) {
        --missing;
      } else {
        first_missing = i;
      }
    }
    if (missing == 0)
      return {};
    if (wait_hook_) {
      std::string problem = wait_hook_();
      if (!problem.empty())
        return problem;
    }
    if (monotonic_now_ns() > deadline) {
      return std::to_string(missing) + " robot(s) did not join their bus within " +
             std::to_string(timeout_s) + " s (the first: robot " +
             std::to_string(first_missing + 1) + " on " + buses_[first_missing]->settings.port_uri +
             ")";
    }
    sleep_until_ns(monotonic_now_ns() + 10'000'000);
  }
}

void HilSwarm::send(RobotBus& bus, const can_frame& frame) {
  if (bus.port->write(frame) == drivers::WriteStatus::kSent) {
    ++bus.counters.frames_sent;
  } else {
    ++bus.counters.frames_refused;
  }
}

void HilSwarm::send_observation(RobotBus& bus, const Observation& o) {
  const double max_range = o.sensor != nullptr ? o.sensor->max_range : 0.0;
  const std::size_t rays = std::min(o.scan.rays, std::size_t{drivers::kMaxRangeSensors});
  for (std::size_t k = 0; k < rays; ++k) {
    drivers::RangeReading reading;
    reading.sensor = static_cast<std::uint8_t>(k);
    const double d = o.scan.distance[k];
    if (o.scan.dropped[k] || !(d < max_range)) {
      reading.status = drivers::RangeStatus::kNoEcho;
    } else {
      reading.distance_mm =
          static_cast<std::uint16_t>(std::clamp(std::lround(d * 1000.0), 0L, 60000L));
    }
    reading.sequence = bus.range_sequence[k]++;
    send(bus, drivers::encode_range(reading));
  }
  send(bus, drivers::encode_pose({o.self.x, o.self.y, o.self.theta}));
  send(bus, drivers::encode_goal({o.goal.x, o.goal.y, episode_number_}));
}

void HilSwarm::send_step(RobotBus& bus) {
  send_observation(bus, bus.last_observation);
  const auto period_us = static_cast<std::uint32_t>(std::llround(settings_.period_s * 1e6));
  send(bus, drivers::encode_sync({tick_, period_us}));
  bus.last_sent_ns = monotonic_now_ns();
}

bool HilSwarm::drain(RobotBus& bus) {
  bool motor = false;
  drivers::ReceivedFrame received;
  for (;;) {
    const drivers::ReadStatus status = bus.port->read(received);
    if (status == drivers::ReadStatus::kEmpty)
      break;
    if (status == drivers::ReadStatus::kFailed) {
      error_ = "robot bus " + bus.settings.port_uri + " failed (errno " +
               std::to_string(bus.port->last_errno()) + ")";
      return motor;
    }
    if (status != drivers::ReadStatus::kFrame && status != drivers::ReadStatus::kErrorFrame)
      continue;
    if (recording_ && bus.log.is_open())
      (void)bus.log.write(received, bus.settings.interface);
    if (status == drivers::ReadStatus::kErrorFrame)
      continue;
    const can_frame& f = received.frame;
    if (drivers::is_standard_data_frame(f, drivers::kMotorFrameId)) {
      ++bus.counters.motor_frames;
      (void)bus.receiver.accept(f, plant_now_ns());
      motor = true;
    } else if (!sent_by_plant(f)) {
      ++bus.counters.other_frames;
    }
  }
  return motor;
}

bool HilSwarm::start_episode(std::span<const Observation> first, bool traced) {
  (void)first;
  recording_ = settings_.candump == HilSwarmSettings::Candump::kAll ||
               (settings_.candump == HilSwarmSettings::Candump::kTraced && traced);
  episode_number_ = static_cast<std::uint16_t>(episode_number_ + 1U);
  return error_.empty();
}

bool HilSwarm::wait_for_responses(std::size_t robots) {
  const std::int64_t started = monotonic_now_ns();
  for (;;) {
    bool all = true;
    for (std::size_t i = 0; i < robots; ++i) {
      RobotBus& bus = *buses_[i];
      if (!bus.answered && drain(bus))
        bus.answered = true;
      if (!error_.empty())
        return false;
      all = all && bus.answered;
    }
    if (all)
      return true;
    const std::int64_t now = monotonic_now_ns();
    bool any_waiting = false;
    for (std::size_t i = 0; i < robots; ++i) {
      RobotBus& bus = *buses_[i];
      if (bus.answered)
        continue;
      const double allowed =
          bus.waiting_first ? settings_.first_response_timeout_s : settings_.response_timeout_s;
      if (now - started > to_ns(allowed)) {
        bus.answered = true;  // given up for this step
        bus.timed_out_last = true;
        ++bus.counters.response_timeouts;
      } else {
        any_waiting = true;
        // A robot that is (re)starting may have joined its bus after this
        // step's frames went out: send them again (the firmware takes a
        // repeated SYNC tick only once).
        if (bus.waiting_first && now - bus.last_sent_ns > kResendIntervalNs) {
          send_step(bus);
          ++bus.counters.resent_steps;
        }
      }
    }
    if (!any_waiting)
      return true;
    if (wait_hook_) {
      std::string problem = wait_hook_();
      if (!problem.empty()) {
        error_ = std::move(problem);
        return false;
      }
    }
    poll_set_.clear();  // keeps its capacity: one entry per robot
    for (std::size_t i = 0; i < robots; ++i) {
      if (!buses_[i]->answered)
        poll_set_.push_back({buses_[i]->port->poll_fd(), POLLIN, 0});
    }
    (void)::poll(poll_set_.data(), poll_set_.size(), 20);
  }
}

bool HilSwarm::exchange(std::span<const Observation> observations,
                        std::span<MotionCommand> commands) {
  const std::size_t robots = std::min(observations.size(), buses_.size());
  if (step_hook_) {
    std::string problem = step_hook_();
    if (!problem.empty()) {
      error_ = std::move(problem);
      return false;
    }
  }
  if (settings_.clock == HilClock::kLockStep) {
    ++tick_;
    sim_ns_ += to_ns(settings_.period_s);
    for (std::size_t i = 0; i < robots; ++i) {
      RobotBus& bus = *buses_[i];
      // An answer to the last SYNC that came after its timeout belongs to
      // that step: take it in now, not as this step's answer.
      if (bus.timed_out_last && drain(bus))
        ++bus.counters.late_responses;
      bus.timed_out_last = false;
      bus.answered = false;
      bus.last_observation = observations[i];
      bus.last_observation.neighbours = {};
      send_step(bus);
    }
    if (!wait_for_responses(robots))
      return false;
    for (std::size_t i = 0; i < robots; ++i) {
      RobotBus& bus = *buses_[i];
      if (!bus.timed_out_last) {
        ++bus.counters.responses;
        bus.waiting_first = false;
      }
    }
  } else {
    const std::int64_t period_ns = to_ns(settings_.period_s);
    const std::int64_t now = monotonic_now_ns();
    if (next_deadline_ns_ == 0)
      next_deadline_ns_ = now;
    next_deadline_ns_ += period_ns;
    if (now > next_deadline_ns_) {
      ++late_steps_;
      worst_lateness_ns_ = std::max(worst_lateness_ns_, now - next_deadline_ns_);
      if (now - next_deadline_ns_ > 10 * period_ns)
        next_deadline_ns_ = now;  // far behind (a stall): start over, do not rush
    } else {
      sleep_until_ns(next_deadline_ns_);
    }
    if (wait_hook_) {
      std::string problem = wait_hook_();
      if (!problem.empty()) {
        error_ = std::move(problem);
        return false;
      }
    }
    ++tick_;
    for (std::size_t i = 0; i < robots; ++i) {
      RobotBus& bus = *buses_[i];
      (void)drain(bus);
      if (!error_.empty())
        return false;
      send_observation(bus, observations[i]);
    }
  }
  const std::int64_t now = plant_now_ns();
  for (std::size_t i = 0; i < robots; ++i) {
    RobotBus& bus = *buses_[i];
    const drivers::MotorCommand c = bus.receiver.active_command(now);
    ++bus.counters.steps;
    if (c.mode == drivers::MotorMode::kSafeStop) {
      ++bus.counters.safe_stop_steps;
      commands[i] = {};
    } else {
      commands[i] = {c.v_mps, c.omega_radps};
    }
  }
  return true;
}

std::string HilSwarm::close_logs() {
  std::string first;
  for (auto& bus : buses_) {
    if (bus->log.is_open()) {
      (void)drain(*bus);
      if (!bus->log.close() && first.empty())
        first = std::string(bus->log.error());
    }
  }
  return first;
}

}  // namespace swarm::sim::hil
