// swarm_sim hil: hardware in the loop. The robots of a `swarm_sim run` are
// firmware_app processes, each on its own simulated CAN bus
// (sim/hil/hil_swarm.hpp) and sharing over Fast DDS; this process is the
// plant. Here: the subcommand's flags, the set-up and supervision of the
// processes (restarts, faults, network namespaces, the swarm monitor) and
// the run's "hil" report; the run itself is swarm_sim.cpp's run_command.
#include <fcntl.h>
#include <sched.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "swarm/core/random.hpp"
#include "swarm/drivers/sim_can_bus.hpp"
#include "swarm/sim/hil/fault_plan.hpp"
#include "swarm/sim/hil/firmware_fleet.hpp"
#include "swarm/sim/hil/hil_swarm.hpp"
#include "swarm/sim/hil/network_topology.hpp"
#include "swarm_sim_commands.hpp"
#ifdef SWARM_SIM_WITH_DDS
#include "swarm/sim/hil/swarm_monitor.hpp"
#endif

namespace swarm::tools::sim_cli {
namespace {

#ifdef SWARM_FIRMWARE_APP_PATH
constexpr const char* kBuiltFirmwareApp = SWARM_FIRMWARE_APP_PATH;
#else
constexpr const char* kBuiltFirmwareApp = "";
#endif

// SIGINT or SIGTERM during a HIL run: the run stops at the next step and
// cleans up (firmware processes, namespaces) instead of dying with them.
volatile std::sig_atomic_t hil_stop_signal = 0;
extern "C" void on_hil_stop_signal(int signal) {
  hil_stop_signal = signal;
}

// The firmware_app program to start: --firmware, else next to this program,
// else the one this build made, else firmware_app on PATH.
std::string find_firmware(const std::string& given) {
  if (!given.empty())
    return given;
  std::error_code code;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", code);
  if (!code) {
    const std::filesystem::path beside = self.parent_path() / "firmware_app";
    if (::access(beside.c_str(), X_OK) == 0)
      return beside.string();
  }
  if (*kBuiltFirmwareApp != '\0' && ::access(kBuiltFirmwareApp, X_OK) == 0)
    return kBuiltFirmwareApp;
  return "firmware_app";
}

std::string find_on_path(const std::string& program) {
  if (program.find('/') != std::string::npos)
    return program;
  const char* path = std::getenv("PATH");
  std::string rest = path != nullptr ? path : "";
  std::size_t start = 0;
  while (start <= rest.size()) {
    const std::size_t end = std::min(rest.find(':', start), rest.size());
    const std::string folder = rest.substr(start, end - start);
    std::string candidate = (folder.empty() ? std::string(".") : folder) + "/" + program;
    if (::access(candidate.c_str(), X_OK) == 0)
      return candidate;
    start = end + 1;
  }
  return program;
}

nlohmann::ordered_json read_json_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    return nullptr;
  nlohmann::ordered_json j = nlohmann::ordered_json::parse(in, nullptr, false);
  return j.is_discarded() ? nlohmann::ordered_json() : j;
}

// The figures of a firmware's --stats file that the run's summary repeats
// (the whole file stays in DIR/hil/robot-K-stats.json).
nlohmann::ordered_json loop_digest(const nlohmann::ordered_json& stats) {
  if (!stats.is_object())
    return nullptr;
  nlohmann::ordered_json digest = nlohmann::ordered_json::object();
  for (const char* key :
       {"status", "steps", "overruns", "skipped_deadlines", "decisions", "episodes_finished",
        "episodes_interrupted", "fault_entries", "resumes", "safe_stop_steps", "sync_missed",
        "sync_timeouts", "rules_published", "rules_taken", "rules_over_bound", "population_loaded",
        "saves", "startup_to_first_step_s", "dds"}) {
    if (stats.contains(key))
      digest[key] = stats[key];
  }
  for (const char* histogram : {"step_time", "wakeup_latency"}) {
    if (!stats.contains(histogram))
      continue;
    const nlohmann::ordered_json& h = stats[histogram];
    nlohmann::ordered_json brief = nlohmann::ordered_json::object();
    for (const char* key : {"p50_us", "p99_us", "p999_us", "max_us"}) {
      if (h.contains(key))
        brief[key] = h[key];
    }
    digest[histogram] = std::move(brief);
  }
  return digest;
}

// Everything a HIL run owns while it runs; its destructor stops the
// firmware processes whatever happened.
struct HilSession {
  // Declared first, so destroyed last: after the firmware processes stopped.
  std::unique_ptr<swarm::sim::hil::NetworkTopology> topology;
  std::unique_ptr<swarm::sim::hil::HilSwarm> swarm;
  std::unique_ptr<swarm::sim::hil::FirmwareFleet> fleet;
#ifdef SWARM_SIM_WITH_DDS
  std::unique_ptr<swarm::sim::hil::SwarmMonitor> monitor;
  std::chrono::steady_clock::time_point monitor_polled;
#endif
  std::vector<swarm::sim::hil::Fault> faults;
  double period_s = 0.1;
  std::chrono::steady_clock::time_point started;
  std::uint64_t seed = 1;
  // Resident memory of each firmware (KiB), sampled every memory_interval_s.
  double memory_interval_s = 10.0;
  double next_memory_sample_s = 0.0;
  std::vector<double> memory_times_s;
  std::vector<std::vector<long>> memory_kib;  // [robot][sample]

  void sample_memory(double now_s) {
    memory_times_s.push_back(now_s);
    memory_kib.resize(fleet->robots());
    for (std::size_t i = 0; i < fleet->robots(); ++i)
      memory_kib[i].push_back(fleet->resident_kib(i));
    next_memory_sample_s = now_s + memory_interval_s;
  }

  // The step hook: restarts exited firmware, then starts and ends the timed
  // faults that are due.
  std::string on_step() {
    if (hil_stop_signal != 0)
      return "stopped by signal " + std::to_string(hil_stop_signal);
    std::string problem = fleet->supervise();
    if (!problem.empty())
      return problem;
#ifdef SWARM_SIM_WITH_DDS
    if (monitor &&
        std::chrono::steady_clock::now() - monitor_polled > std::chrono::milliseconds(50)) {
      monitor_polled = std::chrono::steady_clock::now();
      monitor->poll();
    }
#endif
    const double now_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    if (now_s >= next_memory_sample_s)
      sample_memory(now_s);
    for (swarm::sim::hil::Fault& f : faults) {
      if (f.kind == swarm::sim::hil::FaultKind::kLinkDown && f.done && !f.ended &&
          now_s >= f.at_s + f.duration_s) {
        f.ended = true;
        std::fprintf(stderr, "swarm_sim hil: %.1f s: robot %zu's link is up again\n", now_s,
                     f.robot);
        std::string up = topology->set_host_link(f.robot, true);
        if (!up.empty())
          return up;
      }
      if (f.done || now_s < f.at_s)
        continue;
      f.done = true;
      const std::size_t i = f.robot - 1;
      const std::string label = "robot" + std::to_string(f.robot);
      std::fprintf(stderr, "swarm_sim hil: %.1f s: fault %s\n", now_s,
                   swarm::sim::hil::describe_fault(f).c_str());
      if (f.kind == swarm::sim::hil::FaultKind::kKill) {
        (void)fleet->signal(i, SIGKILL);
      } else if (f.kind == swarm::sim::hil::FaultKind::kLinkDown) {
        std::string down = topology->set_host_link(f.robot, false);
        if (!down.empty())
          return down;
      } else if (f.kind == swarm::sim::hil::FaultKind::kBusOff) {
        auto* port = dynamic_cast<swarm::drivers::SimCanPort*>(&swarm->port(i));
        if (port == nullptr ||
            port->inject_bus_off(static_cast<std::int64_t>(f.duration_s * 1e9), label) == 0)
          return "fault " + swarm::sim::hil::describe_fault(f) + ": no node " + label +
                 " on robot " + std::to_string(f.robot) + "'s bus";
      }
    }
    return {};
  }

  // Faults that hold from the start: the bus models.
  std::string apply_bus_models() {
    for (const swarm::sim::hil::Fault& f : faults) {
      if (f.kind != swarm::sim::hil::FaultKind::kDrop &&
          f.kind != swarm::sim::hil::FaultKind::kCorrupt)
        continue;
      auto* port = dynamic_cast<swarm::drivers::SimCanPort*>(&swarm->port(f.robot - 1));
      if (port == nullptr)
        return "fault " + swarm::sim::hil::describe_fault(f) + ": not a simulated bus";
      swarm::drivers::SimBusModel model = port->bus_model();
      if (f.kind == swarm::sim::hil::FaultKind::kDrop)
        model.drop_probability = f.probability;
      else
        model.corrupt_probability = f.probability;
      model.seed = seed + f.robot;
      if (!port->set_bus_model(model))
        return "fault " + swarm::sim::hil::describe_fault(f) + ": the bus refused the model";
    }
    return {};
  }
};

}  // namespace

// A make-swarm-security.sh folder, as swarm_sim hil uses it.
struct SecurityFolder {
  std::string path;   // absolute
  std::string swarm;  // its swarm name: the DDS partition
};

// Empty if `folder` has swarm.conf, a governance covering `domain`, and the
// identities robot-1..robot-N and monitor; else what is wrong.
std::string read_security_folder(const std::string& folder, std::size_t robots,
                                 std::uint32_t domain, SecurityFolder& out) {
  const std::filesystem::path root = std::filesystem::absolute(folder);
  std::ifstream conf(root / "swarm.conf");
  if (!conf)
    return folder + " has no swarm.conf (make it with scripts/make-swarm-security.sh init)";
  std::string swarm;
  std::string domains;
  for (std::string line; std::getline(conf, line);) {
    if (line.rfind("swarm=", 0) == 0)
      swarm = line.substr(6);
    else if (line.rfind("domain=", 0) == 0)
      domains = line.substr(7);
  }
  if (swarm.empty() || domains.empty())
    return (root / "swarm.conf").string() + " names no swarm or domain";
  unsigned low = 0;
  unsigned high = 0;
  const auto dash = domains.find('-');
  const std::string first = domains.substr(0, dash);
  const std::string last = dash == std::string::npos ? first : domains.substr(dash + 1);
  const auto low_parsed = std::from_chars(first.data(), first.data() + first.size(), low);
  const auto high_parsed = std::from_chars(last.data(), last.data() + last.size(), high);
  if (low_parsed.ec != std::errc{} || high_parsed.ec != std::errc{})
    return (root / "swarm.conf").string() + ": unreadable domain '" + domains + "'";
  if (domain < low || domain > high) {
    return folder + "'s governance covers DDS domain " + domains + ", not --dds-domain " +
           std::to_string(domain);
  }
#ifdef SWARM_SIM_WITH_DDS
  std::vector<std::string> names{"monitor"};
  for (std::size_t k = 1; k <= robots; ++k)
    names.push_back("robot-" + std::to_string(k));
  for (const std::string& name : names) {
    const std::string problem = swarm::sim::hil::identity_folder_problem((root / name).string());
    if (!problem.empty())
      return std::string(name).append(": ").append(problem);
  }
  out.path = root.string();
  out.swarm = swarm;
  return {};
#else
  (void)robots;
  return "this build has no DDS";
#endif
}

int hil_command(HilOptions h) {
  RunOptions& o = h.run;
  if (o.controller != "xcsgd" && o.controller != "xcs") {
    std::fprintf(stderr,
                 "swarm_sim hil: --method must be xcsgd or xcs (firmware_app's learners)\n");
    return kExitBadInput;
  }
  if (o.seeds != 1 || o.jobs != 1) {
    std::fprintf(stderr,
                 "swarm_sim hil: one seed and one job: the swarm is the firmware processes\n");
    return kExitBadInput;
  }
  o.transport = "dds";
  const auto scenario = load_or_report(o.scenario_file);
  if (!scenario)
    return kExitBadInput;
  const double scenario_dt = scenario->world.time_step;
  const double rate_hz = h.rate_hz.value_or(1.0 / scenario_dt);
  if (!(rate_hz >= 1.0 && rate_hz <= 10000.0)) {
    std::fprintf(stderr, "swarm_sim hil: --rate-hz must be in [1, 10000], got %g\n", rate_hz);
    return kExitBadInput;
  }
  // One world step per control step: a faster rate makes the steps shorter
  // and the step limit longer, for the same simulated time.
  Scenario adjusted = *scenario;
  adjusted.world.time_step = 1.0 / rate_hz;
  if (!o.step_limit) {
    o.step_limit = static_cast<std::uint32_t>(
        std::llround(static_cast<double>(scenario->step_limit) * scenario_dt * rate_hz));
  }
  // Absolute: the firmware takes relative paths in its config relative to
  // the config's folder.
  const std::filesystem::path hil_dir = std::filesystem::absolute(o.out) / "hil";

  HilSession session;
  session.period_s = 1.0 / rate_hz;
  session.seed = o.seed;
  session.memory_interval_s = h.memory_interval_s;
  const std::size_t robot_count = o.robots.value_or(scenario->robots.size());
  for (const std::string& spec : h.faults) {
    swarm::sim::hil::FaultParseResult parsed = swarm::sim::hil::parse_fault(spec, robot_count);
    if (!parsed) {
      std::fprintf(stderr, "swarm_sim hil: %s\n", parsed.error.c_str());
      return kExitBadInput;
    }
    if (parsed.fault.kind == swarm::sim::hil::FaultKind::kLinkDown && !h.multi_host) {
      std::fprintf(stderr, "swarm_sim hil: --fault %s: link-down needs --multi-host\n",
                   spec.c_str());
      return kExitBadInput;
    }
    session.faults.push_back(parsed.fault);
  }
  const std::string firmware = find_on_path(find_firmware(h.firmware));
  const std::string prefix =
      h.bus_prefix.empty() ? "hil" + std::to_string(::getpid()) : h.bus_prefix;
  // The DDS partition: the bus prefix, or with --security the swarm's name.
  std::string dds_partition = prefix;
  std::string security_folder;
  if (!h.security.empty()) {
    SecurityFolder folder;
    if (const std::string problem =
            read_security_folder(h.security, robot_count, o.dds_domain, folder);
        !problem.empty()) {
      std::fprintf(stderr, "swarm_sim hil: --security: %s\n", problem.c_str());
      return kExitBadInput;
    }
    dds_partition = folder.swarm;
    security_folder = folder.path;
  }

  // The populations are the firmware's own files, copied by the finish hook.
  const bool save_populations = o.save_populations;
  o.save_populations = false;

  RemoteRunHooks hooks;
  hooks.prepare = [&](RunContext& context, const std::vector<RobotSetup>& first) -> int {
    // The world steps at the control rate (execute_run loaded the scenario
    // as written; the placement does not depend on the time step).
    context.scenario = &adjusted;
    std::vector<swarm::sim::hil::FirmwareRobot> robots;
    std::vector<swarm::sim::hil::HilRobotBusSettings> buses;
    const swarm::sim::RangeSensorModel& sensor = adjusted.world.sensor;
    for (std::size_t i = 0; i < context.robots; ++i) {
      const RobotSetup& r = first[i];
      swarm::sim::hil::FirmwareRobot f;
      f.id = static_cast<std::uint32_t>(i + 1);
      const std::string bus = prefix + "-r" + std::to_string(i + 1);
      f.bus_uri = "sim:" + bus + "?node=robot" + std::to_string(i + 1);
      f.radius_m = r.radius;
      f.goal_x_m = r.goal.x;
      f.goal_y_m = r.goal.y;
      f.goal_radius_m = r.goal_radius;
      f.sensors = sensor.rays;
      f.max_range_m = sensor.max_range;
      for (std::size_t k = 0; k < sensor.rays; ++k) {
        double degrees = sensor.angles[k] * 180.0 / std::numbers::pi;
        degrees = std::remainder(degrees, 360.0);
        f.sensor_angles_deg[k] = std::clamp(degrees, -180.0, 180.0);
      }
      f.max_speed_mps = r.limits.max_speed;
      f.max_omega_radps = r.limits.max_turn_rate;
      f.max_acceleration_mps2 = r.limits.max_acceleration;
      f.max_angular_acceleration_radps2 = r.limits.max_angular_acceleration;
      // The seed `swarm_sim run` gives robot i's learner.
      f.learner_seed = swarm::core::splitmix64_mix(swarm::core::splitmix64_mix(o.seed) ^ i);
      robots.push_back(f);
      buses.push_back({"sim:" + bus + "?node=plant",
                       h.candump == "none"
                           ? std::string()
                           : (hil_dir / ("robot-" + std::to_string(i + 1) + "-can.log")).string(),
                       "robot" + std::to_string(i + 1)});
    }
    swarm::sim::hil::FirmwareFleetSettings fleet_settings;
    fleet_settings.firmware_path = firmware;
    fleet_settings.folder = hil_dir.string();
    fleet_settings.rate_hz = rate_hz;
    fleet_settings.lock_step = !h.real_time;
    fleet_settings.method = o.controller;
    fleet_settings.evaluation = o.evaluation;
    fleet_settings.map_guidance = o.guidance == "map";
    fleet_settings.commit_motion = o.commit_motion == "on";
    fleet_settings.stall_recovery = o.stall_recovery == "on";
    fleet_settings.predict_movers = o.movers == "on";
    fleet_settings.crossing_gate = o.crossing_gate == "on";
    fleet_settings.share_rules = o.share == "on";
    fleet_settings.dds_domain = o.dds_domain;
    fleet_settings.dds_partition = dds_partition;
    fleet_settings.dds_security_folder = security_folder;
    fleet_settings.dds_profiles_file = std::filesystem::absolute(o.dds_profiles).string();
    fleet_settings.dds_participant_profile = h.participant_profile;
    fleet_settings.initial_population = o.load;
    fleet_settings.initial_maps = context.initial_map_files;
    fleet_settings.max_restarts = h.max_restarts;
    fleet_settings.attach = h.attach;
    fleet_settings.fifo_priority = h.realtime_priority;
    if (h.multi_host) {
      const std::string missing = swarm::sim::hil::NetworkTopology::prerequisites_error();
      if (!missing.empty()) {
        std::fprintf(stderr, "swarm_sim hil: --multi-host: %s\n", missing.c_str());
        return kExitFailure;
      }
      const std::size_t stale = swarm::sim::hil::NetworkTopology::remove_stale_namespaces();
      if (stale > 0)
        std::fprintf(stderr, "swarm_sim hil: removed %zu namespace(s) of killed runs\n", stale);
      swarm::sim::hil::NetworkTopologySettings topology_settings;
      topology_settings.hosts = context.robots;
      auto topology = swarm::sim::hil::NetworkTopology::create(topology_settings);
      if (!topology) {
        std::fprintf(stderr, "swarm_sim hil: --multi-host: %s\n", topology.error.c_str());
        return kExitFailure;
      }
      session.topology = std::move(topology.topology);
      const swarm::sim::hil::NetworkTopology& net = *session.topology;
      fleet_settings.wrap = [&net](std::size_t i, const std::vector<std::string>& argv) {
        return net.command_in_host(i + 1, argv);
      };
      fleet_settings.namespace_of = [&net](std::size_t i) { return net.host_namespace(i + 1); };
      // The plant itself moves into the bridge's namespace: it reaches the
      // robots over their CAN buses only, and a tool started beside it
      // there sees every robot on the network.
      const std::string plant_ns = "/run/netns/" + net.plant_namespace();
      const int plant_fd = ::open(plant_ns.c_str(), O_RDONLY | O_CLOEXEC);
      if (plant_fd < 0 || ::setns(plant_fd, CLONE_NEWNET) != 0) {
        std::fprintf(stderr, "swarm_sim hil: --multi-host: cannot enter %s: %s\n", plant_ns.c_str(),
                     std::strerror(errno));
        if (plant_fd >= 0)
          ::close(plant_fd);
        return kExitFailure;
      }
      ::close(plant_fd);
      // UDP only: shared memory would carry the robots' traffic past the
      // network between their namespaces.
      fleet_settings.dds_participant_profile = "swarm.participant.udp";
      std::fprintf(stderr,
                   "swarm_sim hil: %zu robot namespaces %s-r1.. on 198.51.100.0/24, bridge in %s\n",
                   context.robots, net.name_prefix().c_str(), net.plant_namespace().c_str());
    }
    auto fleet = swarm::sim::hil::FirmwareFleet::create(fleet_settings, robots);
    if (!fleet) {
      std::fprintf(stderr, "swarm_sim hil: %s\n", fleet.error.c_str());
      return kExitFailure;
    }
    session.fleet = std::move(fleet.fleet);
    swarm::sim::hil::HilSwarmSettings swarm_settings;
    swarm_settings.clock =
        h.real_time ? swarm::sim::hil::HilClock::kRealTime : swarm::sim::hil::HilClock::kLockStep;
    swarm_settings.period_s = session.period_s;
    swarm_settings.response_timeout_s = h.response_timeout_s;
    swarm_settings.command_timeout_s = std::max(0.3, 3.0 * session.period_s);
    swarm_settings.candump = h.candump == "all" ? swarm::sim::hil::HilSwarmSettings::Candump::kAll
                             : h.candump == "traced"
                                 ? swarm::sim::hil::HilSwarmSettings::Candump::kTraced
                                 : swarm::sim::hil::HilSwarmSettings::Candump::kNone;
    auto swarm = swarm::sim::hil::HilSwarm::create(swarm_settings, buses);
    if (!swarm) {
      std::fprintf(stderr, "swarm_sim hil: %s\n", swarm.error.c_str());
      return kExitFailure;
    }
    session.swarm = std::move(swarm.swarm);
    swarm::sim::hil::FirmwareFleet& fleet_ref = *session.fleet;
    swarm::sim::hil::HilSwarm& swarm_ref = *session.swarm;
    session.swarm->set_wait_hook([&fleet_ref] { return fleet_ref.supervise(); });
    session.swarm->set_step_hook([&session] { return session.on_step(); });
    const std::string modelled = session.apply_bus_models();
    if (!modelled.empty()) {
      std::fprintf(stderr, "swarm_sim hil: %s\n", modelled.c_str());
      return kExitFailure;
    }
    session.fleet->set_on_restart([&swarm_ref](std::size_t i) { swarm_ref.robot_restarted(i); });
    const std::string started = session.fleet->start_all();
    if (!started.empty()) {
      std::fprintf(stderr, "swarm_sim hil: %s\n", started.c_str());
      return kExitFailure;
    }
    if (h.attach) {
      std::fprintf(stderr, "swarm_sim hil: waiting for %zu firmware processes, e.g.\n",
                   context.robots);
      for (std::size_t i = 0; i < context.robots; ++i)
        std::fprintf(stderr, "  %s --config %s\n", firmware.c_str(),
                     session.fleet->config_path(i).c_str());
    }
    const std::string joined = session.swarm->wait_for_robots(h.join_timeout_s);
    if (!joined.empty()) {
      std::fprintf(stderr, "swarm_sim hil: %s\n", joined.c_str());
      return kExitFailure;
    }
#ifdef SWARM_SIM_WITH_DDS
    // The swarm as the plant's side of the network hears it (a listener, no
    // member): DIR/hil/swarm.jsonl.
    swarm::sim::hil::SwarmMonitorSettings monitor_settings;
    monitor_settings.domain_id = o.dds_domain;
    monitor_settings.partition = dds_partition;
    if (!security_folder.empty())
      monitor_settings.security_folder =
          (std::filesystem::path(security_folder) / "monitor").string();
    monitor_settings.profiles_file = fleet_settings.dds_profiles_file;
    monitor_settings.participant_profile = fleet_settings.dds_participant_profile;
    monitor_settings.path = (hil_dir / "swarm.jsonl").string();
    auto monitor = swarm::sim::hil::SwarmMonitor::create(monitor_settings);
    if (!monitor) {
      std::fprintf(stderr, "swarm_sim hil: %s\n", monitor.error.c_str());
      return kExitFailure;
    }
    session.monitor = std::move(monitor.monitor);
    // The first step waits (up to --join-timeout) until the monitor hears
    // every robot: its record of the swarm then starts with all of them,
    // even for a run shorter than DDS discovery on a loaded machine.
    const auto listening = std::chrono::steady_clock::now();
    while (session.monitor->members().count < context.robots &&
           std::chrono::steady_clock::now() - listening <
               std::chrono::duration<double>(h.join_timeout_s)) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      session.monitor->poll();
    }
    if (const std::size_t heard = session.monitor->members().count; heard < context.robots)
      std::fprintf(stderr,
                   "swarm_sim hil: the swarm monitor heard %zu of %zu robots in %.0f s; the run "
                   "goes on\n",
                   heard, context.robots, h.join_timeout_s);
#endif
    context.remote = session.swarm.get();
    session.started = std::chrono::steady_clock::now();
    if (h.duration_s) {
      const double limit = *h.duration_s;
      context.stop_before_episode = [&session, limit] {
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - session.started)
                   .count() >= limit;
      };
    }
    return 0;
  };
  hooks.finish = [&](nlohmann::ordered_json& report) -> std::string {
    const double wall_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - session.started).count();
    nlohmann::ordered_json heard = nullptr;
#ifdef SWARM_SIM_WITH_DDS
    // Heard before the robots stop (they leave the swarm as they do).
    if (session.monitor) {
      // The run is over, but the rules the robots wrote in its last moments
      // are still on their way (3-12 per origin were lost so, README "Rule
      // sharing over DDS"): stopping the processes now loses them at their
      // peers, and rules_delivery counts them missing. Wait until the
      // monitor, which reads the same topic, has heard no new rule for
      // kDrainQuiet, at most kDrainLimit.
      constexpr auto kDrainQuiet = std::chrono::milliseconds(500);
      constexpr auto kDrainLimit = std::chrono::seconds(3);
      const auto total_heard = [&session] {
        std::uint64_t total = 0;
        for (const auto& [id, r] : session.monitor->robots())
          total += r.rules;
        return total;
      };
      const auto draining = std::chrono::steady_clock::now();
      auto last_change = draining;
      session.monitor->poll();
      for (std::uint64_t before = total_heard();;) {
        const auto now = std::chrono::steady_clock::now();
        if (now - last_change >= kDrainQuiet || now - draining >= kDrainLimit)
          break;
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        session.monitor->poll();
        if (const std::uint64_t heard_now = total_heard(); heard_now != before) {
          before = heard_now;
          last_change = std::chrono::steady_clock::now();
        }
      }
      const swarm::transport::MembershipSnapshot members = session.monitor->members();
      heard = {{"file", (hil_dir / "swarm.jsonl").string()},
               {"members_at_end",
                std::vector<std::uint16_t>(
                    members.robots.begin(),
                    members.robots.begin() + static_cast<std::ptrdiff_t>(members.count))},
               {"membership_changes", session.monitor->membership_changes()},
               {"rules_rejected", session.monitor->rules_rejected()}};
      nlohmann::ordered_json per_robot = nlohmann::ordered_json::array();
      for (const auto& [id, r] : session.monitor->robots())
        per_robot.push_back({{"robot", id},
                             {"rules", r.rules},
                             {"estimates", r.estimates},
                             {"leader", r.last_leader}});
      heard["robots"] = std::move(per_robot);
    }
#endif
    session.sample_memory(wall_s);  // the last sample, before the processes stop
    std::string problem = session.fleet->stop_all(10.0);
#ifdef SWARM_SIM_WITH_DDS
    if (session.monitor) {
      const std::string closed = session.monitor->close();
      if (problem.empty() && !closed.empty())
        problem = closed;
    }
#endif
    const std::string logs = session.swarm->close_logs();
    if (problem.empty() && !logs.empty())
      problem = logs;
    std::uint64_t steps = 0;
    nlohmann::ordered_json robots = nlohmann::ordered_json::array();
    for (std::size_t i = 0; i < session.fleet->robots(); ++i) {
      const swarm::sim::hil::HilRobotCounters& c = session.swarm->counters(i);
      const swarm::sim::hil::FirmwareProcess& p = session.fleet->process(i);
      steps = std::max(steps, c.steps);
      robots.push_back({{"id", i + 1},
                        {"starts", p.starts},
                        {"exit", p.last_exit},
                        {"steps", c.steps},
                        {"frames_sent", c.frames_sent},
                        {"frames_refused", c.frames_refused},
                        {"motor_frames", c.motor_frames},
                        {"responses", c.responses},
                        {"response_timeouts", c.response_timeouts},
                        {"late_responses", c.late_responses},
                        {"safe_stop_steps", c.safe_stop_steps},
                        {"other_frames", c.other_frames},
                        {"resent_steps", c.resent_steps},
                        {"loop", loop_digest(read_json_file(session.fleet->stats_path(i)))},
                        {"stats_file", session.fleet->stats_path(i)}});
    }
    const double simulated_s = static_cast<double>(steps) * session.period_s;
    // Every rule a robot wrote should reach every other robot.
    std::uint64_t rules_written = 0;
    std::uint64_t rules_expected = 0;
    std::uint64_t rules_received = 0;
    std::vector<std::uint64_t> written(robots.size(), 0);
    for (std::size_t i = 0; i < robots.size(); ++i) {
      const nlohmann::ordered_json& loop = robots[i]["loop"];
      if (loop.is_object() && loop.contains("dds") && loop["dds"].contains("rules_written"))
        written[i] = loop["dds"]["rules_written"].get<std::uint64_t>();
      rules_written += written[i];
    }
    for (std::size_t i = 0; i < robots.size(); ++i) {
      const nlohmann::ordered_json& loop = robots[i]["loop"];
      rules_expected += rules_written - written[i];
      if (loop.is_object() && loop.contains("dds") && loop["dds"].contains("rules_received"))
        rules_received += loop["dds"]["rules_received"].get<std::uint64_t>();
    }
    nlohmann::ordered_json memory = nlohmann::ordered_json::array();
    for (std::size_t i = 0; i < session.memory_kib.size(); ++i) {
      const std::vector<long>& kib = session.memory_kib[i];
      long first = -1;
      long peak = -1;
      for (const long k : kib) {
        if (first < 0 && k >= 0)
          first = k;
        peak = std::max(peak, k);
      }
      memory.push_back({{"robot", i + 1},
                        {"first_kib", first},
                        {"last_kib", kib.empty() ? -1 : kib.back()},
                        {"peak_kib", peak},
                        {"samples_kib", kib}});
    }
    nlohmann::ordered_json faults = nlohmann::ordered_json::array();
    for (const swarm::sim::hil::Fault& f : session.faults)
      faults.push_back({{"fault", swarm::sim::hil::describe_fault(f)},
                        {"injected", f.done || f.kind == swarm::sim::hil::FaultKind::kDrop ||
                                         f.kind == swarm::sim::hil::FaultKind::kCorrupt}});
    nlohmann::ordered_json network = nullptr;
    if (session.topology) {
      network = {{"plant_namespace", session.topology->plant_namespace()},
                 {"plant_address", swarm::sim::hil::NetworkTopology::plant_address()}};
      nlohmann::ordered_json hosts = nlohmann::ordered_json::array();
      for (std::size_t k = 1; k <= session.topology->hosts(); ++k)
        hosts.push_back({{"robot", k},
                         {"namespace", session.topology->host_namespace(k)},
                         {"address", session.topology->host_address(k)}});
      network["robots"] = std::move(hosts);
    }
    report = {{"clock", h.real_time ? "real-time" : "lock-step"},
              {"rate_hz", rate_hz},
              {"firmware", firmware},
              {"bus_prefix", prefix},
              {"simulated_s", simulated_s},
              {"wall_s", wall_s},
              {"real_time_factor", wall_s > 0.0 ? simulated_s / wall_s : 0.0},
              {"late_steps", session.swarm->late_steps()},
              {"worst_lateness_ms", static_cast<double>(session.swarm->worst_lateness_ns()) / 1e6},
              {"faults", std::move(faults)},
              {"rules_delivery",
               {{"written", rules_written},
                {"expected_receptions", rules_expected},
                {"received", rules_received}}},
              {"memory",
               {{"interval_s", session.memory_interval_s},
                {"times_s", session.memory_times_s},
                {"robots", std::move(memory)}}},
              {"network", std::move(network)},
              {"dds",
               {{"domain", o.dds_domain},
                {"partition", dds_partition},
                {"security", !security_folder.empty()},
                {"security_folder", security_folder}}},
              {"swarm_heard", std::move(heard)},
              {"robots", std::move(robots)}};
    if (save_populations) {
      const std::filesystem::path folder = std::filesystem::path(o.out) / "populations";
      std::error_code code;
      std::filesystem::create_directories(folder, code);
      for (std::size_t i = 0; i < session.fleet->robots() && !code; ++i) {
        const std::string stem = "seed" + std::to_string(o.seed) + "_robot" + std::to_string(i);
        std::filesystem::copy_file(session.fleet->population_path(i), folder / (stem + ".swxcs"),
                                   std::filesystem::copy_options::overwrite_existing, code);
        if (!code && std::filesystem::exists(session.fleet->map_path(i), code))
          std::filesystem::copy_file(session.fleet->map_path(i), folder / (stem + ".swmap"),
                                     std::filesystem::copy_options::overwrite_existing, code);
      }
      if (code && problem.empty())
        problem = "saving the populations: " + code.message();
    }
    return problem;
  };

  if (h.realtime_priority > 0) {
    // The plant paces the world in real time too: the same policy, one
    // below the firmware, so a robot's loop comes first.
    sched_param parameters{};
    parameters.sched_priority = std::max(1, h.realtime_priority - 1);
    if (sched_setscheduler(0, SCHED_FIFO, &parameters) != 0)
      std::fprintf(stderr, "swarm_sim hil: SCHED_FIFO %d for the plant: %s (going on without)\n",
                   parameters.sched_priority, std::strerror(errno));
  }
  struct sigaction stop_action {};
  stop_action.sa_handler = on_hil_stop_signal;
  sigemptyset(&stop_action.sa_mask);
  sigaction(SIGINT, &stop_action, nullptr);
  sigaction(SIGTERM, &stop_action, nullptr);
  return run_command(o, &hooks);
}

CLI::App* add_hil_command(CLI::App& app, HilOptions& hil) {
  auto* hil_cmd = app.add_subcommand(
      "hil", "hardware in the loop: firmware_app processes drive the robots over simulated CAN");
  hil_cmd->add_option("--scenario", hil.run.scenario_file, "scenario YAML file")->required();
  hil_cmd->add_option("--robots", hil.run.robots, "robot count (default: the scenario's)")
      ->check(CLI::Range(std::size_t{1}, std::size_t{256}));
  hil_cmd->add_option("--episodes", hil.run.episodes, "episodes")
      ->check(CLI::Range(std::size_t{1}, std::size_t{100000000}))
      ->capture_default_str();
  hil_cmd->add_option("--out", hil.run.out, "output folder")->required();
  hil_cmd->add_option("--seed", hil.run.seed, "seed (placement, noise, the learners' seeds)")
      ->capture_default_str();
  hil_cmd
      ->add_option("--step-limit", hil.run.step_limit,
                   "steps per episode (default: the scenario's, scaled to --rate-hz)")
      ->check(CLI::Range(std::uint32_t{1}, std::uint32_t{100000000}));
  hil_cmd->add_option("--trace", hil.run.trace, "episodes written to trajectories.csv")
      ->check(CLI::IsMember({"all", "first-last", "last", "none"}))
      ->capture_default_str();
  hil_cmd->add_option("--trace-every", hil.run.trace_every, "write every n-th step of a trace")
      ->check(CLI::Range(std::uint32_t{1}, std::uint32_t{1000000}))
      ->capture_default_str();
  hil.run.controller = "xcsgd";
  hil_cmd->add_option("--method", hil.run.controller, "the firmware's learner")
      ->check(CLI::IsMember({"xcsgd", "xcs"}))
      ->capture_default_str();
  hil_cmd->add_option("--share", hil.run.share, "the robots share rules over DDS")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  hil_cmd->add_option("--load", hil.run.load, "population file every robot starts from");
  hil_cmd->add_option("--load-map", hil.run.load_map,
                      "map file every robot's map starts from, or one a robot (FILE0,FILE1,...)");
  hil_cmd->add_flag("--eval", hil.run.evaluation, "evaluation: exploit only, no learning");
  hil_cmd
      ->add_option("--guidance", hil.run.guidance,
                   "the firmware's learner steers by: map (the way through the robot's own map) "
                   "or goal (the goal's bearing)")
      ->check(CLI::IsMember({"map", "goal"}))
      ->capture_default_str();
  hil_cmd
      ->add_option(
          "--commit-motion", hil.run.commit_motion,
          "evaluation: a motion is not reversed at the next decision (learner.commit_motion)")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  hil_cmd
      ->add_option("--stall-recovery", hil.run.stall_recovery,
                   "evaluation, guidance map: a robot that came no nearer its goal for 10 s moves "
                   "towards its guidance point (learner.stall_recovery)")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  hil_cmd
      ->add_option("--movers", hil.run.movers,
                   "the firmware's learner tracks moving obstacles and robots and masks the "
                   "motions that would meet one within 2 s (learner.movers; as swarm_sim run)")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  hil_cmd
      ->add_option("--crossing-gate", hil.run.crossing_gate,
                   "with --movers on: the firmware's learner times the crossing of the lanes of "
                   "movers that go to and fro (learner.crossing_gate; as swarm_sim run)")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  hil_cmd->add_flag("--save-populations", hil.run.save_populations,
                    "copy each robot's population to DIR/populations/ at the end");
  hil_cmd->add_flag("--plot", hil.run.plot, "draw figures with sim/tools/plot_run.py");
  hil_cmd->add_flag("!--no-progress", hil.run.progress, "no progress bar");
  hil_cmd->add_flag("--real-time", hil.real_time,
                    "step at the wall-clock rate, the firmware on its own clock (default: "
                    "lock-step on SYNC frames, as fast as the processes go)");
  hil_cmd
      ->add_option("--rate-hz", hil.rate_hz,
                   "control rate = world step rate (default: 1 / the scenario's time step)")
      ->check(CLI::Range(1.0, 10000.0));
  hil_cmd->add_option("--firmware", hil.firmware, "the firmware_app program");
  hil_cmd
      ->add_option("--realtime-priority", hil.realtime_priority,
                   "SCHED_FIFO priority of the firmware's control loop (memory locked) and, "
                   "one lower, of the plant; 0: SCHED_OTHER")
      ->check(CLI::Range(0, 99))
      ->capture_default_str();
  hil_cmd
      ->add_option("--duration", hil.duration_s,
                   "s of wall time after which no episode starts (the running one finishes)")
      ->check(CLI::Range(0.0, 1e7));
  hil_cmd
      ->add_option("--memory-interval", hil.memory_interval_s,
                   "s between samples of each firmware's resident memory (summary: hil.memory)")
      ->check(CLI::Range(0.1, 3600.0))
      ->capture_default_str();
  hil_cmd->add_flag("--multi-host", hil.multi_host,
                    "every firmware in its own network namespace, joined by veth pairs to a "
                    "bridge on 198.51.100.0/24 (needs root; removed at the end)");
  hil_cmd->add_option("--fault", hil.faults,
                      "inject a fault (repeatable): drop:K=P, corrupt:K=P, bus-off:K@T+D, "
                      "kill:K@T, link-down:K@T+D (K robot, P probability, T and D wall s)");
  hil_cmd
      ->add_option("--candump", hil.candump,
                   "episodes the buses' candump logs (DIR/hil/robot-K-can.log) record: all, "
                   "traced (those of --trace) or none")
      ->check(CLI::IsMember({"all", "traced", "none"}))
      ->capture_default_str();
  hil_cmd->add_flag(
      "--attach", hil.attach,
      "start no firmware: wait for processes started by hand with DIR/hil/robot-K.yaml");
  hil_cmd
      ->add_option("--response-timeout", hil.response_timeout_s,
                   "lock-step: s a robot may take to answer a SYNC")
      ->check(CLI::Range(0.001, 60.0))
      ->capture_default_str();
  hil_cmd->add_option("--join-timeout", hil.join_timeout_s, "s the robots may take to join")
      ->check(CLI::Range(0.1, 3600.0))
      ->capture_default_str();
  hil_cmd
      ->add_option("--max-restarts", hil.max_restarts,
                   "restarts of a firmware process that exits during the run")
      ->check(CLI::Range(std::size_t{0}, std::size_t{1000}))
      ->capture_default_str();
  hil_cmd->add_option(
      "--bus-prefix", hil.bus_prefix,
      "name of the simulated buses PREFIX-rK and the DDS partition (default: hilPID)");
  hil_cmd->add_option("--dds-domain", hil.run.dds_domain, "DDS domain id")
      ->check(CLI::Range(std::uint32_t{0}, std::uint32_t{232}))
      ->capture_default_str();
  hil_cmd->add_option("--dds-profiles", hil.run.dds_profiles, "Fast DDS XML profiles")
      ->capture_default_str();
  hil_cmd
      ->add_option("--security", hil.security,
                   "DDS Security: a folder from scripts/make-swarm-security.sh init (robot-K "
                   "identities for the firmware, monitor for the plant's listener); the DDS "
                   "partition becomes its swarm name")
      ->check(CLI::ExistingDirectory);
  return hil_cmd;
}

}  // namespace swarm::tools::sim_cli
