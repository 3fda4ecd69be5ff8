// The onboard program's configuration: one YAML file (firmware_app/config/
// has a commented example for a robot and one for HIL). Loading is a pure
// function of the file's text: every field is checked, and the first
// problem is reported as "FILE:LINE: what is wrong" (firmware_app exits 2).
// Unknown keys are errors too (a misspelt key must not silently fall back to
// a default). Relative paths in the file are taken relative to the file's
// folder. The ranges below are the ones the loader enforces;
// firmware_app/config/robot.yaml is the commented reference of every key.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "swarm/core/learning_navigator.hpp"
#include "swarm/core/rule_sharing.hpp"
#include "swarm/drivers/motor_driver.hpp"
#include "swarm/drivers/range_sensor_array.hpp"

namespace swarm::firmware_app {

// The navigator's population capacity (compile time; population_size <= it).
inline constexpr std::size_t kPopulationCapacity = 4096;
// The navigator the firmware runs (its capacity is kPopulationCapacity).
using FirmwareNavigator = core::XcsNavigator<kPopulationCapacity>;
// The largest learner.population_size: XCS keeps two of its slots free for
// the GA's children before deletion, so N <= kPopulationCapacity - 2.
inline constexpr std::size_t kMaxPopulationSize = kPopulationCapacity - 2;
// learner.population_size when the file does not set it.
inline constexpr std::size_t kDefaultPopulationSize = 2000;

// The navigator settings of a config without a learner section:
// core::default_navigator_settings() with N = kDefaultPopulationSize and the
// command range of the default motor limits.
inline core::NavigatorSettings default_firmware_navigator_settings() {
  core::NavigatorSettings s = core::default_navigator_settings();
  s.xcs.population_size = kDefaultPopulationSize;
  const drivers::MotorLimits limits;
  s.max_speed = limits.max_speed_mps;
  s.max_turn_rate = limits.max_omega_radps;
  return s;
}

// `count` sensor angles evenly spaced counter-clockwise from 0 (straight
// ahead), each wrapped to (-pi, pi]; entries from `count` on are 0.
std::array<double, drivers::kMaxRangeSensors> evenly_spaced_angles_rad(std::size_t count);

struct RobotSection {
  std::uint16_t id = 1;          // robot.id: 1..256, the swarm's robot id (DDS key)
  double radius_m = 0.2;         // robot.radius_m: (0, 10]; ranges are measured from the rim
  std::array<double, 2> goal{};  // robot.goal: [x, y] in metres, arena frame (required)
  double goal_radius_m = 0.3;    // robot.goal_radius_m: (0, 100]; at the goal within this
};

struct CanSection {
  std::string port = "socketcan:can0";  // can.port: socketcan:IFACE or sim:NAME[?...]
  std::uint8_t heartbeat_node = 1;      // can.heartbeat_node: 1..127, id 0x700 + node
  double heartbeat_period_s = 0.1;      // can.heartbeat_period_s: (0, 60]
};

struct SensorSection {
  // sensors.count (1..kMaxRangeSensors), sensors.max_range_m (checked by
  // RangeSensorArrayConfig::validate), sensors.stale_timeout_s and
  // sensors.pose_stale_timeout_s ([0.001, 60] s, stored in ns)
  drivers::RangeSensorArrayConfig array;
  // sensors.angles_deg: one angle per sensor, degrees counter-clockwise from
  // the heading, each in [-180, 180]; when absent, `count` sensors evenly
  // spaced from 0 (straight ahead) counter-clockwise.
  std::array<double, drivers::kMaxRangeSensors> angles_rad =
      evenly_spaced_angles_rad(drivers::RangeSensorArrayConfig{}.sensor_count);
};

// dds.security: DDS Security with this robot's identity (issue #10;
// scripts/make-swarm-security.sh makes the files). Paths are relative to the
// config file's folder. `directory` names an identity folder holding the
// six files under their standard names (identity_ca.pem, cert.pem, key.pem,
// permissions_ca.pem, governance.p7s, permissions.p7s, and identity_crl.pem
// when the folder has one); a file key given too overrides its file. While
// enabled every file must exist; identity_crl (the authority's revocation
// list, make-swarm-security.sh revoke|crl) is optional.
struct DdsSecuritySection {
  bool enabled = false;        // dds.security.enabled (default true when the section is given)
  std::string identity_ca;     // dds.security.identity_ca
  std::string certificate;     // dds.security.certificate
  std::string private_key;     // dds.security.private_key
  std::string permissions_ca;  // dds.security.permissions_ca
  std::string governance;      // dds.security.governance
  std::string permissions;     // dds.security.permissions
  std::string identity_crl;    // dds.security.identity_crl (optional)
  // dds.security.revocation_list_check_s: how often the node looks for a
  // new version of identity_crl and takes it into use (0: at start only;
  // else 0.1 .. 3600 s; SwarmNodeConfig::revocation_list_check_period_s).
  double revocation_list_check_s = 1.0;
};

struct DdsSection {
  bool enabled = true;              // dds.enabled
  std::uint32_t domain = 0;         // dds.domain: 0..232
  std::string partition = "swarm";  // dds.partition: 1..64 characters
  std::string profiles_file;        // dds.profiles_file: required and must exist while enabled
  std::string participant_profile = "swarm.participant";  // dds.participant_profile
  std::string discovery_server;  // dds.discovery_server: "" or ADDRESS:PORT
  DdsSecuritySection security;   // dds.security
};

enum class ClockSource : std::uint8_t {
  kMonotonic,  // control.clock: monotonic (a robot): clock_nanosleep on absolute deadlines
  kSync,       // control.clock: sync (HIL lock-step): one step per SYNC frame
};

struct ControlSection {
  double rate_hz = 100.0;  // control.rate_hz: [1, 10000]
  ClockSource clock = ClockSource::kMonotonic;
  double sync_timeout_s = 1.0;  // control.sync_timeout_s: (0, 60]; no SYNC this long -> fault
  double state_period_s = 0.1;  // control.state_period_s: (0, 60]; swarm/state publication
};

enum class LearnerMethod : std::uint8_t { kXcsGd, kXcs };

struct LearnerSection {
  LearnerMethod method = LearnerMethod::kXcsGd;  // learner.method: xcsgd | xcs
  // learner.population_size (1..kMaxPopulationSize, default
  // kDefaultPopulationSize), learner.seed, learner.beta, .gamma, .alpha,
  // .epsilon0, .nu, .theta_ga, .p_hash, .mu, .p_initial;
  // learner.decision_period_s; learner.explore_start, .explore_min,
  // .explore_decay; learner.swarm_fitness, learner.shield, learner.evade;
  // learner.guidance: map (steer by the way through the robot's own map,
  // core/guidance_map.hpp; the default) or goal (the goal's bearing);
  // learner.commit_motion (evaluation: a motion is not reversed at the next
  // decision, NavigatorSettings::commit_motion; default true);
  // learner.stall_recovery (evaluation, guidance map: a robot that came no
  // nearer its goal for 10 s moves towards its guidance point,
  // NavigatorSettings::stall_recovery; default true);
  // learner.movers (track moving obstacles and robots and mask the motions
  // that would meet one, NavigatorSettings::movers; default false);
  // learner.crossing_gate (with movers and guidance map: learn the lanes of
  // movers that go to and fro and time the crossing of one instead of the
  // learner, core::enable_crossing_gate; default false).
  // decision_period_s is (0, 60] and at least one control period.
  // Defaults: default_firmware_navigator_settings(). The loader also sets
  // xcs.gradient_descent from `method`, xcs.p_explr from explore_start, and
  // max_speed / max_turn_rate from safety.max_speed_mps / max_omega_radps
  // (the navigator's command range is the motor limits).
  core::NavigatorSettings navigator = default_firmware_navigator_settings();
  bool evaluation = false;  // learner.evaluation: exploit only, no learning
  bool share_rules = true;  // learner.share_rules
  // learner.sharing.publish_period_s, .rules_per_publication,
  // .min_experience, .max_error, .max_taken_per_decision, .fitness_scale
  core::RuleSharingSettings sharing;
};

struct PersistenceSection {
  std::string population_file;  // persistence.population_file: "" = do not persist
  // persistence.map_file: the robot's map (core/map_codec.hpp), saved with
  // the population and loaded at start; "" = do not persist
  std::string map_file;
  double save_interval_s = 30.0;  // persistence.save_interval_s: [1, 86400]
};

struct SafetySection {
  // safety.max_speed_mps, .max_omega_radps, .max_acceleration_mps2,
  // .max_angular_acceleration_radps2, .max_command_interval_s (checked by
  // MotorLimits::validate)
  drivers::MotorLimits motor;
  // safety.resume_after_s: [0, 60]; healthy this long after a fault before
  // driving again.
  double resume_after_s = 0.5;
  // safety.min_range_m: a reading closer than this (from the rim) is a
  // proximity fault (safe stop) until it clears; 0 disables. [0, 10] and
  // below sensors.max_range_m.
  double min_range_m = 0.0;
  // safety.boot_grace_s: [0, 600]; at start-up, nothing heard yet is idle,
  // not a fault, this long. Absent (negative here): the longer of the
  // sensors' two stale timeouts.
  double boot_grace_s = -1.0;
};

struct RealtimeSection {
  bool lock_memory = true;  // realtime.lock_memory: mlockall(MCL_CURRENT | MCL_FUTURE)
  int fifo_priority = 0;    // realtime.fifo_priority: 0 = SCHED_OTHER, 1..99 SCHED_FIFO
  int cpu = -1;             // realtime.cpu: -1 = any, else 0..1023, the CPU of the control thread
  bool require = false;     // realtime.require: fail at start instead of warning and falling back
};

struct FirmwareConfig {
  std::string source_path;  // the file it was read from
  RobotSection robot;
  CanSection can;
  SensorSection sensors;
  DdsSection dds;
  ControlSection control;
  LearnerSection learner;
  PersistenceSection persistence;
  SafetySection safety;
  RealtimeSection realtime;
};

struct ConfigResult {
  FirmwareConfig config;
  std::string error;  // "FILE:LINE: what is wrong"; empty on success
  explicit operator bool() const noexcept { return error.empty(); }
};

// Parses and validates `text` as read from `path` (path names the file in
// messages and anchors relative paths).
ConfigResult parse_firmware_config(std::string_view text, const std::string& path);
// Reads the file and parses it; an unreadable file is "FILE: cannot read: why".
ConfigResult load_firmware_config(const std::string& path);

}  // namespace swarm::firmware_app
