// The onboard controller program (firmware_app --help). Start-up allocates
// everything: configuration, CAN port, DDS node (its own communication
// thread), the control loop; then three kinds of thread run:
//   - the control thread: drivers -> core robot controller -> drivers
//     (control_loop.hpp), real-time set-up first;
//   - the communication thread, inside transport::SwarmNode;
//   - the main thread (here): signals, supervision, saving the population.
#include <fcntl.h>
#include <poll.h>
#include <pthread.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "swarm/core/map_codec.hpp"
#include "swarm/core/population_codec.hpp"
#include "swarm/drivers/can_port.hpp"
#include "swarm/firmware_app/command_line.hpp"
#include "swarm/firmware_app/control_loop.hpp"
#include "swarm/firmware_app/firmware_config.hpp"
#include "swarm/firmware_app/loop_report.hpp"
#include "swarm/firmware_app/loop_timing.hpp"
#include "swarm/firmware_app/population_store.hpp"

#if SWARM_FIRMWARE_WITH_DDS
#include "swarm/transport/swarm_node.hpp"
#include "swarm/transport/swarm_node_link.hpp"
#endif

namespace {

// Whether the write end of the lifeline pipe closed. Nothing is read (the
// robots share the read end; anything written to it is left there).
bool lifeline_closed(int fd) noexcept {
  pollfd watch{fd, POLLIN, 0};
  if (::poll(&watch, 1, 0) != 1)
    return false;
  return (watch.revents & (POLLHUP | POLLERR | POLLNVAL)) != 0;
}

using namespace swarm::firmware_app;

// One line on stderr, "firmware_app: WHAT".
void say(const std::string& what) {
  std::fprintf(stderr, "firmware_app: %s\n", what.c_str());
  std::fflush(stderr);
}

#if SWARM_FIRMWARE_WITH_DDS
// swarm/state from the loop, through the node's queue.
class NodeStatePublisher final : public StatePublisher {
 public:
  explicit NodeStatePublisher(swarm::transport::SwarmNode& node) noexcept : node_(node) {}
  void publish_state(const LoopState& s) noexcept override {
    swarm::transport::RobotStateRecord r;
    r.stamp = s.stamp_s;
    r.pose = {s.x_m, s.y_m, s.heading_rad};
    r.speed = s.speed_mps;
    r.turn_rate = s.turn_rate_radps;
    r.status = static_cast<swarm::transport::RobotStatus>(s.status);
    r.episode = s.episode;
    r.learning_steps = s.learning_steps;
    r.macro_classifiers = s.macro_classifiers;
    r.micro_classifiers = s.micro_classifiers;
    r.loop_steps = s.loop_steps;
    r.loop_overruns = s.loop_overruns;
    r.loop_wakeup_p99_us = s.loop_wakeup_p99_us;
    (void)node_.publish_state(r);  // a full queue drops and counts
  }

 private:
  swarm::transport::SwarmNode& node_;
};
static_assert(static_cast<int>(LoopStatus::kFault) ==
              static_cast<int>(swarm::transport::RobotStatus::kFault));
#endif

// Loads a saved file with `load` (which returns the error, or "" and says
// what it loaded), or sets a corrupt file aside and starts with an empty
// `what`. False only when the file exists and cannot be read (nothing is
// overwritten then).
template <class Load>
bool load_saved(const std::string& path, const char* what, Load&& load) {
  ReadResult read = read_whole_file(path);
  if (read.status == ReadResult::Status::kAbsent) {
    say(std::string("no ") + what + " at " + path + " yet: starting with an empty one");
    return true;
  }
  if (read.status == ReadResult::Status::kFailed) {
    say(read.error);
    return false;
  }
  const std::string error = load(read.bytes);
  if (error.empty())
    return true;
  const SetAsideResult aside = set_aside_corrupt_file(path);
  if (!aside) {
    say(path + ": " + error + "; cannot set it aside: " + aside.error);
    return false;
  }
  say(path + ": " + error + "; set aside as " + aside.moved_to + "; starting with an empty " +
      what);
  return true;
}

bool load_population(const std::string& path, OnboardNavigator::Learner& learner,
                     std::size_t& loaded) {
  return load_saved(path, "population", [&](const std::vector<std::uint8_t>& bytes) {
    const swarm::core::PopulationLoadResult result = swarm::core::load_population(learner, bytes);
    if (result) {
      loaded = result.macro_classifiers;
      std::fprintf(stderr, "firmware_app: loaded %zu classifiers (%zu micro) from %s\n",
                   result.macro_classifiers, result.micro_classifiers, path.c_str());
    }
    return result.error;
  });
}

// The first episode keeps a loaded map when the robot's start and goal lie
// on it (GuidanceMap::start_episode): a map made for another robot radius
// or that does not hold robot.goal is set aside (a new map would be saved
// over it otherwise). With learner.guidance goal the map is not used and
// its file is left as it is (a map never laid out is not saved).
bool load_map(const std::string& path, const FirmwareConfig& config, OnboardMap& map,
              std::size_t& loaded) {
  const swarm::core::GuidanceSettings& guidance = config.learner.navigator.guidance;
  if (!guidance.enabled) {
    say("persistence.map_file: learner.guidance is goal, so the map at " + path +
        " is not used (the file is left as it is)");
    return true;
  }
  return load_saved(path, "map", [&](const std::vector<std::uint8_t>& bytes) {
    auto kept = std::make_unique<OnboardKeptMap>();
    swarm::core::MapLoadResult result = swarm::core::read_map(*kept, bytes, guidance);
    const double goal_x = config.robot.goal[0];
    const double goal_y = config.robot.goal[1];
    if (result && !kept->serves(goal_x, goal_y, config.robot.radius_m, guidance)) {
      char what[200];
      std::snprintf(what, sizeof what,
                    "a map for a robot of radius %g m, %g m square from (%g, %g): not for this "
                    "robot (robot.radius_m %g, robot.goal (%g, %g))",
                    kept->robot_radius, kept->cell_size * static_cast<double>(OnboardMap::kSide),
                    kept->origin_x, kept->origin_y, config.robot.radius_m, goal_x, goal_y);
      result.error = what;
    }
    if (result) {
      map.restore(*kept, guidance);
      loaded = result.obstacle_cells;
      std::fprintf(stderr,
                   "firmware_app: loaded a map of %zu obstacle cells (%zu with traffic) from %s\n",
                   result.obstacle_cells, result.traffic_cells, path.c_str());
    }
    return result.error;
  });
}

// A saved file's folder must take new files (FILE.tmp): found at start, not
// at the first save an interval later.
bool path_writable(const std::string& path, const char* key) {
  if (path.empty())
    return true;
  const std::filesystem::path folder = std::filesystem::path(path).parent_path();
  const std::string where = folder.empty() ? "." : folder.string();
  if (::access(where.c_str(), W_OK | X_OK) != 0) {
    say(std::string(key) + ": cannot write in " + where + ": " + std::strerror(errno));
    return false;
  }
  return true;
}

// Saves the snapshot's population and map to the files that are set (a map
// never laid out, learner.guidance goal or no episode yet, is not written).
bool save_snapshot(const PersistenceSection& persistence, const ControlLoop& loop) {
  const auto save = [](const std::string& path, const char* what,
                       const std::vector<std::uint8_t>& bytes) {
    const SaveResult saved = save_file_atomically(path, bytes);
    if (!saved)
      say(std::string("saving the ") + what + " failed: " + saved.error);
    return static_cast<bool>(saved);
  };
  bool ok = true;
  if (!persistence.population_file.empty())
    ok = save(persistence.population_file, "population",
              swarm::core::save_population(loop.snapshot()));
  if (!persistence.map_file.empty() && loop.map_snapshot().laid)
    ok = save(persistence.map_file, "map", swarm::core::save_map(loop.map_snapshot())) && ok;
  return ok;
}

int run(const CommandLine& command_line) {
  const std::int64_t started_ns = monotonic_now_ns();
  // Every thread, the DDS ones included, inherits this mask: SIGTERM and
  // SIGINT reach only the main thread's sigtimedwait.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGTERM);
  sigaddset(&stop_signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);

  if (command_line.lifeline_fd >= 0) {
    struct stat about {};
    const int flags = ::fcntl(command_line.lifeline_fd, F_GETFL);
    if (::fstat(command_line.lifeline_fd, &about) != 0 || !S_ISFIFO(about.st_mode) || flags < 0 ||
        (flags & O_ACCMODE) != O_RDONLY) {
      std::fprintf(stderr, "firmware_app: --lifeline %d: not the read end of an open pipe\n",
                   command_line.lifeline_fd);
      return 2;
    }
  }
  const ConfigResult loaded = load_firmware_config(command_line.config_path);
  if (!loaded) {
    say(loaded.error);
    return 2;
  }
  const FirmwareConfig& config = loaded.config;
  if (command_line.check_only) {
    say(config.source_path + ": configuration is usable");
    return 0;
  }

  swarm::drivers::CanPortOpenResult port = swarm::drivers::open_can_port(config.can.port);
  if (!port) {
    say("can.port: " + port.error);
    return 1;
  }

  swarm::core::RobotSwarmLink* link = nullptr;
  StatePublisher* state_publisher = nullptr;
#if SWARM_FIRMWARE_WITH_DDS
  std::unique_ptr<swarm::transport::SwarmNode> node;
  std::unique_ptr<swarm::transport::SwarmNodeLink<swarm::core::SharedRuleRecord>> node_link;
  std::unique_ptr<NodeStatePublisher> node_state;
  if (config.dds.enabled) {
    swarm::transport::SwarmNodeConfig node_config;
    node_config.robot_id = config.robot.id;
    node_config.domain_id = config.dds.domain;
    node_config.partition = config.dds.partition;
    node_config.profiles_file = config.dds.profiles_file;
    node_config.participant_profile = config.dds.participant_profile;
    node_config.discovery_server = config.dds.discovery_server;
    if (const auto& security = config.dds.security; security.enabled) {
      node_config.security.identity_ca = security.identity_ca;
      node_config.security.certificate = security.certificate;
      node_config.security.private_key = security.private_key;
      node_config.security.permissions_ca = security.permissions_ca;
      node_config.security.governance = security.governance;
      node_config.security.permissions = security.permissions;
      node_config.security.identity_crl = security.identity_crl;
      node_config.revocation_list_check_period_s = security.revocation_list_check_s;
    }
    node_config.rule_limits.condition_length =
        static_cast<std::uint16_t>(swarm::core::kNavigationConditionBits);
    node_config.rule_limits.actions = static_cast<std::uint16_t>(swarm::core::kMotionPrimitives);
    auto created = swarm::transport::SwarmNode::create(node_config);
    if (!created) {
      say("dds: " + created.error);
      return 1;
    }
    node = std::move(created.node);
    say("dds: domain " + std::to_string(config.dds.domain) + ", partition " + config.dds.partition +
        ", security " +
        (node_config.security.enabled() ? "on (PKI-DH, Access-Permissions, AES-GCM-GMAC; " +
                                              node_config.security.certificate + ")"
                                        : std::string("off")));
    if (!node->receive_buffer_warning().empty())
      say("warning: dds: " + node->receive_buffer_warning());
    // What stops this robot's identity working within 30 days.
    const std::string expiring =
        swarm::transport::security_expiry_warnings(node_config.security, 30);
    for (std::size_t at = 0; at < expiring.size();) {
      const std::size_t end = std::min(expiring.find('\n', at), expiring.size());
      say("warning: " + expiring.substr(at, end - at));
      at = end + 1;
    }
    node_link = std::make_unique<swarm::transport::SwarmNodeLink<swarm::core::SharedRuleRecord>>(
        *node, static_cast<std::uint16_t>(swarm::core::kNavigationConditionBits),
        swarm::transport::EstimateClock::kReceiver);
    node_state = std::make_unique<NodeStatePublisher>(*node);
    link = node_link.get();
    state_publisher = node_state.get();
  }
#else
  if (config.dds.enabled)
    say("dds.enabled, but this build has no DDS: the robot runs alone");
#endif

  if (!path_writable(config.persistence.population_file, "persistence.population_file") ||
      !path_writable(config.persistence.map_file, "persistence.map_file"))
    return 1;
  auto loop = std::make_unique<ControlLoop>(config, *port.port, link, state_publisher);
  RunFacts facts;
  const std::string& population_path = config.persistence.population_file;
  if (!population_path.empty() &&
      !load_population(population_path, loop->learner(), facts.population_loaded))
    return 1;
  const std::string& map_path = config.persistence.map_file;
  if (!map_path.empty() &&
      !load_map(map_path, config, loop->guidance_map(), facts.map_cells_loaded))
    return 1;
  const bool persists = !population_path.empty() || !map_path.empty();

  // Everything is allocated: lock it in memory, start the control thread.
  lock_process_memory(config.realtime.lock_memory, facts.realtime);
  RealtimeRequest request;
  request.lock_memory = config.realtime.lock_memory;
  request.fifo_priority = config.realtime.fifo_priority;
  request.cpu = config.realtime.cpu;
  std::atomic<bool> stop{false};
  std::atomic<bool> thread_ready{false};
  std::atomic<bool> go{false};
  RealtimeOutcome thread_outcome;
  // The loop starts only once main has checked the real-time outcome.
  std::thread control([&] {
    apply_thread_realtime(request, thread_outcome);
    thread_ready.store(true, std::memory_order_release);
    while (!go.load(std::memory_order_acquire) && !stop.load(std::memory_order_acquire))
      std::this_thread::sleep_for(std::chrono::microseconds(100));
    if (!stop.load(std::memory_order_acquire))
      loop->run(stop);
  });
  // From here on every way out stops and joins the control thread first
  // (a joinable std::thread would terminate the process unsaved).
  struct JoinOnExit {
    std::atomic<bool>& stop;
    std::thread& thread;
    ~JoinOnExit() {
      stop.store(true, std::memory_order_release);
      if (thread.joinable())
        thread.join();
    }
  } join_on_exit{stop, control};
  while (!thread_ready.load(std::memory_order_acquire))
    std::this_thread::sleep_for(std::chrono::microseconds(100));
  facts.realtime.fifo = thread_outcome.fifo;
  facts.realtime.fifo_priority = thread_outcome.fifo_priority;
  facts.realtime.pinned = thread_outcome.pinned;
  facts.realtime.cpu = thread_outcome.cpu;
  facts.realtime.warnings += thread_outcome.warnings;
  if (!facts.realtime.warnings.empty())
    std::fputs(facts.realtime.warnings.c_str(), stderr);
  const bool realtime_short = (config.realtime.lock_memory && !facts.realtime.memory_locked) ||
                              (config.realtime.fifo_priority > 0 && !facts.realtime.fifo) ||
                              (config.realtime.cpu >= 0 && !facts.realtime.pinned);
  if (config.realtime.require && realtime_short) {
    say("realtime.require is set and the real-time set-up was refused");
    return 1;  // the loop never ran: nothing to save
  }
  go.store(true, std::memory_order_release);
  std::fprintf(
      stderr, "firmware_app: robot %u on %s, %.0f Hz (%s), %s, memory %s, population %s\n",
      static_cast<unsigned>(config.robot.id), config.can.port.c_str(), config.control.rate_hz,
      config.control.clock == ClockSource::kSync ? "SYNC lock-step" : "monotonic",
      facts.realtime.fifo ? ("SCHED_FIFO " + std::to_string(facts.realtime.fifo_priority)).c_str()
                          : "SCHED_OTHER",
      facts.realtime.memory_locked ? "locked" : "not locked",
      population_path.empty() ? "not persisted" : population_path.c_str());

  // Supervision: signals, the first step, periodic saves.
  const auto interval_ns = static_cast<std::int64_t>(config.persistence.save_interval_s * 1e9);
  std::int64_t next_save_ns = monotonic_now_ns() + interval_ns;
  const std::int64_t run_started_ns = monotonic_now_ns();
  const std::int64_t stop_at_ns =
      command_line.duration_s > 0.0
          ? run_started_ns + static_cast<std::int64_t>(command_line.duration_s * 1e9)
          : 0;
  bool first_step_seen = false;
  int stopped_by = 0;
  int exit_code = 0;
  std::int64_t port_failed_since = 0;
#if SWARM_FIRMWARE_WITH_DDS
  std::uint64_t list_reloads_told = 0;
  std::uint64_t list_refusals_told = 0;
#endif
  for (;;) {
    timespec wait{0, 20'000'000};  // 20 ms
    const int signal = sigtimedwait(&stop_signals, nullptr, &wait);
    if (signal == SIGTERM || signal == SIGINT) {
      stopped_by = signal;
      break;
    }
    if (command_line.lifeline_fd >= 0 && lifeline_closed(command_line.lifeline_fd)) {
      say("the lifeline closed (the process that started firmware_app is gone): stopping");
      break;
    }
    const std::int64_t now = monotonic_now_ns();
    if (!first_step_seen && loop->first_step_at_ns() != 0) {
      first_step_seen = true;
      facts.startup_to_first_step_s =
          static_cast<double>(loop->first_step_at_ns() - started_ns) * 1e-9;
      std::fprintf(stderr, "firmware_app: first control step %.3f s after start\n",
                   facts.startup_to_first_step_s);
    }
    if (stop_at_ns != 0 && now >= stop_at_ns)
      break;
#if SWARM_FIRMWARE_WITH_DDS
    // The node takes a new revocation list into use by itself; say so.
    if (node) {
      const swarm::transport::SwarmNodeCounters c = node->counters();
      if (c.revocation_list_reloads != list_reloads_told) {
        list_reloads_told = c.revocation_list_reloads;
        say("dds: a new revocation list is in use (" + config.dds.security.identity_crl +
            "): the participant was made again with it");
      }
      if (c.revocation_list_refusals != list_refusals_told) {
        list_refusals_told = c.revocation_list_refusals;
        say("dds: the new revocation list is refused, the one in use stays: " +
            node->revocation_list_problem());
      }
    }
#endif
    // A port that keeps failing (an adapter unplugged) does not come back by
    // itself: exit non-zero so that the service manager restarts us.
    if ((loop->faults_so_far() & kFaultPortFailed) != 0) {
      if (port_failed_since == 0)
        port_failed_since = now;
      if (now - port_failed_since > 2'000'000'000) {
        say("can.port " + config.can.port + " keeps failing: stopping (exit 1)");
        exit_code = 1;
        break;
      }
    } else {
      port_failed_since = 0;
    }
    if (persists && now >= next_save_ns) {
      // Never two saves back to back after a long wait.
      next_save_ns = std::max(next_save_ns + interval_ns, now + interval_ns / 2);
      loop->request_snapshot();
      // The loop answers at the end of its next step; in lock-step a
      // paused plant may not step for a while: skip this save then.
      const std::int64_t give_up = now + 2'000'000'000;
      while (!loop->snapshot_ready() && monotonic_now_ns() < give_up)
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      if (!loop->snapshot_ready() && loop->withdraw_snapshot_request()) {
        ++facts.skipped_saves;
        continue;
      }
      while (!loop->snapshot_ready())  // the loop is capturing right now
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      try {
        if (save_snapshot(config.persistence, *loop)) {
          ++facts.saves;
        } else {
          ++facts.save_failures;
        }
      } catch (const std::exception& e) {  // bad_alloc under a memory lock limit
        say(std::string("saving the population or the map failed: ") + e.what());
        ++facts.save_failures;
      }
      loop->release_snapshot();
    }
  }
  stop.store(true, std::memory_order_release);
  control.join();
  facts.run_seconds = static_cast<double>(monotonic_now_ns() - run_started_ns) * 1e-9;
#if SWARM_FIRMWARE_WITH_DDS
  if (node) {
    const swarm::transport::SwarmNodeCounters c = node->counters();
    facts.dds = true;
    facts.dds_rules_written = c.rules_published;
    facts.dds_rules_received = c.rules_received;
    facts.dds_rules_rejected = c.rules_rejected_total();
    facts.dds_rules_lost_in_transit = c.rules_lost_in_transit;
    facts.dds_peers_unauthorized = c.peers_unauthorized;
    facts.dds_rules_dropped_incoming = c.rules_dropped_incoming;
    facts.dds_rules_dropped_outgoing = c.rules_dropped_outgoing;
    facts.dds_rules_incoming_peak = c.rules_incoming_peak;
    facts.dds_rules_outgoing_peak = c.rules_outgoing_peak;
    facts.dds_write_failures = c.write_failures;
    facts.dds_rule_write_retries = c.rule_write_retries;
    facts.dds_estimates_received = c.estimates_received;
    facts.dds_states_published = c.states_published;
    facts.dds_revocation_list_reloads = c.revocation_list_reloads;
    facts.dds_revocation_list_refusals = c.revocation_list_refusals;
    facts.dds_members = node->members().count;
  }
#endif
  if (stopped_by != 0)
    std::fprintf(stderr, "firmware_app: %s: stopping\n", strsignal(stopped_by));
  if (persists) {
    loop->capture_snapshot_now();
    if (save_snapshot(config.persistence, *loop)) {
      ++facts.saves;
    } else {
      ++facts.save_failures;
      exit_code = 1;
    }
  }
  std::fputs(loop_summary_text(*loop, facts).c_str(), stdout);
  std::fflush(stdout);
  if (!command_line.stats_path.empty()) {
    std::ofstream stats(command_line.stats_path);
    stats << loop_statistics_json(*loop, facts);
    if (!stats) {
      say("cannot write " + command_line.stats_path);
      exit_code = 1;
    }
  }
  return exit_code;
}

}  // namespace

int main(int argc, char** argv) {
  const std::vector<std::string_view> arguments(argv + 1, argv + argc);
  const auto parsed = parse_command_line(arguments);
  if (!parsed) {
    std::fprintf(stderr, "firmware_app: %s\n%s", parsed.error.c_str(), usage().c_str());
    return 2;
  }
  using Request = CommandLine::Request;
  switch (parsed.command_line.request) {
    case Request::kHelp:
      std::fputs(usage().c_str(), stdout);
      return 0;
    case Request::kVersion:
      std::fputs(version_text().c_str(), stdout);
      return 0;
    case Request::kRun:
      break;
  }
  try {
    return run(parsed.command_line);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "firmware_app: %s\n", e.what());
    return 1;
  }
}
