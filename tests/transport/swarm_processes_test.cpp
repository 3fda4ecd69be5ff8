// Robot processes on one DDS domain (swarm_test_robot, one SwarmNode
// each): four exchange rules and a late joiner gets the public rule set; a
// robot killed with SIGKILL leaves the others' membership within the lease;
// and robots that only know a Fast DDS discovery server find each other
// through it.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <map>
#include <optional>
#include <regex>
#include <string>
#include <thread>
#include <vector>

namespace {

using namespace std::chrono_literals;

constexpr int kFourRobotsDomain = 61;
constexpr int kKillDomain = 62;
constexpr int kDiscoveryServerDomain = 63;
constexpr int kDiscoveryServerPort = 11911;

double monotonic_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// A child process whose stdout we read line by line.
class Process {
 public:
  explicit Process(std::vector<std::string> arguments) {
    int out[2];
    if (::pipe(out) != 0)
      return;
    pid_ = ::fork();
    if (pid_ == 0) {
      ::dup2(out[1], STDOUT_FILENO);
      ::close(out[0]);
      ::close(out[1]);
      std::vector<char*> argv;
      argv.reserve(arguments.size() + 1);
      for (auto& argument : arguments)
        argv.push_back(argument.data());
      argv.push_back(nullptr);
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
    ::close(out[1]);
    out_ = out[0];
    ::fcntl(out_, F_SETFL, O_NONBLOCK);
  }
  ~Process() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
    if (out_ >= 0)
      ::close(out_);
  }
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  // Reads what is there; the complete lines so far.
  const std::vector<std::string>& lines() {
    char buffer[4096];
    for (;;) {
      const ssize_t got = ::read(out_, buffer, sizeof buffer);
      if (got <= 0)
        break;
      pending_.append(buffer, static_cast<std::size_t>(got));
    }
    for (auto end = pending_.find('\n'); end != std::string::npos; end = pending_.find('\n')) {
      lines_.push_back(pending_.substr(0, end));
      pending_.erase(0, end + 1);
    }
    return lines_;
  }
  // The first line containing `text`, waiting up to `limit`.
  std::optional<std::string> wait_for(const std::string& text, std::chrono::milliseconds limit) {
    const auto deadline = std::chrono::steady_clock::now() + limit;
    for (;;) {
      for (const auto& line : lines()) {
        if (line.find(text) != std::string::npos)
          return line;
      }
      if (std::chrono::steady_clock::now() > deadline)
        return std::nullopt;
      std::this_thread::sleep_for(20ms);
    }
  }
  void kill_hard() {
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, nullptr, 0);
    pid_ = -1;
  }
  bool started() const { return pid_ > 0; }

 private:
  pid_t pid_ = -1;
  int out_ = -1;
  std::string pending_;
  std::vector<std::string> lines_;
};

std::vector<std::string> robot_arguments(int robot, int domain,
                                         std::vector<std::string> extra = {}) {
  std::vector<std::string> arguments = {
      SWARM_TEST_ROBOT,       "--robot",    std::to_string(robot), "--domain",
      std::to_string(domain), "--profiles", SWARM_PROFILES_FILE};
  arguments.insert(arguments.end(), extra.begin(), extra.end());
  return arguments;
}

double field(const std::string& line, const std::string& name) {
  const std::regex pattern("\"" + name + "\":([-0-9.eE+]+)");
  std::smatch match;
  return std::regex_search(line, match, pattern) ? std::stod(match[1]) : -1.0;
}

// "rules_by_origin":{"1":5,"2":5} -> {1: 5, 2: 5}
std::map<int, long> rules_by_origin(const std::string& summary) {
  std::map<int, long> counts;
  const auto start = summary.find("\"rules_by_origin\":{");
  if (start == std::string::npos)
    return counts;
  const auto end = summary.find('}', start);
  const std::string body = summary.substr(start, end - start);
  const std::regex entry("\"([0-9]+)\":([0-9]+)");
  for (auto it = std::sregex_iterator(body.begin(), body.end(), entry);
       it != std::sregex_iterator(); ++it)
    counts[std::stoi((*it)[1])] = std::stol((*it)[2]);
  return counts;
}

TEST(SwarmProcesses, FourRobotsExchangeRulesAndALateJoinerGetsThem) {
  std::vector<std::unique_ptr<Process>> robots;
  for (int robot = 1; robot <= 4; ++robot) {
    robots.push_back(std::make_unique<Process>(
        robot_arguments(robot, kFourRobotsDomain, {"--rules", "5", "--run-s", "9"})));
    ASSERT_TRUE(robots.back()->started());
  }
  for (auto& robot : robots)
    ASSERT_TRUE(robot->wait_for("\"event\":\"ready\"", 20s)) << "a robot did not start";
  // The late joiner starts once the others published their five rules.
  std::this_thread::sleep_for(3s);
  Process late(robot_arguments(5, kFourRobotsDomain, {"--run-s", "4"}));
  const auto late_summary = late.wait_for(R"("event":"summary")", 20s);
  ASSERT_TRUE(late_summary);
  const auto late_counts = rules_by_origin(*late_summary);
  for (int origin = 1; origin <= 4; ++origin)
    EXPECT_EQ(late_counts.count(origin) ? late_counts.at(origin) : 0, 5)
        << "late joiner, origin " << origin;
  for (int robot = 1; robot <= 4; ++robot) {
    const auto summary =
        robots[static_cast<std::size_t>(robot - 1)]->wait_for(R"("event":"summary")", 20s);
    ASSERT_TRUE(summary) << "robot " << robot << " did not finish";
    const auto counts = rules_by_origin(*summary);
    for (int origin = 1; origin <= 4; ++origin) {
      if (origin == robot) {
        EXPECT_EQ(counts.count(origin), 0U) << "robot " << robot << " took in its own rules";
      } else {
        EXPECT_EQ(counts.count(origin) ? counts.at(origin) : 0, 5)
            << "robot " << robot << ", origin " << origin;
      }
    }
    EXPECT_EQ(field(*summary, "rules_rejected"), 0.0);
    EXPECT_NE(summary->find("\"members\":["), std::string::npos);
  }
}

TEST(SwarmProcesses, KilledRobotLeavesTheMembershipWithinTheLease) {
  Process one(robot_arguments(1, kKillDomain, {"--run-s", "15"}));
  Process two(robot_arguments(2, kKillDomain, {"--run-s", "15"}));
  Process victim(robot_arguments(3, kKillDomain, {"--run-s", "15"}));
  for (Process* robot : {&one, &two})
    ASSERT_TRUE(robot->wait_for(R"("member":3)", 20s)) << "robot 3 never joined";
  const double killed_at = monotonic_seconds();
  victim.kill_hard();
  for (Process* robot : {&one, &two}) {
    const auto left = robot->wait_for(R"("event":"left","robot")", 10s);
    ASSERT_TRUE(left) << "robot 3 never left";
    EXPECT_NE(left->find(R"("member":3)"), std::string::npos) << *left;
    const double after = field(*left, "t") - killed_at;
    // Participant lease 3 s (profiles file), state liveliness 2 s.
    EXPECT_LT(after, 3.5) << "left " << after << " s after SIGKILL";
    RecordProperty("left_after_kill_s", std::to_string(after));
    std::printf("robot 3 left %.2f s after SIGKILL\n", after);
  }
}

TEST(SwarmProcesses, RobotsFindEachOtherThroughADiscoveryServer) {
  const char* server_binary = "/usr/bin/fast-discovery-server";
  if (::access(server_binary, X_OK) != 0)
    GTEST_SKIP() << "fast-discovery-server (Debian fastdds-tools) is not installed";
  Process server(
      {server_binary, "-i", "0", "-l", "127.0.0.1", "-p", std::to_string(kDiscoveryServerPort)});
  ASSERT_TRUE(server.started());
  const std::string locator = "127.0.0.1:" + std::to_string(kDiscoveryServerPort);
  // UDP only: with shared memory and the default discovery, robots on one
  // host could also meet without the server.
  const std::vector<std::string> client = {"--discovery-server",
                                           locator,
                                           "--participant-profile",
                                           "swarm.participant.udp",
                                           "--rules",
                                           "3",
                                           "--run-s",
                                           "8"};
  Process one(robot_arguments(1, kDiscoveryServerDomain, client));
  Process two(robot_arguments(2, kDiscoveryServerDomain, client));
  for (auto [robot, other] : {std::pair{&one, 2}, std::pair{&two, 1}}) {
    const auto summary = robot->wait_for(R"("event":"summary")", 20s);
    ASSERT_TRUE(summary);
    const auto counts = rules_by_origin(*summary);
    EXPECT_EQ(counts.count(other) ? counts.at(other) : 0, 3) << *summary;
  }
}

}  // namespace
