// Two firmware_app processes, each on its own simulated CAN bus with this
// test as both plants, in one swarm over Fast DDS with the robots' network
// profiles (multicast discovery; inside the private network namespace the
// test suite runs in, so nothing leaves the machine): each publishes
// swarm/state with its loop statistics, and each takes in rules the other
// published. Then the same with DDS Security (issue #10): identities from
// scripts/make-swarm-security.sh in each robot's dds.security, a monitor
// identity for swarm_dds echo, and an echo without an identity that hears
// nothing.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "firmware_process.hpp"
#include "sim_plant.hpp"

namespace swarm::firmware_app {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

constexpr int kDomain = 90;
constexpr int kSecureDomain = 91;

class FirmwareSwarmTest : public ::testing::Test {
 protected:
  void SetUp() override {
    folder_ = fs::temp_directory_path() / ("swarm-firmware-swarm-" + std::to_string(::getpid()));
    fs::remove_all(folder_);
    fs::create_directories(folder_);
    ::setenv("SWARM_CAN_SIM_DIR", folder_.c_str(), 1);
  }
  void TearDown() override {
    ::unsetenv("SWARM_CAN_SIM_DIR");
    fs::remove_all(folder_);
  }
  // With `secure`, the identities of this test's swarm (make_identities).
  fs::path write_config(int robot, bool secure = false) {
    fs::path path = folder_ / ("robot" + std::to_string(robot) + ".yaml");
    std::ofstream(path) << "robot:\n  id: " << robot << "\n  goal: [50.0, 0.0]\n"
                        << "can:\n  port: \"sim:swarm" << robot << "?node=robot\"\n"
                        << "sensors:\n  count: " << int{testing::kPlantSensors} << "\n"
                        << "dds:\n  enabled: true\n  domain: " << (secure ? kSecureDomain : kDomain)
                        << "\n  partition: firmware-test\n  profiles_file: "
                        << SWARM_PROFILES_FILE
                        // The robots' network profiles: UDPv4 with multicast
                        // discovery (and shared memory), UDPv4 only.
                        << "\n  participant_profile: "
                        << (robot == 1 ? "swarm.participant" : "swarm.participant.udp") << "\n"
                        << (secure ? "  security:\n    directory: identities/robot-" +
                                         std::to_string(robot) + "\n"
                                   : std::string())
                        << "control:\n  clock: sync\n  sync_timeout_s: 30.0\n"
                        // Share early: rules with little experience, often.
                        << "learner:\n  sharing:\n    publish_period_s: 0.5\n"
                        << "    min_experience: 2\n    max_error: 1000\n"
                        << "persistence:\n  population_file: robot" << robot << ".pop\n"
                        << "realtime:\n  lock_memory: false\n";
    return path;
  }
  // The swarm's identities in folder_/identities (robot-1, robot-2, monitor).
  [[nodiscard]] bool make_identities() const {
    const std::string command = std::string(SWARM_MAKE_SWARM_SECURITY) + " init --out " +
                                (folder_ / "identities").string() +
                                " --swarm firmware-test --robots 2 --domain " +
                                std::to_string(kSecureDomain) + " > /dev/null";
    return std::system(command.c_str()) == 0;
  }
  // Lock-steps two robots and checks what they published and took.
  void exchange(bool secure);
  fs::path folder_;
};

TEST_F(FirmwareSwarmTest, TwoRobotsPublishTheirLoopStateAndTakeEachOthersRules) {
  exchange(false);
}

TEST_F(FirmwareSwarmTest, TwoSecureRobotsDoTheSameUnheardByAParticipantWithoutIdentity) {
  ASSERT_TRUE(make_identities());
  exchange(true);
}

void FirmwareSwarmTest::exchange(bool secure) {
  testing::Plant plant1("swarm1");
  testing::Plant plant2("swarm2");
  testing::FirmwareProcess robot1(folder_, write_config(1, secure), "robot1");
  testing::FirmwareProcess robot2(folder_, write_config(2, secure), "robot2");
  const std::string domain = std::to_string(secure ? kSecureDomain : kDomain);
  std::vector<std::string> echo_command{
      SWARM_DDS_PATH,  "echo",       "swarm/state",       "--domain",  domain, "--partition",
      "firmware-test", "--profiles", SWARM_PROFILES_FILE, "--timeout", "120"};
  std::vector<std::string> outsider_command = echo_command;
  if (secure) {
    echo_command.emplace_back("--security");
    echo_command.push_back((folder_ / "identities" / "monitor").string());
  }
  testing::FirmwareProcess echo(folder_, "echo", false, echo_command);
  // With security, a participant without an identity on the same domain
  // and partition: it must hear neither robot.
  std::optional<testing::FirmwareProcess> outsider;
  if (secure)
    outsider.emplace(folder_, "outsider", false, outsider_command);
  // Lock-step both robots, each in its own surroundings (so that their
  // rules differ); first until both are heard on swarm/state, then for
  // 40 s of plant time. Secure discovery is a handshake per pair of
  // participants (the robots, the monitor, the outsider), slow on a loaded
  // machine with sanitizers: up to 45 s, and on a failure every process's
  // log (Fast DDS prints its security errors there).
  std::array<std::uint32_t, 2> tick{};
  std::array<testing::Plant*, 2> plants{&plant1, &plant2};
  const auto heard_both = [&] {
    const std::string out = echo.out();
    return out.find("\"robot\":1") != std::string::npos &&
           out.find("\"robot\":2") != std::string::npos;
  };
  const auto discovery_deadline = std::chrono::steady_clock::now() + 45s;
  for (int k = 0; k < 4000; ++k) {
    if (k == 10) {
      while (!heard_both() && std::chrono::steady_clock::now() < discovery_deadline)
        std::this_thread::sleep_for(20ms);
      ASSERT_TRUE(heard_both()) << "swarm_dds echo heard:\n"
                                << echo.out().substr(0, 1500) << "\necho's log:\n"
                                << echo.err() << "\nrobot 1's log:\n"
                                << robot1.out() << robot1.err() << "\nrobot 2's log:\n"
                                << robot2.out() << robot2.err();
    }
    for (std::size_t r = 0; r < 2; ++r) {
      for (int attempt = 0;; ++attempt) {
        ++tick[r];
        plants[r]->send_readings(r == 0 ? 1.5 : 0.7);
        plants[r]->send_sync(tick[r]);
        if (plants[r]->next_motor(0.01, attempt < 300 ? 100ms : 0ms))
          break;
        ASSERT_LT(attempt, 300) << "robot " << r + 1 << " never answered";
      }
    }
  }
  robot1.signal(SIGTERM);
  robot2.signal(SIGTERM);
  ASSERT_EQ(robot1.wait(), 0) << robot1.err();
  ASSERT_EQ(robot2.wait(), 0) << robot2.err();
  echo.signal(SIGTERM);
  echo.wait();
  if (outsider) {
    outsider->signal(SIGTERM);
    outsider->wait();
    EXPECT_EQ(outsider->out().find("\"robot\""), std::string::npos)
        << "a participant without an identity heard the swarm: " << outsider->out().substr(0, 500);
    EXPECT_NE(robot1.err().find("security on (PKI-DH, Access-Permissions, AES-GCM-GMAC"),
              std::string::npos)
        << robot1.err();
  }

  // swarm/state: both robots, driving, with their loop statistics.
  std::set<int> driving;
  std::uint64_t most_steps = 0;
  std::istringstream lines(echo.out());
  for (std::string line; std::getline(lines, line);) {
    const auto j = nlohmann::json::parse(line, nullptr, false);
    if (j.is_discarded() || !j.contains("loop_steps"))
      continue;
    EXPECT_TRUE(j["valid"].get<bool>()) << line;
    if (j["status"] == "DRIVING")
      driving.insert(j["robot"].get<int>());
    most_steps = std::max(most_steps, j["loop_steps"].get<std::uint64_t>());
  }
  EXPECT_EQ(driving, (std::set<int>{1, 2})) << echo.out().substr(0, 2000);
  EXPECT_GT(most_steps, 1000U);

  for (testing::FirmwareProcess* robot : {&robot1, &robot2}) {
    const auto stats = nlohmann::json::parse(robot->stats());
    EXPECT_GT(stats["rules_published"].get<std::uint64_t>(), 0U) << robot->stats();
    EXPECT_GT(stats["rules_taken"].get<std::uint64_t>(), 0U) << robot->stats();
    EXPECT_EQ(stats["fault_entries"].get<std::uint64_t>(), 0U) << robot->stats();
  }
}

}  // namespace
}  // namespace swarm::firmware_app
