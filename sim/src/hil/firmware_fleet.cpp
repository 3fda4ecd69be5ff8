#include "swarm/sim/hil/firmware_fleet.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cinttypes>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "pipe.hpp"

extern char** environ;

namespace swarm::sim::hil {
namespace {

// Shortest text that reads back as the same double (YAML takes it).
std::string number(double value) {
  char text[64];
  for (int precision = 6; precision <= 17; ++precision) {
    std::snprintf(text, sizeof text, "%.*g", precision, value);
    if (std::strtod(text, nullptr) == value)
      break;
  }
  return text;
}

// A YAML double-quoted scalar (paths may hold anything).
std::string quoted(const std::string& text) {
  std::string out = "\"";
  for (const char c : text) {
    if (c == '"' || c == '\\')
      out += '\\';
    out += c;
  }
  out += '"';
  return out;
}

std::string describe_wait_status(int status) {
  if (WIFEXITED(status))
    return "exit " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status))
    return "killed by signal " + std::to_string(WTERMSIG(status));
  return "status " + std::to_string(status);
}

bool write_text(const std::string& path, const std::string& text, std::string& error) {
  const std::string temporary = path + ".tmp";
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    out << text;
    out.close();
    if (!out) {
      error = "cannot write " + temporary;
      return false;
    }
  }
  std::error_code code;
  std::filesystem::rename(temporary, path, code);
  if (code) {
    error = "cannot rename " + temporary + " to " + path + ": " + code.message();
    return false;
  }
  return true;
}

// The last line a process wrote to its log (what it said before it exited).
std::string last_log_line(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  std::string last;
  while (std::getline(in, line)) {
    if (!line.empty() && line.rfind("  ", 0) != 0)
      last = line;
  }
  return last;
}

}  // namespace

FirmwareFleet::FirmwareFleet(FirmwareFleetSettings settings, std::span<const FirmwareRobot> robots)
    : settings_(std::move(settings)),
      robots_(robots.begin(), robots.end()),
      processes_(robots.size()) {}

FirmwareFleet::~FirmwareFleet() {
  (void)stop_all(5.0);
}

std::string FirmwareFleet::config_path(std::size_t i) const {
  return settings_.folder + "/robot-" + std::to_string(robots_[i].id) + ".yaml";
}
std::string FirmwareFleet::stats_path(std::size_t i) const {
  return settings_.folder + "/robot-" + std::to_string(robots_[i].id) + "-stats.json";
}
std::string FirmwareFleet::population_path(std::size_t i) const {
  return settings_.folder + "/robot-" + std::to_string(robots_[i].id) + ".pop";
}
std::string FirmwareFleet::map_path(std::size_t i) const {
  return settings_.folder + "/robot-" + std::to_string(robots_[i].id) + ".swmap";
}
std::string FirmwareFleet::log_path(std::size_t i) const {
  return settings_.folder + "/robot-" + std::to_string(robots_[i].id) + ".log";
}

std::string FirmwareFleet::config_text(std::size_t i) const {
  const FirmwareRobot& r = robots_[i];
  const FirmwareFleetSettings& s = settings_;
  const double period = 1.0 / s.rate_hz;
  std::string angles;
  for (std::size_t k = 0; k < r.sensors; ++k) {
    angles += k == 0 ? "" : ", ";
    angles += number(r.sensor_angles_deg[k]);
  }
  std::string y;
  y += "# Written by swarm_sim hil for robot " + std::to_string(r.id) + "; keys as in\n";
  y += "# firmware_app/config/robot.yaml. Regenerated at every run.\n";
  y += "robot:\n";
  y += "  id: " + std::to_string(r.id) + "\n";
  y += "  radius_m: " + number(r.radius_m) + "\n";
  y += "  goal: [" + number(r.goal_x_m) + ", " + number(r.goal_y_m) + "]\n";
  y += "  goal_radius_m: " + number(r.goal_radius_m) + "\n";
  y += "can:\n";
  y += "  port: " + quoted(r.bus_uri) + "\n";
  y += "sensors:\n";
  y += "  count: " + std::to_string(r.sensors) + "\n";
  y += "  max_range_m: " + number(r.max_range_m) + "\n";
  // A reading or pose is stale after two and a half steps: one lost frame
  // is not a fault, two in a row are.
  y += "  stale_timeout_s: " + number(std::max(0.001, 2.5 * period)) + "\n";
  y += "  pose_stale_timeout_s: " + number(std::max(0.001, 2.5 * period)) + "\n";
  y += "  angles_deg: [" + angles + "]\n";
  y += "dds:\n";
  y += std::string("  enabled: ") + (s.dds ? "true" : "false") + "\n";
  if (s.dds) {
    y += "  domain: " + std::to_string(s.dds_domain) + "\n";
    y += "  partition: " + quoted(s.dds_partition) + "\n";
    y += "  profiles_file: " + quoted(s.dds_profiles_file) + "\n";
    y += "  participant_profile: " + quoted(s.dds_participant_profile) + "\n";
    if (!s.dds_security_folder.empty()) {
      y += "  security:\n";
      y += "    enabled: true\n";
      y += "    directory: " +
           quoted((std::filesystem::path(s.dds_security_folder) / ("robot-" + std::to_string(r.id)))
                      .string()) +
           "\n";
    }
  }
  y += "control:\n";
  y += "  rate_hz: " + number(s.rate_hz) + "\n";
  y += std::string("  clock: ") + (s.lock_step ? "sync" : "monotonic") + "\n";
  // Lock-step: the plant may pause between episodes, or while it restarts a
  // robot; a longer silence than this is a lost plant.
  y += "  sync_timeout_s: 30\n";
  y += "learner:\n";
  y += "  method: " + s.method + "\n";
  y += "  population_size: " + std::to_string(s.population_size) + "\n";
  y += "  seed: " + std::to_string(r.learner_seed) + "\n";
  y += std::string("  evaluation: ") + (s.evaluation ? "true" : "false") + "\n";
  y += std::string("  guidance: ") + (s.map_guidance ? "map" : "goal") + "\n";
  y += std::string("  commit_motion: ") + (s.commit_motion ? "true" : "false") + "\n";
  y += std::string("  stall_recovery: ") + (s.stall_recovery ? "true" : "false") + "\n";
  y += std::string("  movers: ") + (s.predict_movers ? "true" : "false") + "\n";
  y += std::string("  crossing_gate: ") + (s.crossing_gate ? "true" : "false") + "\n";
  y += std::string("  share_rules: ") + (s.share_rules && s.dds ? "true" : "false") + "\n";
  y += "persistence:\n";
  y += "  population_file: " + quoted(population_path(i)) + "\n";
  y += "  map_file: " + quoted(map_path(i)) + "\n";
  y += "  save_interval_s: 1\n";
  y += "safety:\n";
  y += "  max_speed_mps: " + number(r.max_speed_mps) + "\n";
  y += "  max_omega_radps: " + number(r.max_omega_radps) + "\n";
  y += "  max_acceleration_mps2: " + number(r.max_acceleration_mps2) + "\n";
  y += "  max_angular_acceleration_radps2: " + number(r.max_angular_acceleration_radps2) + "\n";
  // The ramp restarts from standstill only after a real gap, not every step.
  y += "  max_command_interval_s: " + number(std::min(10.0, 3.0 * period)) + "\n";
  // A robot waits for the plant's first frames (the others start too).
  y += "  boot_grace_s: 30\n";
  y += "realtime:\n";
  y += std::string("  lock_memory: ") + (s.fifo_priority > 0 ? "true" : "false") + "\n";
  y += "  fifo_priority: " + std::to_string(s.fifo_priority) + "\n";
  return y;
}

FirmwareFleet::CreateResult FirmwareFleet::create(const FirmwareFleetSettings& settings,
                                                  std::span<const FirmwareRobot> robots) {
  CreateResult result;
  if (!settings.attach && ::access(settings.firmware_path.c_str(), X_OK) != 0) {
    result.error = "firmware " + settings.firmware_path + ": " + std::strerror(errno) +
                   " (build firmware_app, or give --firmware PATH)";
    return result;
  }
  std::unique_ptr<FirmwareFleet> fleet(new FirmwareFleet(settings, robots));
  // The lifeline: every firmware process gets the read end as descriptor
  // kLifelineFd; the write end stays here (close-on-exec), so the
  // processes stop when the plant ends, even when it is killed.
  // Both ends are kept above the descriptors the children's file actions
  // set (a plant started with a standard stream closed gets the pipe there).
  if (!settings.attach) {
    fleet->lifeline_ = std::make_unique<Pipe>();
    if (!fleet->lifeline_->ok() || !fleet->lifeline_->keep_above(kLifelineFd)) {
      result.error =
          std::string("cannot make the firmware's lifeline pipe: ") + std::strerror(errno);
      return result;
    }
  }
  std::error_code code;
  std::filesystem::create_directories(settings.folder, code);
  if (code) {
    result.error = "cannot create " + settings.folder + ": " + code.message();
    return result;
  }
  for (std::size_t i = 0; i < robots.size(); ++i) {
    std::string error;
    if (!write_text(fleet->config_path(i), fleet->config_text(i), error)) {
      result.error = error;
      return result;
    }
    // A run starts from the given population, or from nothing: never from
    // what an earlier run left in the folder.
    std::filesystem::remove(fleet->population_path(i), code);
    std::filesystem::remove(fleet->map_path(i), code);
    std::filesystem::remove(fleet->stats_path(i), code);
    if (!settings.initial_population.empty()) {
      std::filesystem::copy_file(settings.initial_population, fleet->population_path(i),
                                 std::filesystem::copy_options::overwrite_existing, code);
      if (code) {
        result.error = "cannot copy " + settings.initial_population + " to " +
                       fleet->population_path(i) + ": " + code.message();
        return result;
      }
    }
    if (!settings.initial_maps.empty()) {
      const std::string& map = settings.initial_maps[settings.initial_maps.size() == 1 ? 0 : i];
      std::filesystem::copy_file(map, fleet->map_path(i),
                                 std::filesystem::copy_options::overwrite_existing, code);
      if (code) {
        result.error = "cannot copy " + map + " to " + fleet->map_path(i) + ": " + code.message();
        return result;
      }
    }
  }
  result.fleet = std::move(fleet);
  return result;
}

std::string FirmwareFleet::start(std::size_t i) {
  std::vector<std::string> argv{settings_.firmware_path,
                                "--config",
                                config_path(i),
                                "--stats",
                                stats_path(i),
                                "--lifeline",
                                std::to_string(kLifelineFd)};
  if (settings_.wrap)
    argv = settings_.wrap(i, std::move(argv));
  const int log = ::open(log_path(i).c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (log < 0)
    return "cannot open " + log_path(i) + ": " + std::strerror(errno);
  std::string banner = "---- swarm_sim hil: start " + std::to_string(processes_[i].starts + 1) +
                       " of robot " + std::to_string(robots_[i].id) + ":";
  for (const std::string& a : argv)
    banner += " " + a;
  banner += "\n";
  (void)!::write(log, banner.data(), banner.size());
  std::vector<char*> args;
  args.reserve(argv.size() + 1);
  for (std::string& a : argv)
    args.push_back(a.data());
  args.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, log, STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&actions, log, STDERR_FILENO);
  posix_spawn_file_actions_adddup2(&actions, lifeline_->read_end(), kLifelineFd);
  // The firmware takes SIGTERM and SIGINT itself; a terminal's ^C goes to
  // the plant, which stops the robots in order.
  posix_spawnattr_t attributes;
  posix_spawnattr_init(&attributes);
  posix_spawnattr_setpgroup(&attributes, 0);
  sigset_t none;
  sigemptyset(&none);
  posix_spawnattr_setsigmask(&attributes, &none);
  sigset_t defaults;
  sigemptyset(&defaults);
  sigaddset(&defaults, SIGTERM);
  sigaddset(&defaults, SIGINT);
  sigaddset(&defaults, SIGPIPE);
  posix_spawnattr_setsigdefault(&attributes, &defaults);
  posix_spawnattr_setflags(&attributes,
                           POSIX_SPAWN_SETPGROUP | POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
  pid_t pid = -1;
  const int spawned = posix_spawnp(&pid, args[0], &actions, &attributes, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attributes);
  ::close(log);
  if (spawned != 0)
    return "cannot start " + argv[0] + ": " + std::strerror(spawned);
  processes_[i].pid = pid;
  ++processes_[i].starts;
  return write_manifest();
}

std::string FirmwareFleet::start_all() {
  if (settings_.attach)
    return write_manifest();
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    std::string error = start(i);
    if (!error.empty())
      return "robot " + std::to_string(robots_[i].id) + ": " + error;
  }
  return {};
}

bool FirmwareFleet::reap(std::size_t i, bool block) {
  FirmwareProcess& p = processes_[i];
  if (p.pid <= 0)
    return false;
  int status = 0;
  pid_t got = 0;
  do {
    got = ::waitpid(p.pid, &status, block ? 0 : WNOHANG);
  } while (got < 0 && errno == EINTR);
  if (got != p.pid)
    return false;
  p.pid = -1;
  p.last_exit_status = status;
  p.last_exit = describe_wait_status(status);
  return true;
}

std::string FirmwareFleet::supervise() {
  if (settings_.attach || stopping_)
    return {};
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    if (!reap(i, false))
      continue;
    const FirmwareProcess& p = processes_[i];
    // Exit code 2 is a bad configuration or command line: starting again
    // would fail the same way.
    const bool hopeless = WIFEXITED(p.last_exit_status) && WEXITSTATUS(p.last_exit_status) == 2;
    if (hopeless || p.starts > settings_.max_restarts) {
      std::string why =
          "robot " + std::to_string(robots_[i].id) + "'s firmware stopped (" + p.last_exit + ")";
      if (!hopeless)
        why += " after " + std::to_string(p.starts - 1) + " restart(s)";
      const std::string said = last_log_line(log_path(i));
      if (!said.empty())
        why += ": " + said;
      return why + " (" + log_path(i) + ")";
    }
    std::fprintf(stderr, "swarm_sim hil: robot %u's firmware stopped (%s): starting it again\n",
                 robots_[i].id, p.last_exit.c_str());
    std::string error = start(i);
    if (!error.empty())
      return "robot " + std::to_string(robots_[i].id) + ": " + error;
    if (on_restart_)
      on_restart_(i);
  }
  return {};
}

long FirmwareFleet::resident_kib(std::size_t i) const noexcept {
  if (processes_[i].pid <= 0)
    return -1;
  char path[64];
  std::snprintf(path, sizeof path, "/proc/%d/statm", static_cast<int>(processes_[i].pid));
  std::FILE* file = std::fopen(path, "r");
  if (file == nullptr)
    return -1;
  long size = 0;
  long resident = 0;
  const int read = std::fscanf(file, "%ld %ld", &size, &resident);
  std::fclose(file);
  if (read != 2)
    return -1;
  return resident * (::sysconf(_SC_PAGESIZE) / 1024);
}

bool FirmwareFleet::signal(std::size_t i, int signal) noexcept {
  return processes_[i].pid > 0 && ::kill(processes_[i].pid, signal) == 0;
}

std::string FirmwareFleet::stop_all(double timeout_s) {
  stopping_ = true;
  for (const FirmwareProcess& p : processes_) {
    if (p.pid > 0)
      (void)::kill(p.pid, SIGTERM);
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  for (;;) {
    bool running = false;
    for (std::size_t i = 0; i < processes_.size(); ++i) {
      if (processes_[i].pid > 0 && !reap(i, false))
        running = true;
    }
    if (!running || std::chrono::steady_clock::now() > deadline)
      break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  std::string problems;
  for (std::size_t i = 0; i < processes_.size(); ++i) {
    FirmwareProcess& p = processes_[i];
    if (p.pid > 0) {
      (void)::kill(p.pid, SIGKILL);
      (void)reap(i, true);
      p.last_exit += " (did not stop within " + number(timeout_s) + " s of SIGTERM)";
    }
    if (p.starts > 0 && p.last_exit != "exit 0") {
      problems += problems.empty() ? "" : "; ";
      problems += "robot " + std::to_string(robots_[i].id) + ": " + p.last_exit;
    }
  }
  return problems;
}

std::string FirmwareFleet::write_manifest() const {
  nlohmann::ordered_json robots = nlohmann::ordered_json::array();
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    nlohmann::ordered_json r = {{"id", robots_[i].id},
                                {"bus", robots_[i].bus_uri},
                                {"pid", processes_[i].pid},
                                {"starts", processes_[i].starts},
                                {"config", config_path(i)},
                                {"stats", stats_path(i)},
                                {"population", population_path(i)},
                                {"map", map_path(i)},
                                {"log", log_path(i)}};
    if (settings_.namespace_of)
      r["namespace"] = settings_.namespace_of(i);
    robots.push_back(std::move(r));
  }
  nlohmann::ordered_json manifest = {{"plant_pid", ::getpid()},
                                     {"attach", settings_.attach},
                                     {"firmware", settings_.firmware_path},
                                     {"robots", std::move(robots)}};
  std::string error;
  if (!write_text(settings_.folder + "/manifest.json", manifest.dump(2) + "\n", error))
    return error;
  return {};
}

}  // namespace swarm::sim::hil
