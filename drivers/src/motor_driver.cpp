#include "swarm/drivers/motor_driver.hpp"

#include <algorithm>
#include <cmath>

namespace swarm::drivers {
namespace {

constexpr double kMaxFrameSpeedMps = kMaxMotorSpeedMmPerS / kMotorUnitsPerSiUnit;
constexpr double kMaxFrameOmegaRadps = kMaxMotorOmegaMilliRadPerS / kMotorUnitsPerSiUnit;
constexpr double kNanosecondsPerSecond = 1e9;

// True for a finite value in (0, high].
bool positive_up_to(double value, double high) noexcept {
  return value > 0.0 && value <= high;
}

// now_ns - then_ns, 0 if the clock did not advance; no overflow for any pair.
std::uint64_t elapsed_ns(std::int64_t then_ns, std::int64_t now_ns) noexcept {
  if (now_ns <= then_ns)
    return 0;
  return static_cast<std::uint64_t>(now_ns) - static_cast<std::uint64_t>(then_ns);
}

// `target` moved from `previous` by at most `step` (step >= 0).
double limit_change(double previous, double target, double step) noexcept {
  return std::clamp(target, previous - step, previous + step);
}

}  // namespace

std::optional<std::string> MotorLimits::validate() const {
  if (!positive_up_to(max_speed_mps, kMaxFrameSpeedMps))
    return std::string("max_speed_mps must be in (0, 5] m/s (the motor frame's bound)");
  if (!positive_up_to(max_omega_radps, kMaxFrameOmegaRadps))
    return std::string("max_omega_radps must be in (0, 10] rad/s (the motor frame's bound)");
  if (!(max_acceleration_mps2 > 0.0 && std::isfinite(max_acceleration_mps2)))
    return std::string("max_acceleration_mps2 must be positive and finite");
  if (!(max_angular_acceleration_radps2 > 0.0 && std::isfinite(max_angular_acceleration_radps2)))
    return std::string("max_angular_acceleration_radps2 must be positive and finite");
  if (!(max_command_interval_s > 0.0 && max_command_interval_s <= 10.0))
    return std::string("max_command_interval_s must be in (0, 10] s");
  return std::nullopt;
}

double MotorDriver::seconds_since_last(std::int64_t now_ns) const noexcept {
  if (!sent_any_)
    return 0.0;
  return static_cast<double>(elapsed_ns(last_ns_, now_ns)) / kNanosecondsPerSecond;
}

can_frame MotorDriver::command(double v_mps, double omega_radps, std::int64_t now_ns) noexcept {
  ++counters_.drive_commands;
  if (!std::isfinite(v_mps) || !std::isfinite(omega_radps)) {
    ++counters_.rejected_inputs;
    v_mps = 0.0;
    omega_radps = 0.0;
  }
  const double v_target = std::clamp(v_mps, -limits_.max_speed_mps, limits_.max_speed_mps);
  const double omega_target =
      std::clamp(omega_radps, -limits_.max_omega_radps, limits_.max_omega_radps);
  if (v_target != v_mps || omega_target != omega_radps)
    ++counters_.clamped;

  double dt = seconds_since_last(now_ns);
  double v_from = last_.v_mps;
  double omega_from = last_.omega_radps;
  if (dt > limits_.max_command_interval_s) {
    // A stale last command: start again from standstill, one interval's ramp.
    dt = limits_.max_command_interval_s;
    v_from = 0.0;
    omega_from = 0.0;
  }
  MotorCommand next;
  next.mode = MotorMode::kDrive;
  next.v_mps = limit_change(v_from, v_target, limits_.max_acceleration_mps2 * dt);
  next.omega_radps =
      limit_change(omega_from, omega_target, limits_.max_angular_acceleration_radps2 * dt);
  if (next.v_mps != v_target || next.omega_radps != omega_target)
    ++counters_.rate_limited;
  return send(next, now_ns);
}

can_frame MotorDriver::safe_stop(std::int64_t now_ns) noexcept {
  ++counters_.safe_stops;
  MotorCommand stop;
  stop.mode = MotorMode::kSafeStop;
  return send(stop, now_ns);
}

can_frame MotorDriver::send(const MotorCommand& command, std::int64_t now_ns) noexcept {
  last_ = command;
  last_.sequence = next_sequence_;
  next_sequence_ = static_cast<std::uint8_t>(next_sequence_ + 1U);
  sent_any_ = true;
  last_ns_ = now_ns;
  return encode_motor(last_);
}

DecodeError MotorCommandReceiver::accept(const can_frame& frame, std::int64_t now_ns) noexcept {
  if ((frame.can_id & (CAN_EFF_FLAG | CAN_ERR_FLAG)) != 0 ||
      (frame.can_id & CAN_SFF_MASK) != kMotorFrameId) {
    ++not_ours_;
    return (frame.can_id & (CAN_EFF_FLAG | CAN_ERR_FLAG)) != 0 ? DecodeError::kNotClassicDataFrame
                                                               : DecodeError::kUnknownId;
  }
  const auto decoded = decode_motor(frame);
  if (!decoded) {
    counters_.count(decoded.error);
    return decoded.error;
  }
  const DecodeError sequence = sequence_.check(decoded.command.sequence);
  counters_.count(sequence);
  if (sequence != DecodeError::kNone)
    return sequence;
  last_ = decoded.command;
  received_ = true;
  received_ns_ = now_ns;
  return DecodeError::kNone;
}

bool MotorCommandReceiver::fresh(std::int64_t now_ns) const noexcept {
  // A clock that went back before the command's receipt (a restarted
  // simulation, a reset clock) makes it stale, not fresh for ever.
  return received_ && now_ns >= received_ns_ &&
         elapsed_ns(received_ns_, now_ns) <= static_cast<std::uint64_t>(command_timeout_ns_);
}

MotorCommand MotorCommandReceiver::active_command(std::int64_t now_ns) const noexcept {
  if (fresh(now_ns))
    return last_;
  MotorCommand stop;
  stop.mode = MotorMode::kSafeStop;
  stop.sequence = last_.sequence;
  return stop;
}

}  // namespace swarm::drivers
