// Builds the topology with iproute2's `ip`, one command per step (run with
// posix_spawnp, no shell), so that an error names exactly the step that
// failed. Every link is created directly inside its namespace (`ip -n`), so
// that nothing is ever made in, or collides with names in, the caller's
// namespace.
#include "swarm/sim/hil/network_topology.hpp"

#include <fcntl.h>
#include <poll.h>
#include <spawn.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string_view>
#include <utility>

#include "pipe.hpp"

extern char** environ;

namespace swarm::sim::hil {
namespace {

constexpr const char* kPrerequisites =
    "multi-host mode needs root (CAP_SYS_ADMIN and CAP_NET_ADMIN) and iproute2's ip: ";
constexpr const char* kBridge = "br0";
constexpr const char* kRobotInterface = "eth0";
constexpr const char* kSubnetPrefix = "198.51.100.";
constexpr const char* kMulticastRoute = "224.0.0.0/4";
// Default prefixes are kStalePrefix + pid, which remove_stale_namespaces() parses.
constexpr std::string_view kStalePrefix = "swhil";

struct CommandOutcome {
  bool started = false;
  int spawn_errno = 0;   // when not started
  int exit_status = -1;  // exit code when the program exited, else -1
  std::string out;
  std::string err;
};

// Reads both pipes to their end; both at once, so that a child filling one
// cannot block while we wait on the other.
void drain(Pipe& out_pipe, std::string& out, Pipe& err_pipe, std::string& err) {
  pollfd fds[2] = {{out_pipe.read_end(), POLLIN, 0}, {err_pipe.read_end(), POLLIN, 0}};
  std::string* sinks[2] = {&out, &err};
  char buffer[4096];
  while (fds[0].fd >= 0 || fds[1].fd >= 0) {
    if (::poll(fds, 2, -1) < 0) {
      if (errno == EINTR) {
        continue;
      }
      return;
    }
    for (int i = 0; i < 2; ++i) {
      if (fds[i].fd < 0 || fds[i].revents == 0) {
        continue;
      }
      const ssize_t got = ::read(fds[i].fd, buffer, sizeof buffer);
      if (got > 0) {
        sinks[i]->append(buffer, static_cast<std::size_t>(got));
      } else if (got == 0 || errno != EINTR) {
        fds[i].fd = -1;  // poll ignores negative descriptors
      }
    }
  }
}

CommandOutcome run_command(const std::vector<std::string>& argv) {
  CommandOutcome outcome;
  Pipe out_pipe;
  Pipe err_pipe;
  if (!out_pipe.ok() || !err_pipe.ok()) {
    outcome.spawn_errno = errno;
    return outcome;
  }
  std::vector<char*> args;
  args.reserve(argv.size() + 1);
  for (const std::string& arg : argv) {
    args.push_back(const_cast<char*>(arg.c_str()));
  }
  args.push_back(nullptr);

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, out_pipe.write_end(), STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&actions, err_pipe.write_end(), STDERR_FILENO);
  pid_t pid = -1;
  const int spawned = ::posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  out_pipe.close_write();
  err_pipe.close_write();
  if (spawned != 0) {
    outcome.spawn_errno = spawned;
    return outcome;
  }
  outcome.started = true;
  drain(out_pipe, outcome.out, err_pipe, outcome.err);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) {
      return outcome;
    }
  }
  if (WIFEXITED(status)) {
    outcome.exit_status = WEXITSTATUS(status);
  }
  return outcome;
}

std::string joined(const std::vector<std::string>& argv) {
  std::string text;
  for (const std::string& arg : argv) {
    text += text.empty() ? "" : " ";
    text += arg;
  }
  return text;
}

std::string trimmed(std::string text) {
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) {
    text.pop_back();
  }
  return text;
}

// "" when the command exited 0, else an error naming it and its stderr.
std::string run_ip(const std::vector<std::string>& argv) {
  const CommandOutcome outcome = run_command(argv);
  if (!outcome.started) {
    if (outcome.spawn_errno == ENOENT) {
      return std::string(kPrerequisites) + "`" + argv[0] + "` not found in PATH";
    }
    // Appended piece by piece: GCC 12's -Wrestrict misfires on
    // "literal" + std::string&& at -O3.
    std::string error = "cannot run `";
    error.append(joined(argv)).append("`: ").append(std::strerror(outcome.spawn_errno));
    return error;
  }
  if (outcome.exit_status == 0) {
    return "";
  }
  std::string error = "`";
  error.append(joined(argv)).append("` failed");
  error += outcome.exit_status >= 0 ? " (exit " + std::to_string(outcome.exit_status) + ")"
                                    : " (killed by a signal)";
  const std::string stderr_text = trimmed(outcome.err);
  if (!stderr_text.empty()) {
    error += ": " + stderr_text;
  }
  return error;
}

// The effective capability bits (CapEff in /proc/self/status); false when
// unreadable, and then `ip` itself reports what it is not allowed to do.
bool effective_capabilities(std::uint64_t& bits) {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    constexpr std::string_view kKey = "CapEff:";
    if (line.rfind(kKey, 0) == 0) {
      std::istringstream value(line.substr(kKey.size()));
      value >> std::hex >> bits;
      return !value.fail();
    }
  }
  return false;
}

bool valid_prefix(const std::string& prefix) {
  if (prefix.empty() || prefix.size() > kMaxTopologyPrefixLength) {
    return false;
  }
  return std::all_of(prefix.begin(), prefix.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
           c == '-';
  });
}

std::vector<std::string> namespace_names() {
  const CommandOutcome outcome = run_command({"ip", "netns", "list"});
  std::vector<std::string> names;
  if (outcome.exit_status != 0) {
    return names;
  }
  // One namespace a line: "NAME" or "NAME (id: N)".
  std::istringstream lines(outcome.out);
  std::string line;
  while (std::getline(lines, line)) {
    const std::string name = line.substr(0, line.find(' '));
    if (!name.empty()) {
      names.push_back(name);
    }
  }
  return names;
}

// The PID in "swhil<PID>-...", or 0 when the name does not have that form.
pid_t owner_pid(std::string_view name) {
  if (name.substr(0, kStalePrefix.size()) != kStalePrefix) {
    return 0;
  }
  name.remove_prefix(kStalePrefix.size());
  const std::size_t dash = name.find('-');
  if (dash == 0 || dash == std::string_view::npos) {
    return 0;
  }
  pid_t pid = 0;
  const auto [end, error] = std::from_chars(name.data(), name.data() + dash, pid);
  if (error != std::errc{} || end != name.data() + dash || pid <= 0) {
    return 0;
  }
  return pid;
}

bool process_alive(pid_t pid) {
  // EPERM: it exists but belongs to someone we may not signal.
  return ::kill(pid, 0) == 0 || errno == EPERM;
}

}  // namespace

NetworkTopology::NetworkTopology(std::string prefix, std::size_t hosts)
    : prefix_(std::move(prefix)), hosts_(hosts), plant_namespace_(prefix_ + "-plant") {}

std::string NetworkTopology::prerequisites_error() {
  std::uint64_t capabilities = 0;
  if (effective_capabilities(capabilities)) {
    constexpr std::uint64_t kNetAdmin = std::uint64_t{1} << 12;  // CAP_NET_ADMIN
    constexpr std::uint64_t kSysAdmin = std::uint64_t{1} << 21;  // CAP_SYS_ADMIN
    if ((capabilities & kNetAdmin) == 0 || (capabilities & kSysAdmin) == 0) {
      return std::string(kPrerequisites) + "this process lacks " +
             ((capabilities & kSysAdmin) == 0 ? "CAP_SYS_ADMIN" : "CAP_NET_ADMIN") +
             " (run as root)";
    }
  }
  const CommandOutcome version = run_command({"ip", "-V"});
  if (!version.started) {
    return std::string(kPrerequisites) + (version.spawn_errno == ENOENT
                                              ? std::string("`ip` not found in PATH")
                                              : std::strerror(version.spawn_errno));
  }
  if (version.exit_status != 0) {
    return std::string(kPrerequisites) + "`ip -V` failed: " + trimmed(version.err);
  }
  return "";
}

NetworkTopology::CreateResult NetworkTopology::create(const NetworkTopologySettings& settings) {
  CreateResult result;
  if (settings.hosts < 1 || settings.hosts > kMaxTopologyHosts) {
    result.error = "network topology: 1.." + std::to_string(kMaxTopologyHosts) + " hosts, got " +
                   std::to_string(settings.hosts);
    return result;
  }
  const std::string prefix = settings.name_prefix.empty()
                                 ? std::string(kStalePrefix) + std::to_string(::getpid())
                                 : settings.name_prefix;
  if (!valid_prefix(prefix)) {
    result.error = "network topology: name prefix \"" + prefix + "\" must be 1.." +
                   std::to_string(kMaxTopologyPrefixLength) + " letters, digits, '_' or '-'";
    return result;
  }
  if (std::string why = prerequisites_error(); !why.empty()) {
    result.error = "network topology: " + why;
    return result;
  }

  auto topology = std::unique_ptr<NetworkTopology>(new NetworkTopology(prefix, settings.hosts));
  // Runs one step; on failure the destructor of `topology` (at return)
  // deletes what was made so far.
  auto step = [&result](const std::vector<std::string>& argv) {
    result.error = run_ip(argv);
    if (!result.error.empty()) {
      result.error = "network topology: " + result.error;
    }
    return result.error.empty();
  };
  auto add_namespace = [&](const std::string& name) {
    if (!step({"ip", "netns", "add", name})) {
      return false;
    }
    topology->made_namespaces_.push_back(name);
    return true;
  };

  const std::string& plant = topology->plant_namespace_;
  // IGMP snooping off: the bridge floods multicast to every port, whatever
  // membership reports it has or has not seen. A few robots need no pruning,
  // and DDS discovery then cannot depend on IGMP state. (With snooping on and
  // no querier, as here, Linux floods too, and it re-learns groups on a port
  // that went down and up; off is the simpler guarantee, not a fix.)
  const bool plant_ready =
      add_namespace(plant) && step({"ip", "-n", plant, "link", "set", "lo", "up"}) &&
      step({"ip", "-n", plant, "link", "add", kBridge, "type", "bridge", "mcast_snooping", "0"}) &&
      step({"ip", "-n", plant, "addr", "add", std::string(kSubnetPrefix) + "1/24", "dev",
            kBridge}) &&
      step({"ip", "-n", plant, "link", "set", kBridge, "multicast", "on", "up"}) &&
      step({"ip", "-n", plant, "route", "add", kMulticastRoute, "dev", kBridge});
  if (!plant_ready) {
    return result;  // `topology` deletes what was made
  }
  for (std::size_t k = 1; k <= settings.hosts; ++k) {
    const std::string robot = topology->host_namespace(k);
    const std::string plant_end = "veth" + std::to_string(k);
    // The veth pair is made in the plant with its peer moved straight into
    // the robot's namespace as eth0, so the robot sees a plain ethernet port.
    const bool robot_ready =
        add_namespace(robot) &&
        step({"ip", "-n", plant, "link", "add", plant_end, "type", "veth", "peer", "name",
              kRobotInterface, "netns", robot}) &&
        step({"ip", "-n", plant, "link", "set", plant_end, "master", kBridge, "up"}) &&
        step({"ip", "-n", robot, "link", "set", "lo", "up"}) &&
        step({"ip", "-n", robot, "addr", "add", topology->host_address(k) + "/24", "dev",
              kRobotInterface}) &&
        step({"ip", "-n", robot, "link", "set", kRobotInterface, "multicast", "on", "up"}) &&
        step({"ip", "-n", robot, "route", "add", kMulticastRoute, "dev", kRobotInterface});
    if (!robot_ready) {
      return result;
    }
  }
  result.topology = std::move(topology);
  return result;
}

NetworkTopology::~NetworkTopology() {
  const std::string error = remove();
  if (!error.empty()) {
    std::fprintf(stderr, "network topology %s: %s\n", prefix_.c_str(), error.c_str());
  }
}

std::string NetworkTopology::remove() noexcept {
  try {
    std::string errors;
    std::vector<std::string> kept;
    // Robots first, then the plant: the reverse of creation.
    // (An index: clang-tidy 14 cannot parse libstdc++ 12's views::reverse.)
    for (std::size_t i = made_namespaces_.size(); i-- > 0;) {
      const std::string& name = made_namespaces_[i];
      const std::string error = run_ip({"ip", "netns", "delete", name});
      if (!error.empty()) {
        if (!errors.empty())
          errors += "; ";
        errors += error;
        kept.push_back(name);
      }
    }
    std::reverse(kept.begin(), kept.end());  // creation order again
    made_namespaces_ = std::move(kept);
    return errors;
  } catch (...) {
    return "removing namespaces: out of memory";
  }
}

std::string NetworkTopology::host_namespace(std::size_t k) const {
  if (k < 1 || k > hosts_) {
    return "";
  }
  return prefix_ + "-r" + std::to_string(k);
}

std::string NetworkTopology::host_address(std::size_t k) const {
  if (k < 1 || k > hosts_) {
    return "";
  }
  return kSubnetPrefix + std::to_string(10 + k);
}

std::string NetworkTopology::set_host_link(std::size_t k, bool up) {
  if (k < 1 || k > hosts_) {
    return "network topology: no host " + std::to_string(k) + " (1.." + std::to_string(hosts_) +
           ")";
  }
  const std::string error = run_ip({"ip", "-n", plant_namespace_, "link", "set",
                                    "veth" + std::to_string(k), up ? "up" : "down"});
  return error.empty() ? "" : "network topology: " + error;
}

std::vector<std::string> NetworkTopology::command_in_host(
    std::size_t k, const std::vector<std::string>& argv) const {
  if (k < 1 || k > hosts_) {
    return {};
  }
  std::vector<std::string> command = {"ip", "netns", "exec", host_namespace(k)};
  command.insert(command.end(), argv.begin(), argv.end());
  return command;
}

std::vector<std::string> NetworkTopology::command_in_plant(
    const std::vector<std::string>& argv) const {
  std::vector<std::string> command = {"ip", "netns", "exec", plant_namespace_};
  command.insert(command.end(), argv.begin(), argv.end());
  return command;
}

std::size_t NetworkTopology::remove_stale_namespaces() {
  std::size_t removed = 0;
  for (const std::string& name : namespace_names()) {
    const pid_t pid = owner_pid(name);
    if (pid != 0 && !process_alive(pid) && run_ip({"ip", "netns", "delete", name}).empty()) {
      ++removed;
    }
  }
  return removed;
}

}  // namespace swarm::sim::hil
