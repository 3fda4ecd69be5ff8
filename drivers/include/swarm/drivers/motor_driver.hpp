// The motor driver: a thin shell over the motor command codec that turns the
// controller's (v, omega) into command frames within the robot's speed and
// acceleration limits. No port inside: the caller writes the returned frame.
// MotorCommandReceiver is the other end (the plant in HIL, or a motor
// controller written against this library): decode, sequence check, timeout.
// Both allocate nothing after construction.
//
// `now_ns` is the caller's monotonic clock (a robot: CLOCK_MONOTONIC; HIL
// lock-step: simulated time).
#pragma once

#include <linux/can.h>

#include <cstdint>
#include <optional>
#include <string>

#include "swarm/drivers/decode_error.hpp"
#include "swarm/drivers/motor_frame.hpp"
#include "swarm/drivers/sequence_check.hpp"

namespace swarm::drivers {

struct MotorLimits {
  double max_speed_mps = 0.5;                    // |v|, at most the frame bound (5 m/s)
  double max_omega_radps = 2.0;                  // |omega|, at most the frame bound (10 rad/s)
  double max_acceleration_mps2 = 1.0;            // |dv/dt| between two commands
  double max_angular_acceleration_radps2 = 4.0;  // |domega/dt| between two commands
  // The longest gap between two commands that still counts as one ramp (a
  // few control periods). After a longer gap the last command is stale (the
  // motor controller's receiver has timed out to a stop): the ramp starts
  // again from standstill, never jumping by acceleration times the gap.
  double max_command_interval_s = 0.1;

  // nullopt if usable, else a message naming the bad field.
  [[nodiscard]] std::optional<std::string> validate() const;
};

struct MotorDriverCounters {
  std::uint64_t drive_commands = 0;   // frames made by command()
  std::uint64_t safe_stops = 0;       // frames made by safe_stop()
  std::uint64_t clamped = 0;          // commands with v or omega beyond the speed limits
  std::uint64_t rate_limited = 0;     // commands the acceleration limits changed
  std::uint64_t rejected_inputs = 0;  // commands with a NaN or infinite v or omega
};

class MotorDriver {
 public:
  // Precondition: limits.validate() is nullopt.
  explicit MotorDriver(const MotorLimits& limits) noexcept : limits_(limits) {}

  // A drive command towards (v_mps, omega_radps): each clamped to its speed
  // limit, then moved from the last command by at most max_acceleration * dt
  // (and the angular one), dt being the time since the last frame. The first
  // command has no dt and so commands 0: the ramp starts at that instant. A NaN
  // or infinite v or omega makes both targets 0 (a half-broken command is not
  // trusted), still decelerating within the limits. Sequence +1 per frame.
  can_frame command(double v_mps, double omega_radps, std::int64_t now_ns) noexcept;

  // A safe-stop frame (mode kSafeStop, speeds 0). It bypasses the acceleration
  // limits: it is the emergency path, and the motor controller brakes as hard
  // as it safely can; ramping down here would keep the robot moving towards
  // whatever made the controller stop. The next command() ramps up from 0.
  can_frame safe_stop(std::int64_t now_ns) noexcept;

  // The last command sent, before rounding to the frame's mm/s and mrad/s
  // (default: zero, kDrive, sequence 0, before the first frame).
  [[nodiscard]] const MotorCommand& last_command() const noexcept { return last_; }
  [[nodiscard]] const MotorDriverCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] const MotorLimits& limits() const noexcept { return limits_; }

 private:
  [[nodiscard]] double seconds_since_last(std::int64_t now_ns) const noexcept;
  can_frame send(const MotorCommand& command, std::int64_t now_ns) noexcept;

  MotorLimits limits_;
  MotorCommand last_{};
  bool sent_any_ = false;
  std::int64_t last_ns_ = 0;
  std::uint8_t next_sequence_ = 0;
  MotorDriverCounters counters_{};
};

// Receives motor command frames (the plant side): decodes, drops repeated and
// stale sequence numbers, and stops the motors when commands stop coming.
class MotorCommandReceiver {
 public:
  // Precondition: command_timeout_ns > 0 (a negative one is taken as 0).
  explicit MotorCommandReceiver(std::int64_t command_timeout_ns) noexcept
      : command_timeout_ns_(command_timeout_ns > 0 ? command_timeout_ns : 0) {}

  // Takes one received frame. Motor command frames are decoded and
  // sequence-checked, every outcome counted in counters(); other frames
  // (other ids, extended or error frames) are counted in not_ours() only.
  DecodeError accept(const can_frame& frame, std::int64_t now_ns) noexcept;

  // The command to apply now: the last accepted one while it is no older than
  // the timeout, else a safe stop (also before the first command).
  [[nodiscard]] MotorCommand active_command(std::int64_t now_ns) const noexcept;
  // True if a command was accepted no longer than the timeout ago.
  [[nodiscard]] bool fresh(std::int64_t now_ns) const noexcept;

  [[nodiscard]] const DecodeCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] std::uint64_t not_ours() const noexcept { return not_ours_; }
  [[nodiscard]] const SequenceCounters& sequence_counters() const noexcept {
    return sequence_.counters();
  }

 private:
  std::int64_t command_timeout_ns_;
  SequenceCheck<std::uint8_t> sequence_;
  MotorCommand last_{};
  bool received_ = false;
  std::int64_t received_ns_ = 0;
  DecodeCounters counters_{};
  std::uint64_t not_ours_ = 0;
};

}  // namespace swarm::drivers
