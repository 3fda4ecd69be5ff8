// NetworkTopology against the real kernel: namespaces, bridge, veth pairs,
// unicast and multicast UDP between robots, a link fault, clean-up on every
// path. Needs root and iproute2's ip (skips otherwise).
//
// The UDP sender and receiver are this test binary itself, re-run inside a
// namespace with `ip netns exec NS <this binary> --udp-receive ...`, so the
// test needs no other program. That is why it has its own main().
#include "swarm/sim/hil/network_topology.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <thread>
#include <utility>
#include <vector>

extern char** environ;

namespace {

using swarm::sim::hil::NetworkTopology;
using swarm::sim::hil::NetworkTopologySettings;
using namespace std::chrono_literals;

constexpr const char* kSendMode = "--udp-send";
constexpr const char* kReceiveMode = "--udp-receive";
constexpr const char* kSwarmGroup = "239.255.0.1";  // the group DDS discovery would use
constexpr const char* kListening = "listening";

// ---------------------------------------------------------------------------
// Helper modes (run inside a namespace).

// --udp-send ADDRESS PORT PAYLOAD: a few copies 50 ms apart, so that one
// lost to ARP resolution or a port coming up does not fail the test.
int send_datagrams(const char* address, const char* port, const char* payload) {
  const int socket_fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(static_cast<std::uint16_t>(std::atoi(port)));
  if (socket_fd < 0 || ::inet_pton(AF_INET, address, &to.sin_addr) != 1) {
    std::perror("udp-send");
    return 2;
  }
  const unsigned char ttl = 1;  // multicast stays on this link
  ::setsockopt(socket_fd, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, sizeof ttl);
  for (int copy = 0; copy < 5; ++copy) {
    if (::sendto(socket_fd, payload, std::strlen(payload), 0, reinterpret_cast<sockaddr*>(&to),
                 sizeof to) < 0) {
      std::perror("udp-send: sendto");
      return 2;
    }
    std::this_thread::sleep_for(50ms);
  }
  ::close(socket_fd);
  return 0;
}

// --udp-receive BIND_ADDRESS PORT TIMEOUT_MS PAYLOAD: binds (joining the
// group when BIND_ADDRESS is multicast, and then only datagrams sent to the
// group arrive), prints "listening", then "received from A.B.C.D" and exits
// 0 on the first datagram carrying PAYLOAD, or prints "nothing" and exits 1.
int receive_datagram(const char* bind_address, const char* port, const char* timeout_ms,
                     const char* payload) {
  const int socket_fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in local{};
  local.sin_family = AF_INET;
  local.sin_port = htons(static_cast<std::uint16_t>(std::atoi(port)));
  // Several receivers of one group and port may share a namespace; each
  // gets its own copy of a multicast datagram.
  const int reuse = 1;
  ::setsockopt(socket_fd, SOL_SOCKET, SO_REUSEADDR, &reuse, sizeof reuse);
  if (socket_fd < 0 || ::inet_pton(AF_INET, bind_address, &local.sin_addr) != 1 ||
      ::bind(socket_fd, reinterpret_cast<sockaddr*>(&local), sizeof local) != 0) {
    std::perror("udp-receive: bind");
    return 2;
  }
  if (IN_MULTICAST(ntohl(local.sin_addr.s_addr))) {
    ip_mreq membership{};
    membership.imr_multiaddr = local.sin_addr;
    membership.imr_interface.s_addr = htonl(INADDR_ANY);  // the group's route picks it
    if (::setsockopt(socket_fd, IPPROTO_IP, IP_ADD_MEMBERSHIP, &membership, sizeof membership) !=
        0) {
      std::perror("udp-receive: IP_ADD_MEMBERSHIP");
      return 2;
    }
  }
  std::printf("%s\n", kListening);
  std::fflush(stdout);
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::milliseconds(std::atoi(timeout_ms));
  while (true) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    pollfd readable{socket_fd, POLLIN, 0};
    if (left.count() <= 0 || ::poll(&readable, 1, static_cast<int>(left.count())) <= 0) {
      break;
    }
    char buffer[512];
    sockaddr_in from{};
    socklen_t from_size = sizeof from;
    const ssize_t got = ::recvfrom(socket_fd, buffer, sizeof buffer, 0,
                                   reinterpret_cast<sockaddr*>(&from), &from_size);
    if (got >= 0 && std::string_view(buffer, static_cast<std::size_t>(got)) == payload) {
      char from_text[INET_ADDRSTRLEN] = {};
      ::inet_ntop(AF_INET, &from.sin_addr, from_text, sizeof from_text);
      std::printf("received from %s\n", from_text);
      return 0;
    }
  }
  std::printf("nothing\n");
  return 1;
}

// ---------------------------------------------------------------------------
// Test side.

// A child process with its stdout on a pipe; killed and reaped when it goes
// out of scope, so a failing test leaves no process (and so no namespace
// kept alive) behind.
class ChildProcess {
 public:
  explicit ChildProcess(const std::vector<std::string>& argv) {
    int fds[2];
    if (::pipe2(fds, O_CLOEXEC) != 0) {
      return;
    }
    std::vector<char*> args;
    args.reserve(argv.size() + 1);
    for (const std::string& arg : argv) {
      args.push_back(const_cast<char*>(arg.c_str()));
    }
    args.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
    if (::posix_spawnp(&pid_, args[0], &actions, nullptr, args.data(), environ) != 0) {
      pid_ = -1;
    }
    posix_spawn_file_actions_destroy(&actions);
    ::close(fds[1]);
    stdout_fd_ = fds[0];
  }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  ~ChildProcess() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
    if (stdout_fd_ >= 0) {
      ::close(stdout_fd_);
    }
  }

  bool started() const { return pid_ > 0; }

  // The next line of its stdout, or nullopt at its end or after the timeout.
  std::optional<std::string> read_line(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (true) {
      if (const std::size_t end = buffered_.find('\n'); end != std::string::npos) {
        std::string line = buffered_.substr(0, end);
        buffered_.erase(0, end + 1);
        return line;
      }
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      pollfd readable{stdout_fd_, POLLIN, 0};
      if (left.count() <= 0 || ::poll(&readable, 1, static_cast<int>(left.count())) <= 0) {
        return std::nullopt;
      }
      char chunk[256];
      const ssize_t got = ::read(stdout_fd_, chunk, sizeof chunk);
      if (got <= 0) {
        return std::nullopt;
      }
      buffered_.append(chunk, static_cast<std::size_t>(got));
    }
  }

  // Its exit code, or -1 when it did not exit normally within the timeout.
  int wait(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (pid_ > 0) {
      int status = 0;
      const pid_t done = ::waitpid(pid_, &status, WNOHANG);
      if (done == pid_) {
        pid_ = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      if (done < 0 || std::chrono::steady_clock::now() > deadline) {
        return -1;
      }
      std::this_thread::sleep_for(10ms);
    }
    return -1;
  }

  pid_t pid() const { return pid_; }

 private:
  pid_t pid_ = -1;
  int stdout_fd_ = -1;
  std::string buffered_;
};

std::string this_binary() {
  return std::filesystem::read_symlink("/proc/self/exe").string();
}

// Exit code and stdout of a command run to its end.
std::pair<int, std::string> run(const std::vector<std::string>& argv) {
  ChildProcess child(argv);
  std::string out;
  while (auto line = child.read_line(10s)) {
    out += *line + "\n";
  }
  return {child.wait(10s), out};
}

std::vector<std::string> namespaces_named(const std::string& prefix) {
  std::vector<std::string> names;
  std::istringstream lines(run({"ip", "netns", "list"}).second);
  std::string line;
  while (std::getline(lines, line)) {
    const std::string name = line.substr(0, line.find(' '));
    if (name.rfind(prefix, 0) == 0) {
      names.push_back(name);
    }
  }
  std::sort(names.begin(), names.end());
  return names;
}

// A namespace the test makes by hand, deleted at the end of the scope.
class ScopedNamespace {
 public:
  explicit ScopedNamespace(std::string name) : name_(std::move(name)) {
    made_ = run({"ip", "netns", "add", name_}).first == 0;
  }
  ScopedNamespace(const ScopedNamespace&) = delete;
  ScopedNamespace& operator=(const ScopedNamespace&) = delete;
  ~ScopedNamespace() {
    if (made_ && !namespaces_named(name_).empty()) {
      run({"ip", "netns", "delete", name_});
    }
  }
  bool made() const { return made_; }

 private:
  std::string name_;
  bool made_ = false;
};

// A receiver running in a namespace, started and listening.
std::unique_ptr<ChildProcess> listen(const std::vector<std::string>& command_in_namespace) {
  auto receiver = std::make_unique<ChildProcess>(command_in_namespace);
  const auto first = receiver->read_line(10s);
  EXPECT_EQ(first.value_or("(no output)"), kListening);
  return receiver;
}

// What the receiver printed after the sender ran: "received from ..." or "nothing".
std::string outcome_of(ChildProcess& receiver) {
  std::string line = receiver.read_line(10s).value_or("(no output)");
  receiver.wait(5s);
  return line;
}

std::vector<std::string> receiver_argv(const char* bind_address, int port, int timeout_ms,
                                       const std::string& payload) {
  return {
      this_binary(), kReceiveMode, bind_address, std::to_string(port), std::to_string(timeout_ms),
      payload};
}

std::vector<std::string> sender_argv(const std::string& address, int port,
                                     const std::string& payload) {
  return {this_binary(), kSendMode, address, std::to_string(port), payload};
}

// The default prefix: this process's own, as the HIL plant would use.
std::string own_prefix() {
  return "swhil" + std::to_string(::getpid());
}

constexpr int kHeardTimeoutMs = 4000;    // a datagram expected: generous
constexpr int kSilenceTimeoutMs = 1000;  // none expected: how long we listen

class NetworkTopologyTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (const std::string why = NetworkTopology::prerequisites_error(); !why.empty()) {
      GTEST_SKIP() << why;
    }
  }

  static std::unique_ptr<NetworkTopology> make(std::size_t hosts) {
    NetworkTopologySettings settings;
    settings.hosts = hosts;
    auto created = NetworkTopology::create(settings);
    EXPECT_TRUE(created) << created.error;
    return std::move(created.topology);
  }

  // Runs the sender in robot `from` (0: the plant) to its end.
  static void send_from(const NetworkTopology& topology, std::size_t from,
                        const std::string& address, int port, const std::string& payload) {
    const auto argv = sender_argv(address, port, payload);
    const auto [exit_code, out] =
        run(from == 0 ? topology.command_in_plant(argv) : topology.command_in_host(from, argv));
    EXPECT_EQ(exit_code, 0) << "sender in robot " << from << ": " << out;
  }
};

TEST_F(NetworkTopologyTest, ThreeHostsReachEachOtherAndThePlantByUnicastAndMulticast) {
  auto topology = make(3);
  ASSERT_TRUE(topology);
  EXPECT_EQ(topology->hosts(), 3u);
  EXPECT_EQ(topology->plant_namespace(), own_prefix() + "-plant");
  EXPECT_EQ(topology->host_namespace(3), own_prefix() + "-r3");
  EXPECT_EQ(topology->host_address(1), "198.51.100.11");
  EXPECT_EQ(topology->host_address(4), "");
  EXPECT_EQ(namespaces_named(own_prefix() + "-"),
            (std::vector<std::string>{own_prefix() + "-plant", own_prefix() + "-r1",
                                      own_prefix() + "-r2", own_prefix() + "-r3"}));

  const std::string robot1 = "received from " + topology->host_address(1);
  {
    auto robot3 = listen(topology->command_in_host(
        3, receiver_argv("0.0.0.0", 47001, kHeardTimeoutMs, "unicast to robot 3")));
    send_from(*topology, 1, topology->host_address(3), 47001, "unicast to robot 3");
    EXPECT_EQ(outcome_of(*robot3), robot1);
  }
  {
    auto plant = listen(topology->command_in_plant(
        receiver_argv("0.0.0.0", 47002, kHeardTimeoutMs, "unicast to the plant")));
    send_from(*topology, 1, NetworkTopology::plant_address(), 47002, "unicast to the plant");
    EXPECT_EQ(outcome_of(*plant), robot1);
  }
  {
    // What DDS discovery needs: one datagram to the group reaches every
    // other member across the bridge, the plant included.
    const auto argv = receiver_argv(kSwarmGroup, 47003, kHeardTimeoutMs, "multicast");
    auto robot2 = listen(topology->command_in_host(2, argv));
    auto robot3 = listen(topology->command_in_host(3, argv));
    auto plant = listen(topology->command_in_plant(argv));
    send_from(*topology, 1, kSwarmGroup, 47003, "multicast");
    EXPECT_EQ(outcome_of(*robot2), robot1);
    EXPECT_EQ(outcome_of(*robot3), robot1);
    EXPECT_EQ(outcome_of(*plant), robot1);
  }
}

TEST_F(NetworkTopologyTest, HostLinkDownTakesARobotOffTheNetworkAndUpBringsItBack) {
  auto topology = make(3);
  ASSERT_TRUE(topology);
  const std::string robot1 = "received from " + topology->host_address(1);

  // As a DDS participant would: robot 2 joins the group before the fault and
  // stays joined through it; it must hear the group again afterwards.
  auto robot2_through_the_fault = listen(topology->command_in_host(
      2, receiver_argv(kSwarmGroup, 47013, kHeardTimeoutMs + 6000, "back")));

  ASSERT_EQ(topology->set_host_link(2, false), "");
  {
    auto robot2 = listen(
        topology->command_in_host(2, receiver_argv(kSwarmGroup, 47011, kSilenceTimeoutMs, "down")));
    // Robot 3 proves the datagrams were sent.
    auto robot3 = listen(
        topology->command_in_host(3, receiver_argv(kSwarmGroup, 47011, kHeardTimeoutMs, "down")));
    auto robot2_unicast = listen(topology->command_in_host(
        2, receiver_argv("0.0.0.0", 47012, kSilenceTimeoutMs, "down, unicast")));
    send_from(*topology, 1, kSwarmGroup, 47011, "down");
    send_from(*topology, 1, topology->host_address(2), 47012, "down, unicast");
    EXPECT_EQ(outcome_of(*robot3), robot1);
    EXPECT_EQ(outcome_of(*robot2), "nothing");
    EXPECT_EQ(outcome_of(*robot2_unicast), "nothing");
  }

  ASSERT_EQ(topology->set_host_link(2, true), "");
  {
    auto robot2 = listen(
        topology->command_in_host(2, receiver_argv(kSwarmGroup, 47013, kHeardTimeoutMs, "back")));
    send_from(*topology, 1, kSwarmGroup, 47013, "back");
    EXPECT_EQ(outcome_of(*robot2), robot1);
  }
  EXPECT_EQ(outcome_of(*robot2_through_the_fault), robot1);

  EXPECT_NE(topology->set_host_link(4, false), "");
  EXPECT_NE(topology->set_host_link(0, false), "");
}

TEST_F(NetworkTopologyTest, NoNamespaceRemainsAfterTheTopologyIsGone) {
  auto topology = make(2);
  ASSERT_TRUE(topology);
  ASSERT_EQ(namespaces_named(own_prefix() + "-").size(), 3u);
  topology.reset();
  EXPECT_TRUE(namespaces_named(own_prefix() + "-").empty());
}

TEST_F(NetworkTopologyTest, RemoveIsIdempotentAndLeavesTheDestructorNothingToDo) {
  auto topology = make(2);
  ASSERT_TRUE(topology);
  EXPECT_EQ(topology->remove(), "");
  EXPECT_TRUE(namespaces_named(own_prefix() + "-").empty());
  EXPECT_EQ(topology->remove(), "");
  EXPECT_NE(topology->set_host_link(1, false), "");  // its plant namespace is gone
}

TEST_F(NetworkTopologyTest, AFailureHalfwayRemovesWhatWasMadeAndOnlyThat) {
  // Robot 2's namespace already exists, so creating it fails after the plant
  // and robot 1 are fully set up. The pre-existing namespace is not ours:
  // it must survive.
  const std::string taken = own_prefix() + "-r2";
  ScopedNamespace in_the_way(taken);
  ASSERT_TRUE(in_the_way.made());

  NetworkTopologySettings settings;
  settings.hosts = 3;
  const auto created = NetworkTopology::create(settings);
  ASSERT_FALSE(created);
  EXPECT_NE(created.error.find("ip netns add " + taken), std::string::npos) << created.error;
  EXPECT_NE(created.error.find("File exists"), std::string::npos) << created.error;
  EXPECT_EQ(namespaces_named(own_prefix() + "-"), std::vector<std::string>{taken});
}

// Needs no root: settings are checked before anything else.
TEST(NetworkTopologySettingsTest, BadSettingsAreRefusedBeforeAnythingIsMade) {
  NetworkTopologySettings settings;
  settings.hosts = 0;
  EXPECT_NE(NetworkTopology::create(settings).error.find("1..200 hosts, got 0"), std::string::npos);
  settings.hosts = 201;
  EXPECT_FALSE(NetworkTopology::create(settings));

  settings.hosts = 2;
  const std::string too_long(65, 'x');
  settings.name_prefix = too_long;
  const auto long_prefix = NetworkTopology::create(settings);
  EXPECT_NE(long_prefix.error.find("name prefix"), std::string::npos) << long_prefix.error;
  settings.name_prefix = own_prefix() + "/../escape";
  EXPECT_FALSE(NetworkTopology::create(settings));
  EXPECT_TRUE(namespaces_named(too_long).empty());
  EXPECT_TRUE(namespaces_named(own_prefix()).empty());
}

TEST_F(NetworkTopologyTest, RemoveStaleNamespacesTakesThoseOfDeadPidsAndLeavesLiveOnes) {
  // PID_MAX_LIMIT (include/linux/threads.h): pid_max never exceeds it and
  // PIDs are below pid_max, so no process can have this PID.
  constexpr pid_t kNeverAlive = 4'194'304;
  ASSERT_NE(::kill(kNeverAlive, 0), 0);
  const std::string stale = "swhil" + std::to_string(kNeverAlive) + "-plant";
  ScopedNamespace left_by_a_killed_run(stale);  // deletes it should the test fail
  ASSERT_TRUE(left_by_a_killed_run.made());
  auto live = make(1);
  ASSERT_TRUE(live);

  EXPECT_GE(NetworkTopology::remove_stale_namespaces(), 1u);
  EXPECT_TRUE(namespaces_named(stale).empty());
  EXPECT_EQ(namespaces_named(own_prefix() + "-").size(), 2u);
}

TEST_F(NetworkTopologyTest, CommandsRunInsideTheNamespaceAndShareDevShm) {
  auto topology = make(1);
  ASSERT_TRUE(topology);
  EXPECT_EQ(topology->command_in_host(1, {"true"}),
            (std::vector<std::string>{"ip", "netns", "exec", own_prefix() + "-r1", "true"}));
  EXPECT_TRUE(topology->command_in_host(2, {"true"}).empty());

  // The simulated CAN bus lives in /dev/shm: a file made there by a process
  // in the robot's namespace is the host's file.
  const std::filesystem::path marker = "/dev/shm/swarm-netns-test-" + std::to_string(::getpid());
  std::filesystem::remove(marker);
  const auto [exit_code, out] =
      run(topology->command_in_host(1, {"sh", "-c", "echo robot > " + marker.string()}));
  EXPECT_EQ(exit_code, 0) << out;
  EXPECT_TRUE(std::filesystem::exists(marker));
  std::filesystem::remove(marker);

  // And it really is the robot's network: eth0 with the robot's address.
  const auto [ip_exit, addresses] =
      run(topology->command_in_host(1, {"ip", "-4", "-o", "addr", "show", "dev", "eth0"}));
  EXPECT_EQ(ip_exit, 0);
  EXPECT_NE(addresses.find("198.51.100.11/24"), std::string::npos) << addresses;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 5 && std::string_view(argv[1]) == kSendMode) {
    return send_datagrams(argv[2], argv[3], argv[4]);
  }
  if (argc == 6 && std::string_view(argv[1]) == kReceiveMode) {
    return receive_datagram(argv[2], argv[3], argv[4], argv[5]);
  }
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
