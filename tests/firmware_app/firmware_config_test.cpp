#include "swarm/firmware_app/firmware_config.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

namespace swarm::firmware_app {
namespace {

constexpr double kDegree = std::numbers::pi / 180.0;

// Inline configs are "read" from the example folder, so that the profiles
// path of the examples resolves to the repository's profiles file.
const std::string kConfigDir = SWARM_SOURCE_DIR "/firmware_app/config";
const std::string kConfigPath = kConfigDir + "/inline.yaml";
const std::string kProfilesFile = SWARM_SOURCE_DIR "/transport/profiles/swarm_profiles.xml";

// Lines 1 to 5; a test's own sections start at line 6.
const std::string kBase =
    "robot:\n"
    "  id: 1\n"
    "  goal: [1, 2]\n"
    "dds:\n"
    "  profiles_file: ../../transport/profiles/swarm_profiles.xml\n";

ConfigResult parse(const std::string& text) {
  return parse_firmware_config(text, kConfigPath);
}

// The error is at `line` and contains every one of `parts`.
::testing::AssertionResult rejected_at(const std::string& text, int line,
                                       std::initializer_list<std::string_view> parts) {
  const ConfigResult result = parse(text);
  if (result)
    return ::testing::AssertionFailure() << "accepted:\n" << text;
  const std::string prefix = kConfigPath + ":" + std::to_string(line) + ": ";
  if (result.error.rfind(prefix, 0) != 0)
    return ::testing::AssertionFailure()
           << "error '" << result.error << "' is not at line " << line;
  for (std::string_view part : parts) {
    if (result.error.find(part) == std::string::npos)
      return ::testing::AssertionFailure()
             << "error '" << result.error << "' does not say '" << part << "'";
  }
  return ::testing::AssertionSuccess() << result.error;
}

TEST(FirmwareConfig, ReadsEveryKey) {
  const std::string text = R"(robot:
  id: 256
  radius_m: 0.25
  goal: [-3.5, 7]
  goal_radius_m: 0.4
can:
  port: socketcan:vcan3
  heartbeat_node: 127
  heartbeat_period_s: 0.25
sensors:
  count: 4
  max_range_m: 3.5
  stale_timeout_s: 0.15
  pose_stale_timeout_s: 0.3
  angles_deg: [0, 90, 180, -90]
dds:
  enabled: true
  domain: 232
  partition: swarm-b
  profiles_file: ../../transport/profiles/swarm_profiles.xml
  participant_profile: swarm.participant.loopback
  discovery_server: 127.0.0.1:11811
control:
  rate_hz: 250
  clock: sync
  sync_timeout_s: 2.5
  state_period_s: 0.2
learner:
  method: xcs
  population_size: 4094
  seed: 18446744073709551615
  beta: 0.15
  gamma: 0.9
  alpha: 0.2
  epsilon0: 5
  nu: 4
  theta_ga: 30
  p_hash: 0.5
  mu: 0.02
  p_initial: 100
  decision_period_s: 0.25
  explore_start: 0.4
  explore_min: 0.05
  explore_decay: 0.9
  swarm_fitness: true
  shield: false
  evade: false
  guidance: goal
  commit_motion: false
  stall_recovery: false
  movers: true
  evaluation: true
  share_rules: false
  sharing:
    publish_period_s: 1.5
    rules_per_publication: 16
    min_experience: 10
    max_error: 20
    max_taken_per_decision: 2
    fitness_scale: 0.5
persistence:
  population_file: pops/robot.pop
  save_interval_s: 60
safety:
  max_speed_mps: 1.5
  max_omega_radps: 3
  max_acceleration_mps2: 2
  max_angular_acceleration_radps2: 5
  max_command_interval_s: 0.2
  resume_after_s: 1
  min_range_m: 0.1
  boot_grace_s: 2.5
realtime:
  lock_memory: false
  fifo_priority: 99
  cpu: 3
  require: true
)";
  const ConfigResult result = parse(text);
  ASSERT_TRUE(result) << result.error;
  const FirmwareConfig& c = result.config;
  EXPECT_EQ(c.source_path, kConfigPath);
  EXPECT_EQ(c.robot.id, 256);
  EXPECT_DOUBLE_EQ(c.robot.radius_m, 0.25);
  EXPECT_DOUBLE_EQ(c.robot.goal[0], -3.5);
  EXPECT_DOUBLE_EQ(c.robot.goal[1], 7.0);
  EXPECT_DOUBLE_EQ(c.robot.goal_radius_m, 0.4);

  EXPECT_EQ(c.can.port, "socketcan:vcan3");
  EXPECT_EQ(c.can.heartbeat_node, 127);
  EXPECT_DOUBLE_EQ(c.can.heartbeat_period_s, 0.25);

  EXPECT_EQ(c.sensors.array.sensor_count, 4);
  EXPECT_DOUBLE_EQ(c.sensors.array.max_range_m, 3.5);
  EXPECT_EQ(c.sensors.array.range_stale_timeout_ns, 150'000'000);
  EXPECT_EQ(c.sensors.array.pose_stale_timeout_ns, 300'000'000);
  EXPECT_DOUBLE_EQ(c.sensors.angles_rad[0], 0.0);
  EXPECT_DOUBLE_EQ(c.sensors.angles_rad[1], 90 * kDegree);
  EXPECT_DOUBLE_EQ(c.sensors.angles_rad[2], 180 * kDegree);
  EXPECT_DOUBLE_EQ(c.sensors.angles_rad[3], -90 * kDegree);
  EXPECT_DOUBLE_EQ(c.sensors.angles_rad[4], 0.0);

  EXPECT_TRUE(c.dds.enabled);
  EXPECT_EQ(c.dds.domain, 232U);
  EXPECT_EQ(c.dds.partition, "swarm-b");
  EXPECT_EQ(c.dds.profiles_file, kProfilesFile);
  EXPECT_EQ(c.dds.participant_profile, "swarm.participant.loopback");
  EXPECT_EQ(c.dds.discovery_server, "127.0.0.1:11811");

  EXPECT_DOUBLE_EQ(c.control.rate_hz, 250.0);
  EXPECT_EQ(c.control.clock, ClockSource::kSync);
  EXPECT_DOUBLE_EQ(c.control.sync_timeout_s, 2.5);
  EXPECT_DOUBLE_EQ(c.control.state_period_s, 0.2);

  const core::NavigatorSettings& nav = c.learner.navigator;
  EXPECT_EQ(c.learner.method, LearnerMethod::kXcs);
  EXPECT_FALSE(nav.xcs.gradient_descent);
  EXPECT_EQ(nav.xcs.population_size, 4094U);
  EXPECT_EQ(nav.xcs.seed, 18446744073709551615ULL);
  EXPECT_DOUBLE_EQ(nav.xcs.beta, 0.15);
  EXPECT_DOUBLE_EQ(nav.xcs.gamma, 0.9);
  EXPECT_DOUBLE_EQ(nav.xcs.alpha, 0.2);
  EXPECT_DOUBLE_EQ(nav.xcs.epsilon0, 5.0);
  EXPECT_DOUBLE_EQ(nav.xcs.nu, 4.0);
  EXPECT_DOUBLE_EQ(nav.xcs.theta_ga, 30.0);
  EXPECT_DOUBLE_EQ(nav.xcs.p_hash, 0.5);
  EXPECT_DOUBLE_EQ(nav.xcs.mu, 0.02);
  EXPECT_DOUBLE_EQ(nav.xcs.p_initial, 100.0);
  EXPECT_DOUBLE_EQ(nav.decision_period, 0.25);
  EXPECT_DOUBLE_EQ(nav.explore_start, 0.4);
  EXPECT_DOUBLE_EQ(nav.xcs.p_explr, 0.4);
  EXPECT_DOUBLE_EQ(nav.explore_min, 0.05);
  EXPECT_DOUBLE_EQ(nav.explore_decay, 0.9);
  EXPECT_TRUE(nav.swarm_fitness);
  EXPECT_FALSE(nav.shield);
  EXPECT_FALSE(nav.evade);
  EXPECT_FALSE(nav.guidance.enabled);
  EXPECT_FALSE(nav.commit_motion);
  EXPECT_FALSE(nav.stall_recovery);
  EXPECT_TRUE(nav.movers.enabled);
  EXPECT_TRUE(c.learner.evaluation);
  EXPECT_FALSE(c.learner.share_rules);
  EXPECT_DOUBLE_EQ(c.learner.sharing.publish_period, 1.5);
  EXPECT_EQ(c.learner.sharing.rules_per_publication, 16U);
  EXPECT_EQ(c.learner.sharing.min_experience, 10U);
  EXPECT_DOUBLE_EQ(c.learner.sharing.max_error, 20.0);
  EXPECT_EQ(c.learner.sharing.max_taken_per_decision, 2U);
  EXPECT_DOUBLE_EQ(c.learner.sharing.fitness_scale, 0.5);
  // The navigator's command range is the motor limits.
  EXPECT_DOUBLE_EQ(nav.max_speed, 1.5);
  EXPECT_DOUBLE_EQ(nav.max_turn_rate, 3.0);
  EXPECT_FALSE(FirmwareNavigator::validate(nav).has_value());

  EXPECT_EQ(c.persistence.population_file, kConfigDir + "/pops/robot.pop");
  EXPECT_DOUBLE_EQ(c.persistence.save_interval_s, 60.0);

  EXPECT_DOUBLE_EQ(c.safety.motor.max_speed_mps, 1.5);
  EXPECT_DOUBLE_EQ(c.safety.motor.max_omega_radps, 3.0);
  EXPECT_DOUBLE_EQ(c.safety.motor.max_acceleration_mps2, 2.0);
  EXPECT_DOUBLE_EQ(c.safety.motor.max_angular_acceleration_radps2, 5.0);
  EXPECT_DOUBLE_EQ(c.safety.motor.max_command_interval_s, 0.2);
  EXPECT_DOUBLE_EQ(c.safety.resume_after_s, 1.0);
  EXPECT_DOUBLE_EQ(c.safety.min_range_m, 0.1);
  EXPECT_DOUBLE_EQ(c.safety.boot_grace_s, 2.5);

  EXPECT_FALSE(c.realtime.lock_memory);
  EXPECT_EQ(c.realtime.fifo_priority, 99);
  EXPECT_EQ(c.realtime.cpu, 3);
  EXPECT_TRUE(c.realtime.require);
}

TEST(FirmwareConfig, AbsentKeysKeepTheDefaults) {
  const ConfigResult result = parse(kBase);
  ASSERT_TRUE(result) << result.error;
  const FirmwareConfig& c = result.config;
  const FirmwareConfig d;
  EXPECT_EQ(c.robot.id, 1);
  EXPECT_DOUBLE_EQ(c.robot.radius_m, d.robot.radius_m);
  EXPECT_DOUBLE_EQ(c.robot.goal_radius_m, d.robot.goal_radius_m);
  EXPECT_EQ(c.can.port, "socketcan:can0");
  EXPECT_EQ(c.can.heartbeat_node, d.can.heartbeat_node);
  EXPECT_DOUBLE_EQ(c.can.heartbeat_period_s, d.can.heartbeat_period_s);
  EXPECT_EQ(c.sensors.array.sensor_count, 24);
  EXPECT_DOUBLE_EQ(c.sensors.array.max_range_m, d.sensors.array.max_range_m);
  EXPECT_EQ(c.sensors.array.range_stale_timeout_ns, d.sensors.array.range_stale_timeout_ns);
  EXPECT_EQ(c.sensors.array.pose_stale_timeout_ns, d.sensors.array.pose_stale_timeout_ns);
  EXPECT_EQ(c.sensors.angles_rad, d.sensors.angles_rad);
  EXPECT_DOUBLE_EQ(c.sensors.angles_rad[6], 90 * kDegree);    // 24 sensors, 15 degrees apart
  EXPECT_DOUBLE_EQ(c.sensors.angles_rad[12], 180 * kDegree);  // wrapped to (-180, 180]
  EXPECT_DOUBLE_EQ(c.sensors.angles_rad[18], -90 * kDegree);
  EXPECT_TRUE(c.dds.enabled);
  EXPECT_EQ(c.dds.domain, 0U);
  EXPECT_EQ(c.dds.partition, "swarm");
  EXPECT_EQ(c.dds.participant_profile, "swarm.participant");
  EXPECT_EQ(c.dds.discovery_server, "");
  EXPECT_DOUBLE_EQ(c.control.rate_hz, 100.0);
  EXPECT_EQ(c.control.clock, ClockSource::kMonotonic);
  EXPECT_DOUBLE_EQ(c.control.sync_timeout_s, d.control.sync_timeout_s);
  EXPECT_DOUBLE_EQ(c.control.state_period_s, d.control.state_period_s);
  EXPECT_EQ(c.learner.method, LearnerMethod::kXcsGd);
  EXPECT_TRUE(c.learner.navigator.xcs.gradient_descent);
  EXPECT_EQ(c.learner.navigator.xcs.population_size, kDefaultPopulationSize);
  EXPECT_EQ(c.learner.navigator.xcs.population_size, 2000U);
  EXPECT_EQ(c.learner.navigator.xcs.seed, d.learner.navigator.xcs.seed);
  EXPECT_DOUBLE_EQ(c.learner.navigator.xcs.beta, core::default_navigator_settings().xcs.beta);
  EXPECT_DOUBLE_EQ(c.learner.navigator.decision_period,
                   core::default_navigator_settings().decision_period);
  EXPECT_DOUBLE_EQ(c.learner.navigator.max_speed, d.safety.motor.max_speed_mps);
  EXPECT_DOUBLE_EQ(c.learner.navigator.max_turn_rate, d.safety.motor.max_omega_radps);
  EXPECT_TRUE(c.learner.navigator.guidance.enabled);  // learner.guidance: map
  EXPECT_TRUE(c.learner.navigator.commit_motion);
  EXPECT_TRUE(c.learner.navigator.stall_recovery);
  EXPECT_FALSE(c.learner.evaluation);
  EXPECT_TRUE(c.learner.share_rules);
  EXPECT_EQ(c.learner.sharing.rules_per_publication, d.learner.sharing.rules_per_publication);
  EXPECT_EQ(c.persistence.population_file, "");
  EXPECT_EQ(c.persistence.map_file, "") << "no map persisted unless asked";
  EXPECT_DOUBLE_EQ(c.persistence.save_interval_s, 30.0);
  EXPECT_DOUBLE_EQ(c.safety.motor.max_speed_mps, d.safety.motor.max_speed_mps);
  EXPECT_DOUBLE_EQ(c.safety.resume_after_s, d.safety.resume_after_s);
  EXPECT_DOUBLE_EQ(c.safety.min_range_m, 0.0);
  EXPECT_LT(c.safety.boot_grace_s, 0.0);  // absent: the stale timeouts
  EXPECT_TRUE(c.realtime.lock_memory);
  EXPECT_EQ(c.realtime.fifo_priority, 0);
  EXPECT_EQ(c.realtime.cpu, -1);
  EXPECT_FALSE(c.realtime.require);
  // The defaults themselves are usable.
  EXPECT_FALSE(d.safety.motor.validate().has_value());
  EXPECT_FALSE(d.sensors.array.validate().has_value());
  EXPECT_FALSE(FirmwareNavigator::validate(d.learner.navigator).has_value());
}

TEST(FirmwareConfig, WithoutDdsNoProfilesFileIsNeeded) {
  const ConfigResult result = parse("robot: {id: 2, goal: [0, 0]}\ndds: {enabled: false}\n");
  ASSERT_TRUE(result) << result.error;
  EXPECT_FALSE(result.config.dds.enabled);
  EXPECT_EQ(result.config.dds.profiles_file, "");
}

TEST(FirmwareConfig, LoadsTheRobotExample) {
  const ConfigResult result = load_firmware_config(kConfigDir + "/robot.yaml");
  ASSERT_TRUE(result) << result.error;
  const FirmwareConfig& c = result.config;
  EXPECT_EQ(c.can.port, "socketcan:can0");
  EXPECT_TRUE(c.dds.enabled);
  EXPECT_EQ(c.dds.profiles_file, kProfilesFile);
  EXPECT_EQ(c.dds.participant_profile, "swarm.participant");
  EXPECT_EQ(c.persistence.population_file, "/var/lib/swarm/robot-1.pop");
  EXPECT_EQ(c.persistence.map_file, "/var/lib/swarm/robot-1.swmap");
  EXPECT_EQ(c.realtime.fifo_priority, 80);
  EXPECT_EQ(c.realtime.cpu, 1);
  EXPECT_DOUBLE_EQ(c.control.rate_hz, 100.0);
  EXPECT_EQ(c.control.clock, ClockSource::kMonotonic);
  EXPECT_EQ(c.learner.method, LearnerMethod::kXcsGd);
  EXPECT_EQ(c.sensors.array.sensor_count, 8);
  EXPECT_DOUBLE_EQ(c.sensors.angles_rad[5], -135 * kDegree);
}

TEST(FirmwareConfig, LoadsTheHilExample) {
  const ConfigResult result = load_firmware_config(kConfigDir + "/hil.yaml");
  ASSERT_TRUE(result) << result.error;
  const FirmwareConfig& c = result.config;
  EXPECT_EQ(c.can.port.rfind("sim:robot1", 0), 0U);
  EXPECT_EQ(c.dds.profiles_file, kProfilesFile);
  EXPECT_EQ(c.dds.participant_profile, "swarm.participant.loopback");
  EXPECT_EQ(c.control.clock, ClockSource::kSync);
  EXPECT_EQ(c.persistence.population_file, kConfigDir + "/robot-1.pop");
  EXPECT_EQ(c.persistence.map_file, kConfigDir + "/robot-1.swmap");
}

TEST(FirmwareConfig, RelativePathsAreTakenFromTheConfigsFolder) {
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) /
                                    ("firmware_config_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir / "etc");
  std::ofstream(dir / "profiles.xml") << "<dds/>\n";
  std::ofstream(dir / "etc" / "robot.yaml") << "robot: {id: 3, goal: [1, 1]}\n"
                                               "dds: {profiles_file: ../profiles.xml}\n"
                                               "persistence: {population_file: state/r3.pop, "
                                               "map_file: state/r3.swmap}\n";
  const ConfigResult result = load_firmware_config((dir / "etc" / "robot.yaml").string());
  EXPECT_TRUE(result) << result.error;
  EXPECT_EQ(result.config.dds.profiles_file, (dir / "profiles.xml").string());
  EXPECT_EQ(result.config.persistence.population_file, (dir / "etc" / "state" / "r3.pop").string());
  EXPECT_EQ(result.config.persistence.map_file, (dir / "etc" / "state" / "r3.swmap").string());
  // An absolute path is kept as it is.
  const ConfigResult absolute =
      parse("robot: {id: 1, goal: [0, 0]}\ndds: {profiles_file: " + kProfilesFile + "}\n");
  EXPECT_TRUE(absolute) << absolute.error;
  EXPECT_EQ(absolute.config.dds.profiles_file, kProfilesFile);
  std::filesystem::remove_all(dir);
}

TEST(FirmwareConfig, AnUnreadableFileSaysWhy) {
  const ConfigResult result = load_firmware_config("/nonexistent/robot.yaml");
  ASSERT_FALSE(result);
  EXPECT_EQ(result.error, "/nonexistent/robot.yaml: cannot read: No such file or directory");
}

// --- rejections: each names the line, the key, the value and what is allowed ---

TEST(FirmwareConfigRejects, YamlSyntaxErrors) {
  EXPECT_TRUE(rejected_at("robot:\n  id: 1\n  goal: [1, 2\n", 4, {"YAML syntax"}));
  EXPECT_TRUE(rejected_at(kBase + "can:\n  port: [sim:a\n", 8, {"YAML syntax"}));
  EXPECT_TRUE(rejected_at("robot: {id: 1, goal: [1, 2]}\n  bad: indent\n", 2, {"YAML syntax"}));
}

TEST(FirmwareConfigRejects, EmptyAndNonMapFiles) {
  EXPECT_TRUE(rejected_at("", 1, {"empty config"}));
  EXPECT_TRUE(rejected_at("# only a comment\n", 1, {"empty config"}));
  EXPECT_TRUE(rejected_at("- robot\n", 1, {"must be a map of sections", "robot, can, sensors"}));
  EXPECT_TRUE(rejected_at("just text\n", 1, {"must be a map of sections"}));
}

TEST(FirmwareConfigRejects, UnknownKeysNamingTheAllowedOnes) {
  EXPECT_TRUE(rejected_at(kBase + "contorl:\n  rate_hz: 100\n", 6,
                          {"contorl: unknown key",
                           "allowed at the top level: robot, can, sensors, "
                           "dds, control, learner, persistence, safety, "
                           "realtime"}));
  EXPECT_TRUE(rejected_at(
      kBase + "can:\n  port: socketcan:can0\n  heartbeat: 1\n", 8,
      {"can.heartbeat: unknown key", "allowed in can: port, heartbeat_node, heartbeat_period_s"}));
  EXPECT_TRUE(rejected_at(kBase + "learner:\n  sharing:\n    period: 1\n", 8,
                          {"learner.sharing.period: unknown key", "publish_period_s"}));
  EXPECT_TRUE(rejected_at("robot:\n  id: 1\n  goal: [0, 0]\n  name: r1\n", 4,
                          {"robot.name: unknown key", "id, radius_m, goal, goal_radius_m"}));
}

TEST(FirmwareConfigRejects, DuplicateAndEmptyKeysAndBadSections) {
  EXPECT_TRUE(rejected_at(kBase + "control:\n  rate_hz: 100\n  rate_hz: 200\n", 8,
                          {"control.rate_hz: duplicate key (first on line 7)"}));
  EXPECT_TRUE(rejected_at(kBase + "can:\n  heartbeat_node:\n  port: sim:a\n", 7,
                          {"can.heartbeat_node: has no value"}));
  EXPECT_TRUE(
      rejected_at(kBase + "realtime: 5\n", 6, {"realtime: must be a map of", "fifo_priority"}));
  EXPECT_TRUE(rejected_at(kBase + "can:\n  [a, b]: 1\n", 7, {"can: keys must be plain names"}));
  EXPECT_TRUE(rejected_at(kBase + "safety:\n", 6, {"safety: has no value"}));
}

TEST(FirmwareConfigRejects, MissingRobotIdOrGoal) {
  EXPECT_TRUE(
      rejected_at("can:\n  port: sim:a\n", 1, {"robot: missing", "robot.id and robot.goal"}));
  EXPECT_TRUE(rejected_at("can: {port: sim:a}\nrobot:\n  goal: [1, 2]\n", 2,
                          {"robot.id: missing", "1..256"}));
  EXPECT_TRUE(rejected_at("robot:\n  id: 4\n", 1, {"robot.goal: missing", "[x, y]"}));
  EXPECT_TRUE(rejected_at("robot:\n  id: 4\n  goal: [1, 2, 3]\n", 3,
                          {"robot.goal: must be a point [x, y] in metres, got a list of 3"}));
  EXPECT_TRUE(
      rejected_at("robot:\n  id: 4\n  goal: 1\n", 3, {"robot.goal: must be a point", "got '1'"}));
}

TEST(FirmwareConfigRejects, WrongTypes) {
  EXPECT_TRUE(rejected_at("robot:\n  id: 1\n  goal: [1, 2]\n  radius_m: wide\n", 4,
                          {"robot.radius_m: must be a finite number, got 'wide'"}));
  EXPECT_TRUE(rejected_at("robot:\n  id: one\n  goal: [1, 2]\n", 2,
                          {"robot.id: must be a whole number in [1, 256], got 'one'"}));
  EXPECT_TRUE(rejected_at("robot:\n  id: 1.5\n  goal: [1, 2]\n", 2,
                          {"robot.id: must be a whole number", "got '1.5'"}));
  EXPECT_TRUE(rejected_at("robot:\n  id: 1\n  goal: [1, north]\n", 3,
                          {"robot.goal[1] (y): must be a finite number, got 'north'"}));
  EXPECT_TRUE(rejected_at(kBase + "control:\n  rate_hz: [100]\n", 7,
                          {"control.rate_hz: must be a number, got a list"}));
  EXPECT_TRUE(rejected_at(kBase + "realtime:\n  lock_memory: yes\n", 7,
                          {"realtime.lock_memory: must be true or false, got 'yes'"}));
  EXPECT_TRUE(rejected_at(kBase + "can:\n  port: {iface: can0}\n", 7,
                          {"can.port: must be text, got a map"}));
  EXPECT_TRUE(
      rejected_at(kBase + "learner:\n  seed: -1\n", 7, {"learner.seed: must be a whole number"}));
}

TEST(FirmwareConfigRejects, NanAndInfinity) {
  for (const char* bad : {".nan", "nan", ".inf", "-.inf", "inf", "1e999", "+-1"}) {
    EXPECT_TRUE(rejected_at(kBase + "control:\n  rate_hz: " + bad + "\n", 7,
                            {"control.rate_hz: must be a finite number", bad}))
        << bad;
  }
  EXPECT_TRUE(rejected_at(kBase + "safety:\n  max_speed_mps: .nan\n", 7,
                          {"safety.max_speed_mps: must be a finite number, got '.nan'"}));
  EXPECT_TRUE(rejected_at(kBase + "learner:\n  beta: .inf\n", 7,
                          {"learner.beta: must be a finite number, got '.inf'"}));
}

TEST(FirmwareConfigRejects, OutOfRangeIntegers) {
  EXPECT_TRUE(rejected_at("robot:\n  id: 70000\n  goal: [1, 2]\n", 2,
                          {"robot.id: must be in [1, 256], got 70000"}));
  EXPECT_TRUE(rejected_at("robot:\n  id: 257\n  goal: [1, 2]\n", 2,
                          {"robot.id: must be in [1, 256], got 257"}));
  EXPECT_TRUE(rejected_at("robot:\n  id: 0\n  goal: [1, 2]\n", 2,
                          {"robot.id: must be in [1, 256], got 0"}));
  EXPECT_TRUE(rejected_at("robot:\n  id: 99999999999999999999999\n  goal: [1, 2]\n", 2,
                          {"robot.id: must be in [1, 256]"}));
  EXPECT_TRUE(rejected_at(kBase + "can:\n  heartbeat_node: 0\n", 7,
                          {"can.heartbeat_node: must be in [1, 127], got 0"}));
  EXPECT_TRUE(rejected_at(kBase + "can:\n  heartbeat_node: 128\n", 7,
                          {"can.heartbeat_node: must be in [1, 127], got 128"}));
  EXPECT_TRUE(
      rejected_at(kBase + "  domain: 233\n", 6, {"dds.domain: must be in [0, 232], got 233"}));
  EXPECT_TRUE(rejected_at(kBase + "sensors:\n  count: 33\n", 7,
                          {"sensors.count: must be in [1, 32], got 33"}));
  EXPECT_TRUE(rejected_at(kBase + "learner:\n  sharing:\n    rules_per_publication: 17\n", 8,
                          {"learner.sharing.rules_per_publication: must be in [1, 16], got 17"}));
}

TEST(FirmwareConfigRejects, PopulationBeyondCapacity) {
  EXPECT_TRUE(rejected_at(kBase + "learner:\n  population_size: 4097\n", 7,
                          {"learner.population_size: must be in [1, 4094], got 4097"}));
  EXPECT_TRUE(rejected_at(kBase + "learner:\n  population_size: 4095\n", 7,
                          {"learner.population_size: must be in [1, 4094]"}));
  EXPECT_TRUE(rejected_at(kBase + "learner:\n  population_size: 0\n", 7,
                          {"learner.population_size: must be in [1, 4094], got 0"}));
}

TEST(FirmwareConfigRejects, SensorAngles) {
  EXPECT_TRUE(
      rejected_at(kBase + "sensors:\n  count: 4\n  angles_deg: [0, 90, 180]\n", 8,
                  {"sensors.angles_deg: has 3 angles", "one per sensor (sensors.count = 4)"}));
  // Without a count the default (24) applies.
  EXPECT_TRUE(rejected_at(kBase + "sensors:\n  angles_deg: [0, 90]\n", 7,
                          {"sensors.angles_deg: has 2 angles", "sensors.count = 24"}));
  EXPECT_TRUE(rejected_at(kBase + "sensors:\n  count: 2\n  angles_deg:\n    - 0\n    - 200\n", 10,
                          {"sensors.angles_deg[1]: must be in [-180, 180] degrees, got 200"}));
  EXPECT_TRUE(rejected_at(kBase + "sensors:\n  count: 2\n  angles_deg: 90\n", 8,
                          {"sensors.angles_deg: must be a list of 2 angles"}));
}

TEST(FirmwareConfigRejects, SensorArrayLimitsFromTheDriver) {
  // RangeSensorArrayConfig::validate(), mapped onto the key's line.
  EXPECT_TRUE(rejected_at(kBase + "sensors:\n  count: 8\n  max_range_m: 100\n", 8,
                          {"sensors.max_range_m: must be in (0, 60", "got 100"}));
  EXPECT_TRUE(rejected_at(kBase + "sensors:\n  max_range_m: 0\n", 7,
                          {"sensors.max_range_m: must be in (0,"}));
  EXPECT_TRUE(rejected_at(kBase + "sensors:\n  stale_timeout_s: 0\n", 7,
                          {"sensors.stale_timeout_s: must be in [0.001, 60] s, got 0"}));
}

TEST(FirmwareConfigRejects, DdsSettings) {
  EXPECT_TRUE(rejected_at(kBase + "  partition: \"\"\n", 6, {"dds.partition: must not be empty"}));
  EXPECT_TRUE(
      rejected_at(kBase + "  partition: " + std::string(65, 'p') + "\n", 6,
                  {"dds.partition: the swarm's name must have 1 to 64 characters, got 65"}));
  EXPECT_TRUE(rejected_at(kBase + "  participant_profile: \"\"\n", 6,
                          {"dds.participant_profile: must not be empty"}));
  EXPECT_TRUE(
      rejected_at(kBase + "  discovery_server: localhost\n", 6,
                  {"dds.discovery_server: must be \"\" or IPV4-ADDRESS:PORT", "'localhost'"}));
  EXPECT_TRUE(rejected_at(kBase + "  discovery_server: 10.0.0.1:70000\n", 6,
                          {"dds.discovery_server", "'10.0.0.1:70000'"}));
  EXPECT_TRUE(rejected_at(kBase + "  enabled: maybe\n", 6, {"dds.enabled: must be true or false"}));
}

TEST(FirmwareConfigRejects, ProfilesFileMustExistWhileDdsIsEnabled) {
  const std::string missing = kConfigDir + "/no-such-profiles.xml";
  EXPECT_TRUE(
      rejected_at("robot: {id: 1, goal: [1, 2]}\n"
                  "dds:\n"
                  "  enabled: true\n"
                  "  profiles_file: no-such-profiles.xml\n",
                  4,
                  {"dds.profiles_file: no such file: " + missing,
                   "'no-such-profiles.xml' from the config's folder"}));
  // A folder is not a profiles file.
  EXPECT_TRUE(rejected_at("robot: {id: 1, goal: [1, 2]}\ndds:\n  profiles_file: .\n", 3,
                          {"dds.profiles_file: no such file: " + kConfigDir}));
  // Required while enabled, also when the dds section is left out.
  EXPECT_TRUE(rejected_at("robot: {id: 1, goal: [1, 2]}\n", 1,
                          {"dds.profiles_file: required while dds.enabled is true"}));
  EXPECT_TRUE(rejected_at("robot: {id: 1, goal: [1, 2]}\ndds:\n  domain: 3\n", 2,
                          {"dds.profiles_file: required"}));
  // Not checked while DDS is off.
  EXPECT_TRUE(parse("robot: {id: 1, goal: [1, 2]}\ndds: {enabled: false, profiles_file: x.xml}\n"));
}

// An identity folder with the six files under their standard names (their
// contents are the security plugins' to check, not the config's).
class IdentityFolder {
 public:
  IdentityFolder()
      : path_(std::filesystem::temp_directory_path() /
              ("firmware-config-identity-" + std::to_string(::getpid()))) {
    std::filesystem::create_directories(path_);
    for (const char* name : {"identity_ca.pem", "cert.pem", "key.pem", "permissions_ca.pem",
                             "governance.p7s", "permissions.p7s", "other-cert.pem"}) {
      std::ofstream(path_ / name) << "x\n";
    }
  }
  ~IdentityFolder() {
    std::error_code error;
    std::filesystem::remove_all(path_, error);
  }
  IdentityFolder(const IdentityFolder&) = delete;
  IdentityFolder& operator=(const IdentityFolder&) = delete;
  [[nodiscard]] std::string path() const { return path_.string(); }
  [[nodiscard]] std::string file(const char* name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

TEST(FirmwareConfig, DdsSecurityFromAnIdentityFolder) {
  const IdentityFolder folder;
  const ConfigResult result = parse(kBase + "  security:\n    directory: " + folder.path() + "\n");
  ASSERT_TRUE(result) << result.error;
  const DdsSecuritySection& security = result.config.dds.security;
  EXPECT_TRUE(security.enabled);
  EXPECT_EQ(security.identity_ca, folder.file("identity_ca.pem"));
  EXPECT_EQ(security.certificate, folder.file("cert.pem"));
  EXPECT_EQ(security.private_key, folder.file("key.pem"));
  EXPECT_EQ(security.permissions_ca, folder.file("permissions_ca.pem"));
  EXPECT_EQ(security.governance, folder.file("governance.p7s"));
  EXPECT_EQ(security.permissions, folder.file("permissions.p7s"));

  // A file key overrides its file of the folder.
  const ConfigResult overridden =
      parse(kBase + "  security:\n    directory: " + folder.path() +
            "\n    certificate: " + folder.file("other-cert.pem") + "\n");
  ASSERT_TRUE(overridden) << overridden.error;
  EXPECT_EQ(overridden.config.dds.security.certificate, folder.file("other-cert.pem"));
  EXPECT_EQ(overridden.config.dds.security.private_key, folder.file("key.pem"));
}

// The authority's revocation list is optional: from the folder when it
// holds one (make-swarm-security.sh revoke|crl), or named.
TEST(FirmwareConfig, DdsSecurityRevocationList) {
  const IdentityFolder folder;
  const std::string with_folder = kBase + "  security:\n    directory: " + folder.path() + "\n";
  const ConfigResult without = parse(with_folder);
  ASSERT_TRUE(without) << without.error;
  EXPECT_EQ(without.config.dds.security.identity_crl, "");
  std::ofstream(folder.file("identity_crl.pem")) << "x\n";
  const ConfigResult in_folder = parse(with_folder);
  ASSERT_TRUE(in_folder) << in_folder.error;
  EXPECT_EQ(in_folder.config.dds.security.identity_crl, folder.file("identity_crl.pem"));
  const ConfigResult named =
      parse(with_folder + "    identity_crl: " + folder.file("other-cert.pem") + "\n");
  ASSERT_TRUE(named) << named.error;
  EXPECT_EQ(named.config.dds.security.identity_crl, folder.file("other-cert.pem"));
  EXPECT_TRUE(rejected_at(with_folder + "    identity_crl: " + folder.file("nope.pem") + "\n", 8,
                          {"dds.security.identity_crl: no such file: " + folder.file("nope.pem")}));
  // How often a new version is looked for (1 s unless given; 0: never).
  EXPECT_EQ(in_folder.config.dds.security.revocation_list_check_s, 1.0);
  const ConfigResult slower = parse(with_folder + "    revocation_list_check_s: 30\n");
  ASSERT_TRUE(slower) << slower.error;
  EXPECT_EQ(slower.config.dds.security.revocation_list_check_s, 30.0);
  EXPECT_TRUE(parse(with_folder + "    revocation_list_check_s: 0\n"));
  EXPECT_TRUE(rejected_at(with_folder + "    revocation_list_check_s: 0.05\n", 8,
                          {"dds.security.revocation_list_check_s: must be 0 (the list is read at "
                           "start only) or at least 0.1 s, got 0.05"}));
  EXPECT_TRUE(rejected_at(with_folder + "    revocation_list_check_s: -1\n", 8,
                          {"dds.security.revocation_list_check_s: must be in"}));
}

TEST(FirmwareConfig, DdsSecurityIsOffUnlessConfigured) {
  EXPECT_FALSE(parse(kBase).config.dds.security.enabled);
  // enabled: false needs no files; nor does a robot without DDS.
  const ConfigResult off =
      parse(kBase + "  security:\n    enabled: false\n    directory: /no/such/folder\n");
  ASSERT_TRUE(off) << off.error;
  EXPECT_FALSE(off.config.dds.security.enabled);
  EXPECT_TRUE(
      parse("robot: {id: 1, goal: [1, 2]}\n"
            "dds: {enabled: false, security: {directory: /no/such/folder}}\n"));
}

TEST(FirmwareConfig, DdsSecurityPathsAreTakenFromTheConfigsFolder) {
  // The example configs' folder has no identity: the message names the
  // resolved path of the first file.
  EXPECT_TRUE(rejected_at(
      kBase + "  security:\n    directory: identity\n", 7,
      {"dds.security.identity_ca: no such file: " + kConfigDir + "/identity/identity_ca.pem"}));
}

TEST(FirmwareConfigRejects, DdsSecurity) {
  const IdentityFolder folder;
  EXPECT_TRUE(rejected_at(kBase + "  security:\n    enabled: true\n", 6,
                          {"dds.security.identity_ca: required while dds.security.enabled",
                           "scripts/make-swarm-security.sh"}));
  EXPECT_TRUE(rejected_at(kBase + "  security:\n    directory: " + folder.path() +
                              "\n    permissions: " + folder.file("nope.p7s") + "\n",
                          8,
                          {"dds.security.permissions: no such file: " + folder.file("nope.p7s")}));
  EXPECT_TRUE(rejected_at(kBase + "  security:\n    directroy: x\n", 7,
                          {"dds.security.directroy: unknown key", "directory"}));
  EXPECT_TRUE(rejected_at(kBase + "  security:\n    enabled: sure\n", 7,
                          {"dds.security.enabled: must be true or false"}));
  EXPECT_TRUE(rejected_at(kBase + "  security: " + folder.path() + "\n", 6,
                          {"dds.security: must be a map of"}));
  EXPECT_TRUE(rejected_at(kBase + "  security:\n    directory: \"\"\n", 7,
                          {"dds.security.directory: must not be empty"}));
}

TEST(FirmwareConfigRejects, CanPortScheme) {
  EXPECT_TRUE(rejected_at(kBase + "can:\n  port: can0\n", 7,
                          {"can.port: must start with socketcan: or sim:", "got 'can0'"}));
  EXPECT_TRUE(rejected_at(kBase + "can:\n  port: \"vcan:can0\"\n", 7,
                          {"can.port: must start with socketcan: or sim:"}));
  EXPECT_TRUE(rejected_at(kBase + "can:\n  port: \"socketcan:\"\n", 7,
                          {"can.port: 'socketcan:': the interface name must have 1 to 15"}));
  EXPECT_TRUE(rejected_at(kBase + "can:\n  port: socketcan:a_very_long_name0\n", 7,
                          {"the interface name must have 1 to 15"}));
  EXPECT_TRUE(
      rejected_at(kBase + "can:\n  port: sim:../bus\n", 7, {"can.port: 'sim:../bus': bus name"}));
  EXPECT_TRUE(
      rejected_at(kBase + "can:\n  port: sim:bus?drop=2\n", 7, {"can.port: 'sim:bus?drop=2'"}));
  EXPECT_TRUE(parse(kBase + "can:\n  port: sim:bus?node=r1&drop=0.1\n"));
}

TEST(FirmwareConfigRejects, ControlSettings) {
  EXPECT_TRUE(rejected_at(kBase + "control:\n  rate_hz: 0.5\n", 7,
                          {"control.rate_hz: must be in [1, 10000] Hz, got 0.5"}));
  EXPECT_TRUE(rejected_at(kBase + "control:\n  rate_hz: 10001\n", 7,
                          {"control.rate_hz: must be in [1, 10000] Hz, got 10001"}));
  EXPECT_TRUE(rejected_at(kBase + "control:\n  clock: realtime\n", 7,
                          {"control.clock: must be monotonic | sync, got 'realtime'"}));
  EXPECT_TRUE(rejected_at(kBase + "control:\n  sync_timeout_s: 0\n", 7,
                          {"control.sync_timeout_s: must be in (0, 60] s, got 0"}));
}

TEST(FirmwareConfigRejects, MotorLimitsFromTheDriver) {
  // MotorLimits::validate(), mapped onto the key's line.
  EXPECT_TRUE(rejected_at(kBase + "safety:\n  max_omega_radps: 2\n  max_speed_mps: 7\n", 8,
                          {"safety.max_speed_mps: must be in (0, 5] m/s", "got 7"}));
  EXPECT_TRUE(rejected_at(kBase + "safety:\n  max_omega_radps: -1\n", 7,
                          {"safety.max_omega_radps: must be in (0, 10] rad/s", "got -1"}));
  EXPECT_TRUE(rejected_at(kBase + "safety:\n  max_acceleration_mps2: 0\n", 7,
                          {"safety.max_acceleration_mps2: must be positive", "got 0"}));
  EXPECT_TRUE(rejected_at(kBase + "safety:\n  max_command_interval_s: 11\n", 7,
                          {"safety.max_command_interval_s: must be in (0, 10] s", "got 11"}));
  EXPECT_TRUE(rejected_at(kBase + "safety:\n  resume_after_s: -1\n", 7,
                          {"safety.resume_after_s: must be in [0, 60] s, got -1"}));
  EXPECT_TRUE(rejected_at(kBase + "safety:\n  boot_grace_s: 601\n", 7,
                          {"safety.boot_grace_s: must be in [0, 600] s, got 601"}));
  EXPECT_TRUE(rejected_at(kBase + "sensors:\n  max_range_m: 2\nsafety:\n  min_range_m: 2\n", 9,
                          {"safety.min_range_m: must be below sensors.max_range_m (2 m), got 2"}));
}

TEST(FirmwareConfigRejects, LearnerParametersFromTheNavigator) {
  // XcsNavigator::validate(), mapped onto the key's line.
  EXPECT_TRUE(rejected_at(kBase + "learner:\n  seed: 5\n  beta: 1.5\n", 8,
                          {"learner.beta: must be in (0, 1], got 1.5"}));
  EXPECT_TRUE(rejected_at(kBase + "learner:\n  gamma: -0.1\n", 7,
                          {"learner.gamma: must be in [0, 1], got -0.1"}));
  EXPECT_TRUE(rejected_at(kBase + "learner:\n  epsilon0: 0\n", 7,
                          {"learner.epsilon0: must be finite and > 0, got 0"}));
  EXPECT_TRUE(
      rejected_at(kBase + "learner:\n  mu: 2\n", 7, {"learner.mu: must be in [0, 1], got 2"}));
  EXPECT_TRUE(rejected_at(kBase + "learner:\n  method: lcs\n", 7,
                          {"learner.method: must be xcsgd | xcs, got 'lcs'"}));
  EXPECT_TRUE(rejected_at(kBase + "learner:\n  guidance: maybe\n", 7,
                          {"learner.guidance: must be map | goal, got 'maybe'"}));
  EXPECT_TRUE(rejected_at(kBase + "learner:\n  explore_start: 1.5\n", 7,
                          {"learner.explore_start: must be in [0, 1], got 1.5"}));
  EXPECT_TRUE(rejected_at(
      kBase + "control:\n  rate_hz: 10\nlearner:\n  decision_period_s: 0.05\n", 9,
      {"learner.decision_period_s: must be at least one control period", "0.1 s", "got 0.05"}));
  // With the default decision period (0.5 s) the rate must allow one step per decision.
  EXPECT_TRUE(rejected_at(
      kBase + "control:\n  rate_hz: 1.5\n", 7,
      {"control.rate_hz: must be at least 1 / learner.decision_period_s = 2 Hz", "got 1.5"}));
  EXPECT_TRUE(parse(kBase + "control:\n  rate_hz: 1\nlearner:\n  decision_period_s: 1\n"
                            "safety:\n  max_command_interval_s: 2.5\n"));
  // A control period as long as the motor driver's ramp interval: every
  // command would ramp from standstill.
  EXPECT_TRUE(rejected_at(kBase + "control:\n  rate_hz: 5\n", 7,
                          {"control.rate_hz: one control period (0.2 s) must be shorter than "
                           "safety.max_command_interval_s (0.1 s)"}));
  EXPECT_TRUE(rejected_at(kBase + "learner:\n  sharing:\n    fitness_scale: 0\n", 8,
                          {"learner.sharing.fitness_scale: must be in (0, 1], got 0"}));
  // The crossing gate acts on the tracked movers' lanes across the map's way.
  EXPECT_TRUE(rejected_at(kBase + "learner:\n  crossing_gate: true\n", 7,
                          {"learner.crossing_gate: needs learner.movers: true and "
                           "learner.guidance: map"}));
  EXPECT_TRUE(rejected_at(kBase + "learner:\n  movers: true\n  guidance: goal\n"
                                  "  crossing_gate: true\n",
                          9, {"learner.crossing_gate: needs"}));
}

TEST(FirmwareConfig, TheCrossingGateTurnsOnWhatItBuildsOn) {
  const ConfigResult off = parse(kBase + "learner:\n  movers: true\n  crossing_gate: false\n");
  ASSERT_TRUE(off) << off.error;
  EXPECT_FALSE(off.config.learner.navigator.crossing_gate.enabled);
  EXPECT_FALSE(off.config.learner.navigator.movers.patrol);
  const ConfigResult on = parse(kBase + "learner:\n  movers: true\n  crossing_gate: true\n");
  ASSERT_TRUE(on) << on.error;
  const auto& nav = on.config.learner.navigator;
  EXPECT_TRUE(nav.crossing_gate.enabled);
  EXPECT_TRUE(nav.movers.enabled);
  EXPECT_TRUE(nav.movers.patrol);
  EXPECT_TRUE(nav.movers.map_out);
  EXPECT_TRUE(nav.movers.wall_filter);
}

TEST(FirmwareConfigRejects, PersistenceAndRealtime) {
  EXPECT_TRUE(rejected_at(kBase + "persistence:\n  save_interval_s: 0.5\n", 7,
                          {"persistence.save_interval_s: must be in [1, 86400] s, got 0.5"}));
  EXPECT_TRUE(rejected_at(kBase + "realtime:\n  fifo_priority: 100\n", 7,
                          {"realtime.fifo_priority: must be in [0, 99], got 100"}));
  EXPECT_TRUE(rejected_at(kBase + "realtime:\n  fifo_priority: -1\n", 7,
                          {"realtime.fifo_priority: must be in [0, 99], got -1"}));
  EXPECT_TRUE(rejected_at(kBase + "realtime:\n  cpu: -2\n", 7,
                          {"realtime.cpu: must be in [-1, 1023], got -2"}));
  EXPECT_TRUE(parse(kBase + "realtime:\n  cpu: -1\n"));
}

TEST(FirmwareConfigRejects, ControlCharactersInText) {
  EXPECT_TRUE(rejected_at(kBase + "persistence:\n  population_file: \"a\\0b\"\n", 7,
                          {"persistence.population_file: must not contain control characters"}));
  EXPECT_TRUE(rejected_at(kBase + "persistence:\n  population_file: r.pop\n  map_file: r.pop\n", 8,
                          {"persistence.map_file: the same file as persistence.population_file"}));
  const ConfigResult no_map = parse(kBase + "persistence:\n  map_file: \"\"\n");
  EXPECT_TRUE(no_map) << no_map.error << ": \"\" (the default) does not persist the map";
}

TEST(FirmwareConfigRejects, EchoedTextIsEscapedAndShortened) {
  EXPECT_TRUE(rejected_at(kBase + "can:\n  \"po\\x01rt\": 1\n", 7, {"can.po\\x01rt: unknown key"}));
  const ConfigResult result = parse(kBase + "control:\n  rate_hz: " + std::string(500, 'x') + "\n");
  ASSERT_FALSE(result);
  EXPECT_NE(result.error.find("got '" + std::string(64, 'x') + "...'"), std::string::npos)
      << result.error;
}

TEST(FirmwareConfigRejects, GarbageWithoutThrowing) {
  // Whatever the text, a located error and never an exception.
  const std::string inputs[] = {
      std::string("\0\xff\xfe", 3),
      std::string(5000, '['),
      "robot: &a [*a]\n",
      "? [a, b]\n: c\n",
      "robot: {id: 1, goal: [1, 2]}\n---\nsecond: document\n",
      "robot: !!binary aGVsbG8=\n",
      "%YAML 9.9\n---\nrobot: 1\n",
  };
  for (const std::string& text : inputs) {
    ConfigResult result;
    EXPECT_NO_THROW(result = parse(text));
    EXPECT_FALSE(result);
    EXPECT_EQ(result.error.rfind(kConfigPath + ":", 0), 0U) << result.error;
  }
}

}  // namespace
}  // namespace swarm::firmware_app
