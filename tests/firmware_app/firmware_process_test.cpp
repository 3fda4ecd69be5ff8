// firmware_app as a process, with this test as its plant on a simulated CAN
// bus (lock-step, SYNC): bad configurations, a run stopped by SIGTERM with
// its population saved and reloaded, a corrupt population set aside, the
// robot's map saved and reloaded (a corrupt one set aside), and
// SIGKILL at an arbitrary moment losing at most one save interval. Under a
// cross build the program runs through the same emulator as the tests.
#include "firmware_process.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "sim_plant.hpp"
#include "swarm/core/map_codec.hpp"
#include "swarm/core/population_codec.hpp"
#include "swarm/firmware_app/firmware_config.hpp"
#include "swarm/firmware_app/population_store.hpp"

namespace swarm::firmware_app {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

class FirmwareProcessTest : public ::testing::Test {
 protected:
  void SetUp() override {
    folder_ = fs::temp_directory_path() / ("swarm-firmware-process-" + std::to_string(::getpid()));
    fs::remove_all(folder_);
    fs::create_directories(folder_);
    ::setenv("SWARM_CAN_SIM_DIR", folder_.c_str(), 1);
    bus_ =
        std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()).substr(0, 40);
  }
  void TearDown() override {
    ::unsetenv("SWARM_CAN_SIM_DIR");
    fs::remove_all(folder_);
  }
  fs::path write_config(const std::string& extra = "", double save_interval_s = 30.0,
                        const std::string& map_file = "") {
    fs::path path = folder_ / "robot.yaml";
    std::ofstream(path) << "robot:\n  id: 2\n  goal: [50.0, 0.0]\n"
                        << "can:\n  port: \"sim:" << bus_ << "?node=robot\"\n"
                        << "sensors:\n  count: " << int{testing::kPlantSensors} << "\n"
                        << "dds:\n  enabled: false\n"
                        << "control:\n  clock: sync\n  sync_timeout_s: 2.0\n"
                        << "persistence:\n  population_file: robot.pop\n  save_interval_s: "
                        << save_interval_s << "\n"
                        << (map_file.empty() ? "" : "  map_file: " + map_file + "\n")
                        << "realtime:\n  lock_memory: false\n"
                        << extra;
    return path;
  }
  // Steps the robot `ticks` times (after waiting for it to come up).
  static void drive(testing::Plant& plant, std::uint32_t& tick, std::uint32_t ticks) {
    for (std::uint32_t k = 0; k < ticks; ++k) {
      ++tick;
      // Until the program is up, SYNCs go unanswered: send again.
      for (int attempt = 0;; ++attempt) {
        plant.send_readings();
        plant.send_sync(tick);
        if (plant.next_motor(0.01, attempt < 200 ? 100ms : 0ms))
          break;
        ASSERT_LT(attempt, 200) << "no motor command for tick " << tick;
        ++tick;
      }
    }
  }
  // The saved population, loaded as firmware_app would; nullopt with the
  // error printed if it does not load.
  static std::optional<core::PopulationLoadResult> load(const fs::path& path) {
    const std::vector<std::uint8_t> bytes = read_whole_file(path.string()).bytes;
    auto navigator = std::make_unique<FirmwareNavigator>(FirmwareConfig{}.learner.navigator);
    core::PopulationLoadResult result = core::load_population(navigator->learner(), bytes);
    if (!result) {
      ADD_FAILURE() << path << ": " << result.error;
      return std::nullopt;
    }
    return result;
  }
  fs::path folder_;
  std::string bus_;
};

TEST_F(FirmwareProcessTest, ABadConfigurationIsNamedWithItsLineAndExitCode2) {
  const fs::path config = write_config("control:\n  rate_hz: 0\n");
  testing::FirmwareProcess bad(folder_, config, "bad");
  EXPECT_EQ(bad.wait(), 2);
  EXPECT_NE(bad.err().find("robot.yaml:"), std::string::npos) << bad.err();
}

TEST_F(FirmwareProcessTest, AMisspeltKeyIsAnErrorNotADefault) {
  std::ofstream(folder_ / "typo.yaml") << "robot:\n  id: 2\n  goal: [1, 2]\n  speeed: 3\n";
  testing::FirmwareProcess typo(folder_, folder_ / "typo.yaml", "typo");
  EXPECT_EQ(typo.wait(), 2);
  EXPECT_NE(typo.err().find("typo.yaml:4:"), std::string::npos) << typo.err();
}

TEST_F(FirmwareProcessTest, SigtermSavesThePopulationAndTheNextStartLoadsIt) {
  testing::Plant plant(bus_);
  const fs::path config = write_config();
  std::uint32_t tick = 0;
  {
    testing::FirmwareProcess first(folder_, config, "first");
    drive(plant, tick, 600);  // 6 s of plant time: a dozen decisions
    first.signal(SIGTERM);
    ASSERT_EQ(first.wait(), 0) << first.err();
    EXPECT_NE(first.out().find("control loop:"), std::string::npos) << first.out();
    EXPECT_NE(first.stats().find("\"steps\""), std::string::npos);
    EXPECT_NE(first.err().find("no population at"), std::string::npos) << first.err();
  }
  const auto saved = load(folder_ / "robot.pop");
  ASSERT_TRUE(saved);
  EXPECT_GT(saved->macro_classifiers, 0U);
  EXPECT_FALSE(fs::exists(folder_ / "robot.pop.tmp"));

  testing::FirmwareProcess second(folder_, config, "second");
  drive(plant, tick, 50);
  second.signal(SIGINT);
  ASSERT_EQ(second.wait(), 0) << second.err();
  EXPECT_NE(
      second.err().find("loaded " + std::to_string(saved->macro_classifiers) + " classifiers"),
      std::string::npos)
      << second.err();
}

TEST_F(FirmwareProcessTest, ACorruptPopulationIsSetAsideNotOverwritten) {
  std::ofstream(folder_ / "robot.pop") << "this is not a population";
  testing::Plant plant(bus_);
  testing::FirmwareProcess robot(folder_, write_config(), "corrupt");
  std::uint32_t tick = 0;
  drive(plant, tick, 100);
  robot.signal(SIGTERM);
  ASSERT_EQ(robot.wait(), 0) << robot.err();
  EXPECT_NE(robot.err().find("set aside as"), std::string::npos) << robot.err();
  std::size_t aside = 0;
  for (const auto& entry : fs::directory_iterator(folder_)) {
    if (entry.path().filename().string().starts_with("robot.pop.corrupt-")) {
      ++aside;
      EXPECT_EQ(testing::read_text(entry.path()), "this is not a population");
    }
  }
  EXPECT_EQ(aside, 1U);
  EXPECT_TRUE(load(folder_ / "robot.pop"));
}

TEST_F(FirmwareProcessTest, TheMapIsSavedWithThePopulationAndLoadedAtTheNextStart) {
  std::ofstream(folder_ / "robot.swmap") << "this is not a map";
  testing::Plant plant(bus_);
  const fs::path config = write_config("", 30.0, "robot.swmap");
  std::uint32_t tick = 0;
  {
    testing::FirmwareProcess first(folder_, config, "first");
    drive(plant, tick, 600);
    first.signal(SIGTERM);
    ASSERT_EQ(first.wait(), 0) << first.err();
    EXPECT_NE(
        first.err().find("robot.swmap: truncated: 17 bytes, a map needs at least 52; set aside as"),
        std::string::npos)
        << first.err();
  }
  std::size_t aside = 0;
  for (const auto& entry : fs::directory_iterator(folder_))
    aside += entry.path().filename().string().starts_with("robot.swmap.corrupt-") ? 1U : 0U;
  EXPECT_EQ(aside, 1U);
  const std::vector<std::uint8_t> bytes = read_whole_file((folder_ / "robot.swmap").string()).bytes;
  auto kept = std::make_unique<core::KeptMap<>>();
  const core::MapLoadResult saved =
      core::read_map(*kept, bytes, FirmwareConfig{}.learner.navigator.guidance);
  ASSERT_TRUE(saved) << saved.error;
  EXPECT_GT(saved.obstacle_cells, 0U) << "the plant's readings left no lasting obstacle";
  EXPECT_FALSE(fs::exists(folder_ / "robot.swmap.tmp"));

  testing::FirmwareProcess second(folder_, config, "second");
  drive(plant, tick, 50);
  second.signal(SIGTERM);
  ASSERT_EQ(second.wait(), 0) << second.err();
  EXPECT_NE(second.err().find("loaded a map of " + std::to_string(saved.obstacle_cells) +
                              " obstacle cells"),
            std::string::npos)
      << second.err();
  EXPECT_NE(second.stats().find("\"map_cells_loaded\": " + std::to_string(saved.obstacle_cells)),
            std::string::npos)
      << second.stats();
  // The second run kept the loaded map (the same geometry, its walls still
  // there), rather than saving a new one over it.
  const std::vector<std::uint8_t> again = read_whole_file((folder_ / "robot.swmap").string()).bytes;
  auto kept_again = std::make_unique<core::KeptMap<>>();
  const core::MapLoadResult resaved =
      core::read_map(*kept_again, again, FirmwareConfig{}.learner.navigator.guidance);
  ASSERT_TRUE(resaved) << resaved.error;
  EXPECT_EQ(kept_again->origin_x, kept->origin_x);
  EXPECT_EQ(kept_again->origin_y, kept->origin_y);
  EXPECT_EQ(kept_again->cell_size, kept->cell_size);
  EXPECT_GE(resaved.obstacle_cells, saved.obstacle_cells / 2);
}

TEST_F(FirmwareProcessTest, AMapForAnotherGoalIsSetAsideNotOverwritten) {
  auto elsewhere = std::make_unique<core::GuidanceMap<>>();
  elsewhere->reset(0.0, 0.0, 1.0, 1.0, 0.2, core::GuidanceSettings{});  // robot.goal is (50, 0)
  const std::vector<std::uint8_t> foreign = core::save_map(*elsewhere);
  ASSERT_TRUE(save_file_atomically((folder_ / "robot.swmap").string(), foreign));
  testing::Plant plant(bus_);
  testing::FirmwareProcess robot(folder_, write_config("", 30.0, "robot.swmap"), "foreign");
  std::uint32_t tick = 0;
  drive(plant, tick, 50);
  robot.signal(SIGTERM);
  ASSERT_EQ(robot.wait(), 0) << robot.err();
  EXPECT_NE(robot.err().find("not for this robot (robot.radius_m 0.2, robot.goal (50, 0)); set "
                             "aside as"),
            std::string::npos)
      << robot.err();
  bool kept_aside = false;
  for (const auto& entry : fs::directory_iterator(folder_)) {
    if (entry.path().filename().string().starts_with("robot.swmap.corrupt-"))
      kept_aside = read_whole_file(entry.path().string()).bytes == foreign;
  }
  EXPECT_TRUE(kept_aside) << "the foreign map is kept, byte for byte";
}

TEST_F(FirmwareProcessTest, SigkillLosesAtMostOneSaveInterval) {
  testing::Plant plant(bus_);
  testing::FirmwareProcess robot(folder_, write_config("", 1.0), "killed");
  std::uint32_t tick = 0;
  // Drive for about 3.5 s of wall time: three periodic saves.
  const auto start = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - start < 3500ms)
    drive(plant, tick, 10);
  robot.signal(SIGKILL);
  const auto killed_at = fs::file_time_type::clock::now();
  ASSERT_EQ(robot.wait(), -SIGKILL);
  ASSERT_TRUE(fs::exists(folder_ / "robot.pop"));
  EXPECT_TRUE(load(folder_ / "robot.pop"));
  // The last save is at most one interval (1 s, plus a step's slack) old.
  const auto age = killed_at - fs::last_write_time(folder_ / "robot.pop");
  EXPECT_LT(age, 1500ms) << std::chrono::duration_cast<std::chrono::milliseconds>(age).count();
}

}  // namespace
}  // namespace swarm::firmware_app
