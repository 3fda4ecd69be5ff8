// What the two source files of the swarm_sim program share (private to
// sim/tools): the options and the context of a run, `run` itself with the
// hooks through which `hil` drives it (swarm_sim.cpp), and the `hil`
// subcommand (swarm_sim_hil.cpp).
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "swarm/core/guidance_map.hpp"
#include "swarm/sim/controller.hpp"
#include "swarm/sim/episode_runner.hpp"
#include "swarm/sim/scenario.hpp"
#include "swarm/sim/scene_index.hpp"
#include "swarm/sim/world.hpp"

namespace CLI {
class App;
}  // namespace CLI

namespace swarm::tools::sim_cli {

using swarm::sim::EpisodeRunSettings;
using swarm::sim::RobotSetup;
using swarm::sim::Scenario;

// Exit codes: a failure while running or writing; bad flags or input files.
inline constexpr int kExitFailure = 1;
inline constexpr int kExitBadInput = 2;

enum class TraceChoice { kAll, kFirstAndLast, kLast, kNone };

#ifdef SWARM_DDS_PROFILES_FILE
inline constexpr const char* kDefaultDdsProfiles = SWARM_DDS_PROFILES_FILE;
#else
inline constexpr const char* kDefaultDdsProfiles = "";
#endif

struct RunOptions {
  std::string scenario_file;
  std::string controller;
  std::size_t episodes = 100;
  std::uint64_t seed = 1;
  std::size_t seeds = 1;
  std::string out;
  std::optional<std::size_t> robots;
  std::optional<std::uint32_t> step_limit;
  std::size_t jobs = 1;
  std::string trace = "all";
  std::uint32_t trace_every = 1;
  double comm_range = 0.0;
  std::string share = "on";
  std::string guidance = "map";         // map | goal (learning controllers' goal bits)
  std::string commit_motion = "on";     // on | off (evaluation: NavigatorSettings::commit_motion)
  std::string stall_recovery = "on";    // on | off (evaluation: NavigatorSettings::stall_recovery)
  std::string movers = "off";           // on | off (NavigatorSettings::movers.enabled)
  std::string crossing_gate = "off";    // on | off (core::enable_crossing_gate; needs movers on)
  std::string transport = "inprocess";  // inprocess | dds (rules and estimates over Fast DDS)
  std::uint32_t dds_domain = 0;
  std::string dds_profiles = kDefaultDdsProfiles;
  std::string load;      // population file every robot starts from
  std::string load_map;  // map file every learning robot's map starts from, or one a robot (a,b,c)
  bool evaluation = false;
  bool save_populations = false;
  bool plot = false;
  bool progress = true;
};

// Everything the workers share, read-only.
struct RunContext {
  const Scenario* scenario = nullptr;
  swarm::sim::StaticScene scene;
  std::vector<swarm::sim::MovingObstacle> moving;
  std::string controller;
  bool share_rules = true;
  bool map_guidance = true;     // --guidance map
  bool commit_motion = true;    // --commit-motion on
  bool stall_recovery = true;   // --stall-recovery on
  bool predict_movers = false;  // --movers on
  bool crossing_gate = false;   // --crossing-gate on
  bool evaluation = false;
  bool dds = false;  // --transport dds
  std::uint32_t dds_domain = 0;
  std::string dds_profiles;
  std::vector<std::uint8_t> initial_population;
  std::vector<std::unique_ptr<swarm::core::KeptMap<>>>
      initial_maps;                            // --load-map: one, or one a robot
  std::vector<std::string> initial_map_files;  // the files they were read from
  std::string populations_dir;  // non-empty: save each robot's population and map at the end
  std::size_t robots = 0;
  std::size_t episodes = 0;
  EpisodeRunSettings runner_settings;
  TraceChoice trace = TraceChoice::kAll;
  // Hardware in the loop: every robot is a firmware process (swarm_sim hil);
  // no controllers are made here then.
  swarm::sim::RemoteSwarm* remote = nullptr;
  // Asked before each episode: true ends the run there (swarm_sim hil
  // --duration); the episodes so far are the run's.
  std::function<bool()> stop_before_episode;
};

// What `swarm_sim hil` adds to a run: set up the remote swarm once the run
// is checked and its folder exists (returns an exit code), and add its
// report to the summary once the episodes are over (returns "" or an error).
struct RemoteRunHooks {
  std::function<int(RunContext&, const std::vector<RobotSetup>& first_episode)> prepare;
  std::function<std::string(nlohmann::ordered_json& summary)> finish;
};

// The scenario file, or nullopt once its error went to stderr.
std::optional<Scenario> load_or_report(const std::string& file);

// `run` (and `hil`, with its hooks): the run, the figures, the summary line;
// returns the exit code.
int run_command(const RunOptions& o, const RemoteRunHooks* remote = nullptr);

// ---- hil (swarm_sim_hil.cpp) ----

struct HilOptions {
  RunOptions run;
  std::string firmware;  // default: next to swarm_sim, then the build tree's, then PATH
  bool real_time = false;
  std::optional<double> rate_hz;  // default: 1 / the scenario's time step
  double response_timeout_s = 0.5;
  double join_timeout_s = 30.0;
  bool attach = false;
  std::size_t max_restarts = 3;
  std::string bus_prefix;  // default: hil<pid>
  std::string participant_profile = "swarm.participant.loopback";
  std::string candump = "traced";    // all | traced (the --trace episodes) | none
  std::vector<std::string> faults;   // --fault SPEC (sim/hil/fault_plan.hpp)
  bool multi_host = false;           // every robot in its own network namespace
  int realtime_priority = 0;         // SCHED_FIFO for the firmware and the plant; 0: none
  std::optional<double> duration_s;  // no episode starts after this many wall seconds
  double memory_interval_s = 10.0;   // between samples of the processes' resident memory
  // DDS Security: a folder from scripts/make-swarm-security.sh init; robot K
  // uses FOLDER/robot-K, the swarm monitor FOLDER/monitor, and the DDS
  // partition is the folder's swarm name. Empty: off.
  std::string security;
};

// Adds the `hil` subcommand and its flags to the program's command line;
// they fill `hil`, which must outlive the parse.
CLI::App* add_hil_command(CLI::App& app, HilOptions& hil);

// Runs `swarm_sim hil` (the subcommand was given); returns the exit code.
int hil_command(HilOptions h);

}  // namespace swarm::tools::sim_cli
