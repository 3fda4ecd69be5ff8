// The firmware processes of a HIL run: one firmware_app per simulated robot,
// each with a configuration the plant writes from the scenario (the robot's
// size, speed limits, sensors, goal, learner and seed, as `swarm_sim run`
// gives its controllers), started, supervised and stopped by the plant.
//
// - Files, in the fleet's folder: robot-K.yaml (the configuration),
//   robot-K.log (the process's stdout and stderr, appended over restarts),
//   robot-K-stats.json (firmware_app --stats, written when it stops),
//   robot-K.pop (its population, saved by the firmware every second and at
//   the end, and loaded when it starts: a restarted robot goes on from it),
//   manifest.json (per robot: id, bus, pid, restarts, namespace), rewritten
//   whenever a process starts.
// - Supervision: a process that exits while the run goes on (a crash, kill
//   -9) is started again at once, up to max_restarts times per robot.
// - Attach mode starts nothing: the configurations are written for processes
//   started by hand (or on other machines sharing the buses), and the plant
//   waits for them to join their buses.
// - A command wrapper runs each process in its robot's network namespace
//   (multi-host mode).
#pragma once

#include <sys/types.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace swarm::sim::hil {

// What the plant tells robot K's firmware about itself.
struct FirmwareRobot {
  std::uint32_t id = 1;  // 1..256, the swarm id (the DDS key)
  std::string bus_uri;   // the firmware's port, sim:BUS?node=robotK
  double radius_m = 0.2;
  double goal_x_m = 0.0;  // the first episode's goal (goal frames follow)
  double goal_y_m = 0.0;
  double goal_radius_m = 0.3;
  std::size_t sensors = 8;
  double max_range_m = 2.0;
  std::array<double, 32> sensor_angles_deg{};
  double max_speed_mps = 0.5;
  double max_omega_radps = 2.0;
  double max_acceleration_mps2 = 1.0;
  double max_angular_acceleration_radps2 = 4.0;
  std::uint64_t learner_seed = 1;
};

struct FirmwareFleetSettings {
  std::string firmware_path;  // the firmware_app program
  std::string folder;         // configurations, logs, statistics, populations
  double rate_hz = 10.0;      // control.rate_hz: one control step per world step
  bool lock_step = true;      // control.clock sync (else monotonic)
  std::string method = "xcsgd";
  std::size_t population_size = 4000;
  bool evaluation = false;
  bool map_guidance = true;     // learner.guidance: map (false: goal)
  bool commit_motion = true;    // learner.commit_motion
  bool stall_recovery = true;   // learner.stall_recovery
  bool predict_movers = false;  // learner.movers (swarm_sim run --movers)
  bool crossing_gate = false;   // learner.crossing_gate (swarm_sim run --crossing-gate)
  bool share_rules = true;
  bool dds = true;
  std::uint32_t dds_domain = 0;
  std::string dds_partition = "swarm";
  std::string dds_profiles_file;
  std::string dds_participant_profile = "swarm.participant.loopback";
  // DDS Security: a folder from scripts/make-swarm-security.sh; robot K's
  // config gets dds.security.directory FOLDER/robot-K. Empty: off.
  std::string dds_security_folder;
  std::string initial_population;  // copied to every robot's population file before its first start
  // Copied to robot i's map file before its first start: one file for every
  // robot, or one a robot; empty: every robot starts with an empty map.
  std::vector<std::string> initial_maps;
  std::size_t max_restarts = 3;
  // realtime.fifo_priority (0: SCHED_OTHER); with a priority the firmware
  // also locks its memory (realtime.lock_memory).
  int fifo_priority = 0;
  bool attach = false;
  // argv -> the argv that runs it for robot i (0-based), e.g. inside its
  // network namespace; empty: as it is.
  std::function<std::vector<std::string>(std::size_t, std::vector<std::string>)> wrap;
  std::function<std::string(std::size_t)> namespace_of;  // for the manifest; may be empty
};

// One robot's process, as the manifest and the run report give it.
struct FirmwareProcess {
  pid_t pid = -1;             // -1: not running
  std::size_t starts = 0;     // 1 + restarts
  int last_exit_status = -1;  // the last wait status of an exited process
  std::string last_exit;      // "exit 0", "killed by signal 9", ...
};

class Pipe;  // sim/src/hil/pipe.hpp

class FirmwareFleet {
 public:
  struct CreateResult {
    std::unique_ptr<FirmwareFleet> fleet;
    std::string error;
    explicit operator bool() const noexcept { return fleet != nullptr; }
  };
  // Writes every robot's configuration (and copies the initial population);
  // starts nothing yet.
  static CreateResult create(const FirmwareFleetSettings& settings,
                             std::span<const FirmwareRobot> robots);
  ~FirmwareFleet();  // stops what still runs (SIGTERM, then SIGKILL)
  FirmwareFleet(const FirmwareFleet&) = delete;
  FirmwareFleet& operator=(const FirmwareFleet&) = delete;

  // Starts every process (nothing in attach mode); "" or what failed.
  std::string start_all();
  // Restarts the processes that exited; "" or an error when a robot used up
  // its restarts. on_restart(i) is told about each restart.
  std::string supervise();
  void set_on_restart(std::function<void(std::size_t)> on_restart) {
    on_restart_ = std::move(on_restart);
  }
  // SIGTERM to every process, waits up to timeout_s for each, then SIGKILL;
  // "" or which robots did not stop cleanly (exit status other than 0).
  std::string stop_all(double timeout_s);

  // Sends `signal` to robot i's process; false if it is not running.
  bool signal(std::size_t i, int signal) noexcept;
  // Robot i's resident memory in KiB (/proc/PID/statm), -1 if not running.
  [[nodiscard]] long resident_kib(std::size_t i) const noexcept;

  [[nodiscard]] std::size_t robots() const noexcept { return robots_.size(); }
  [[nodiscard]] const FirmwareProcess& process(std::size_t i) const noexcept {
    return processes_[i];
  }
  [[nodiscard]] std::string config_path(std::size_t i) const;
  [[nodiscard]] std::string stats_path(std::size_t i) const;
  [[nodiscard]] std::string population_path(std::size_t i) const;
  [[nodiscard]] std::string map_path(std::size_t i) const;  // robot-ID.swmap
  [[nodiscard]] std::string log_path(std::size_t i) const;
  // The configuration text robot i gets (also for attach mode's hint).
  [[nodiscard]] std::string config_text(std::size_t i) const;
  // Writes manifest.json; "" or the error.
  std::string write_manifest() const;

 private:
  FirmwareFleet(FirmwareFleetSettings settings, std::span<const FirmwareRobot> robots);
  std::string start(std::size_t i);
  // Reaps robot i's process if it exited; true if it did.
  bool reap(std::size_t i, bool block);

  FirmwareFleetSettings settings_;
  std::vector<FirmwareRobot> robots_;
  std::vector<FirmwareProcess> processes_;
  std::function<void(std::size_t)> on_restart_;
  bool stopping_ = false;
  // The lifeline pipe (firmware_app --lifeline): its read end is each
  // process's descriptor kLifelineFd; the write end closes with the plant.
  static constexpr int kLifelineFd = 3;
  std::unique_ptr<Pipe> lifeline_;
};

}  // namespace swarm::sim::hil
