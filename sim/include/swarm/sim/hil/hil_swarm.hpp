// The plant side of hardware in the loop: every robot of the simulated world
// is driven by a firmware process (firmware_app) over that robot's own CAN
// bus. Each step the plant sends the robot's range readings (one frame per
// sensor, 0x100 + k), its pose (0x180) and its episode goal (0x190), and
// reads back its motor commands (0x200); see drivers/README.md for the
// layouts.
//
// Two clocks (HilClock):
// - kLockStep: after a robot's frames the plant sends SYNC (0x080) with the
//   step's tick and period, and waits for every robot's motor frame before
//   it steps the world: the firmware steps once per SYNC, so the run is
//   deterministic in its timing and as fast as the processes allow.
// - kRealTime: the plant steps the world at the wall-clock rate (absolute
//   CLOCK_MONOTONIC deadlines), sends the frames without SYNC, and applies
//   each robot's latest motor command; the firmware runs on its own clock.
//
// A command comes from a drivers::MotorCommandReceiver: the last accepted
// command while it is no older than the command timeout, else a safe stop,
// as on the robot's motor controller. A robot that does not answer within
// the response timeout (a lost frame, a killed process) keeps that
// behaviour and the run goes on; after a timeout the next step first takes
// in what arrived late, so that a slow answer is not mistaken for the next
// one. Every frame on every bus (the plant's own included) can be recorded
// in a candump -L log.
#pragma once

#include <poll.h>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "swarm/drivers/can_port.hpp"
#include "swarm/drivers/candump_log.hpp"
#include "swarm/drivers/motor_driver.hpp"
#include "swarm/sim/controller.hpp"

namespace swarm::sim::hil {

enum class HilClock : std::uint8_t { kLockStep, kRealTime };

struct HilRobotBusSettings {
  std::string port_uri;      // the plant's node on the robot's bus, e.g. sim:hil123-r1?node=plant
  std::string candump_path;  // "" records nothing (see HilSwarmSettings::candump)
  std::string interface;     // the interface name in the log, e.g. robot1
};

struct HilSwarmSettings {
  HilClock clock = HilClock::kLockStep;
  double period_s = 0.1;                   // one world step (the firmware's control period)
  double response_timeout_s = 0.5;         // lock-step: wall time a robot may take to answer a SYNC
  double first_response_timeout_s = 30.0;  // ... its first SYNC after it (re)joined the bus
  double command_timeout_s = 0.3;          // simulated time a motor command stays valid
  std::uint16_t first_episode_number = 1;  // of the goal frames, +1 per episode (wraps)
  // Which episodes the candump logs record: a bus carries about 27 frames
  // per robot and step (over 1 MB per robot and U-trap episode).
  enum class Candump : std::uint8_t { kAll, kTraced, kNone } candump = Candump::kAll;
};

// What happened on one robot's link, for the run's report.
struct HilRobotCounters {
  std::uint64_t steps = 0;              // steps exchanged
  std::uint64_t frames_sent = 0;        // by the plant
  std::uint64_t frames_refused = 0;     // writes the bus refused (busy, bus-off)
  std::uint64_t motor_frames = 0;       // motor command frames received
  std::uint64_t responses = 0;          // lock-step: SYNCs answered in time
  std::uint64_t response_timeouts = 0;  // lock-step: SYNCs not answered in time
  std::uint64_t late_responses = 0;     // motor frames that came after their timeout
  std::uint64_t safe_stop_steps =
      0;  // steps the robot's motors were stopped by a command or a timeout
  std::uint64_t other_frames = 0;  // heartbeats and anything else from the robot
  std::uint64_t resent_steps = 0;  // steps sent again to a (re)starting robot
};

// Called while the plant waits for the robots (lock-step) or once a step
// (real time): the place to supervise the firmware processes. Returns ""
// or an error that ends the run.
using HilWaitHook = std::function<std::string()>;

class HilSwarm final : public RemoteSwarm {
 public:
  struct CreateResult {
    std::unique_ptr<HilSwarm> swarm;
    std::string error;
    explicit operator bool() const noexcept { return swarm != nullptr; }
  };
  // Joins every robot's bus (one entry per robot, in robot order).
  static CreateResult create(const HilSwarmSettings& settings,
                             std::span<const HilRobotBusSettings> robots);
  ~HilSwarm() override;
  HilSwarm(const HilSwarm&) = delete;
  HilSwarm& operator=(const HilSwarm&) = delete;

  void set_wait_hook(HilWaitHook hook) { wait_hook_ = std::move(hook); }
  // Called at the start of every step (faults, supervision); "" or an error
  // that ends the run.
  void set_step_hook(HilWaitHook hook) { step_hook_ = std::move(hook); }
  // Robot i's firmware was (re)started: its next answer may take the first
  // response timeout.
  void robot_restarted(std::size_t robot) noexcept;
  // Waits until every robot's bus has a node besides the plant (the
  // firmware joined), at most timeout_s of wall time; "" or what is missing.
  std::string wait_for_robots(double timeout_s);

  bool start_episode(std::span<const Observation> first, bool traced) override;
  bool exchange(std::span<const Observation> observations,
                std::span<MotionCommand> commands) override;
  [[nodiscard]] std::string error() const override { return error_; }

  // Flushes and closes the candump logs; "" or the first error.
  std::string close_logs();

  [[nodiscard]] std::size_t robots() const noexcept { return buses_.size(); }
  [[nodiscard]] const HilRobotCounters& counters(std::size_t robot) const noexcept;
  [[nodiscard]] drivers::CanPort& port(std::size_t robot) noexcept;
  [[nodiscard]] std::uint32_t tick() const noexcept { return tick_; }
  // Real time: steps whose deadline had passed before the plant got to them.
  [[nodiscard]] std::uint64_t late_steps() const noexcept { return late_steps_; }
  [[nodiscard]] std::int64_t worst_lateness_ns() const noexcept { return worst_lateness_ns_; }

 private:
  struct RobotBus;
  explicit HilSwarm(const HilSwarmSettings& settings);
  void send_observation(RobotBus& bus, const Observation& o);
  // This step's observation and SYNC to one robot (lock-step).
  void send_step(RobotBus& bus);
  void send(RobotBus& bus, const can_frame& frame);
  // Reads everything robot i's port has; true if a motor frame came.
  bool drain(RobotBus& bus);
  bool wait_for_responses(std::size_t robots);
  std::int64_t plant_now_ns() const noexcept;

  HilSwarmSettings settings_;
  std::vector<std::unique_ptr<RobotBus>> buses_;
  // The ports a lock-step wait polls, one entry per robot at most: sized at
  // create(), so that a step does not allocate.
  std::vector<pollfd> poll_set_;
  HilWaitHook wait_hook_;
  HilWaitHook step_hook_;
  std::string error_;
  std::uint32_t tick_ = 0;
  std::uint16_t episode_number_ = 0;
  bool recording_ = true;              // the candump logs record this episode
  std::int64_t sim_ns_ = 0;            // lock-step: the plant's clock, tick times period
  std::int64_t next_deadline_ns_ = 0;  // real time
  std::uint64_t late_steps_ = 0;
  std::int64_t worst_lateness_ns_ = 0;
};

}  // namespace swarm::sim::hil
