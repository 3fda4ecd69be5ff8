// The HIL plant's CAN side (sim/hil/hil_swarm) against stand-in firmware
// threads on simulated buses: what it sends each step, how it waits in
// lock-step (allocating nothing), what it does when a robot is silent or
// late, real-time pacing and the candump log.
#include "swarm/sim/hil/hil_swarm.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "allocation_counter.hpp"
#include "swarm/drivers/motor_frame.hpp"
#include "swarm/drivers/pose_frame.hpp"
#include "swarm/drivers/range_frame.hpp"
#include "swarm/drivers/sync_frame.hpp"
#include "swarm/sim/hil/fault_plan.hpp"

namespace swarm::sim::hil {
namespace {

using namespace std::chrono_literals;

// A firmware stand-in: reads what the plant sends and, for each SYNC,
// answers with a motor frame whose speed tells which tick it answers
// (v = tick / 1000 m/s) and whose turn rate echoes the pose's x.
class FakeFirmware {
 public:
  explicit FakeFirmware(const std::string& bus) {
    auto opened = drivers::open_can_port("sim:" + bus + "?node=robot");
    if (!opened)
      throw std::runtime_error(opened.error);
    port_ = std::move(opened.port);
    thread_ = std::thread([this] { loop(); });
  }
  ~FakeFirmware() {
    stop_ = true;
    thread_.join();
  }
  // Ticks from which on it says nothing; a delay before each answer.
  std::atomic<std::uint32_t> silent_from{0xFFFFFFFF};
  std::atomic<int> delay_ms{0};
  std::atomic<std::uint32_t> delay_only_tick{0};  // 0: every tick

  struct Seen {
    std::vector<drivers::RangeReading> ranges;
    std::vector<drivers::PoseReading> poses;
    std::vector<drivers::EpisodeGoal> goals;
    std::vector<drivers::SyncTick> syncs;
  };
  Seen seen() {
    const std::lock_guard lock(mutex_);
    return seen_;
  }
  // Real time: answers every pose with a motor frame, no SYNC needed.
  std::atomic<bool> answer_poses{false};

 private:
  void answer(std::uint32_t tick) {
    drivers::MotorCommand c;
    c.v_mps = static_cast<double>(tick) / 1000.0;
    c.omega_radps = last_x_;
    c.sequence = sequence_++;
    (void)port_->write(drivers::encode_motor(c));
  }
  void loop() {
    drivers::ReceivedFrame r;
    while (!stop_) {
      if (port_->read(r) != drivers::ReadStatus::kFrame) {
        std::this_thread::sleep_for(50us);
        continue;
      }
      const canid_t id = r.frame.can_id & CAN_SFF_MASK;
      const std::lock_guard lock(mutex_);
      if (id == drivers::kSyncFrameId) {
        const auto sync = drivers::decode_sync(r.frame);
        seen_.syncs.push_back(sync.sync);
        const std::uint32_t tick = sync.sync.tick;
        if (tick >= silent_from)
          continue;
        if (delay_ms > 0 && (delay_only_tick == 0 || delay_only_tick == tick))
          std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms.load()));
        answer(tick);
      } else if (id == drivers::kPoseFrameId) {
        const auto pose = drivers::decode_pose(r.frame);
        seen_.poses.push_back(pose.pose);
        last_x_ = pose.pose.x_m;
        if (answer_poses)
          answer(static_cast<std::uint32_t>(seen_.poses.size()));
      } else if (id == drivers::kGoalFrameId) {
        seen_.goals.push_back(drivers::decode_goal(r.frame).goal);
      } else if (id >= drivers::kRangeFrameBaseId && id < drivers::kRangeFrameBaseId + 32) {
        seen_.ranges.push_back(drivers::decode_range(r.frame).reading);
      }
    }
  }
  std::unique_ptr<drivers::CanPort> port_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::mutex mutex_;
  Seen seen_;
  double last_x_ = 0.0;
  std::uint8_t sequence_ = 0;
};

class HilSwarmTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char pattern[] = "/tmp/hil_swarm_test.XXXXXX";
    ASSERT_NE(::mkdtemp(pattern), nullptr);
    folder_ = pattern;
    ::setenv("SWARM_CAN_SIM_DIR", folder_.c_str(), 1);
    sensor_ = RangeSensorModel::evenly_spaced(4, 2.0);
  }
  void TearDown() override {
    ::unsetenv("SWARM_CAN_SIM_DIR");
    std::error_code ignored;
    std::filesystem::remove_all(folder_, ignored);
  }

  std::unique_ptr<HilSwarm> make(std::size_t robots, HilSwarmSettings settings = {},
                                 bool log = false) {
    std::vector<HilRobotBusSettings> buses;
    for (std::size_t i = 0; i < robots; ++i) {
      buses.push_back({"sim:r" + std::to_string(i + 1) + "?node=plant",
                       log ? folder_ + "/r" + std::to_string(i + 1) + ".log" : "",
                       "robot" + std::to_string(i + 1)});
    }
    auto created = HilSwarm::create(settings, buses);
    EXPECT_TRUE(created) << created.error;
    return std::move(created.swarm);
  }

  Observation observation(double x, double first_range = 0.5) const {
    Observation o;
    o.sensor = &sensor_;
    o.scan.rays = 4;
    o.scan.distance = {first_range, 1.25, 2.0, 0.75};
    o.scan.dropped[3] = true;
    o.self = {x, 2.5, 0.5, 0.0, 0.0};
    o.goal = {9.0, 4.0};
    return o;
  }

  std::string folder_;
  RangeSensorModel sensor_;
};

TEST_F(HilSwarmTest, LockStepSendsReadingsPoseGoalAndSyncAndTakesEachRobotsAnswer) {
  auto swarm = make(2);
  FakeFirmware one("r1");
  FakeFirmware two("r2");
  ASSERT_EQ(swarm->wait_for_robots(5.0), "");
  std::vector<Observation> obs{observation(1.0), observation(3.0)};
  std::vector<MotionCommand> commands(2);
  ASSERT_TRUE(swarm->start_episode(obs, true));
  for (int step = 1; step <= 3; ++step) {
    obs[0].self.x = 1.0 + step;
    ASSERT_TRUE(swarm->exchange(obs, commands)) << swarm->error();
    // Each answer is to this step's SYNC and this step's pose.
    EXPECT_NEAR(commands[0].v, step / 1000.0, 1e-9);
    EXPECT_NEAR(commands[0].omega, 1.0 + step, 1e-3);
    EXPECT_NEAR(commands[1].omega, 3.0, 1e-3);
  }
  const FakeFirmware::Seen seen = one.seen();
  ASSERT_EQ(seen.syncs.size(), 3U);
  EXPECT_EQ(seen.syncs[0].tick, 1U);
  EXPECT_EQ(seen.syncs[2].tick, 3U);
  EXPECT_EQ(seen.syncs[0].period_us, 100000U);
  ASSERT_EQ(seen.ranges.size(), 12U);
  EXPECT_EQ(seen.ranges[0].distance_mm, 500);
  EXPECT_EQ(seen.ranges[0].status, drivers::RangeStatus::kOk);
  EXPECT_EQ(seen.ranges[1].distance_mm, 1250);
  EXPECT_EQ(seen.ranges[2].status, drivers::RangeStatus::kNoEcho);  // at the maximum range
  EXPECT_EQ(seen.ranges[3].status, drivers::RangeStatus::kNoEcho);  // dropped
  EXPECT_EQ(seen.ranges[4].sequence, 1);                            // sensor 0 again
  ASSERT_EQ(seen.goals.size(), 3U);
  EXPECT_EQ(seen.goals[0].episode, 1);
  EXPECT_NEAR(seen.goals[0].x_m, 9.0, 1e-3);
  EXPECT_EQ(swarm->counters(0).responses, 3U);
  EXPECT_EQ(swarm->counters(1).response_timeouts, 0U);

  ASSERT_TRUE(swarm->start_episode(obs, true));
  ASSERT_TRUE(swarm->exchange(obs, commands));
  EXPECT_EQ(one.seen().goals.back().episode, 2);  // the next episode's number
}

TEST_F(HilSwarmTest, ALockStepExchangeAllocatesNothingAfterTheFirst) {
  auto swarm = make(3);
  FakeFirmware one("r1");
  FakeFirmware two("r2");
  FakeFirmware three("r3");
  ASSERT_EQ(swarm->wait_for_robots(5.0), "");
  std::vector<Observation> obs{observation(1.0), observation(2.0), observation(3.0)};
  std::vector<MotionCommand> commands(3);
  ASSERT_TRUE(swarm->start_episode(obs, true));
  ASSERT_TRUE(swarm->exchange(obs, commands)) << swarm->error();
  // Counted on this thread only: the stand-in firmware threads allocate.
  const long before = swarm::testing::heap_operations_on_this_thread();
  bool exchanged = true;
  for (int step = 0; step < 20; ++step)
    exchanged = swarm->exchange(obs, commands) && exchanged;
  const long heap_operations = swarm::testing::heap_operations_on_this_thread() - before;
  ASSERT_TRUE(exchanged) << swarm->error();
  EXPECT_EQ(heap_operations, 0);
  EXPECT_EQ(swarm->counters(2).responses, 21U);  // every step waited for its answers
}

TEST_F(HilSwarmTest, ASilentRobotTimesOutThenStopsWhileTheOthersGoOn) {
  HilSwarmSettings settings;
  settings.response_timeout_s = 0.05;
  settings.first_response_timeout_s = 2.0;
  settings.command_timeout_s = 0.25;  // 2.5 steps of 0.1 s
  auto swarm = make(2, settings);
  FakeFirmware one("r1");
  FakeFirmware two("r2");
  two.silent_from = 3;
  std::vector<Observation> obs{observation(1.0), observation(3.0)};
  std::vector<MotionCommand> commands(2);
  ASSERT_TRUE(swarm->start_episode(obs, true));
  for (int step = 1; step <= 2; ++step)
    ASSERT_TRUE(swarm->exchange(obs, commands));
  EXPECT_NEAR(commands[1].v, 0.002, 1e-9);
  // Tick 3 and 4: robot 2 is silent; its last command holds for the command
  // timeout, then the motors stop; robot 1 is answered every step.
  const auto before = std::chrono::steady_clock::now();
  ASSERT_TRUE(swarm->exchange(obs, commands));
  const double waited =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - before).count();
  EXPECT_GE(waited, 0.05);
  EXPECT_LT(waited, 1.0);
  EXPECT_NEAR(commands[0].v, 0.003, 1e-9);
  EXPECT_NEAR(commands[1].v, 0.002, 1e-9);  // 0.1 s old: still valid
  ASSERT_TRUE(swarm->exchange(obs, commands));
  ASSERT_TRUE(swarm->exchange(obs, commands));
  EXPECT_NEAR(commands[0].v, 0.005, 1e-9);
  EXPECT_EQ(commands[1].v, 0.0);  // 0.3 s old: a safe stop
  EXPECT_EQ(commands[1].omega, 0.0);
  EXPECT_EQ(swarm->counters(1).response_timeouts, 3U);
  EXPECT_GE(swarm->counters(1).safe_stop_steps, 1U);
  EXPECT_EQ(swarm->counters(0).response_timeouts, 0U);
}

TEST_F(HilSwarmTest, ALateAnswerIsNotTakenForTheNextStep) {
  HilSwarmSettings settings;
  settings.response_timeout_s = 0.05;
  auto swarm = make(1, settings);
  FakeFirmware one("r1");
  std::vector<Observation> obs{observation(1.0)};
  std::vector<MotionCommand> commands(1);
  ASSERT_TRUE(swarm->start_episode(obs, true));
  ASSERT_TRUE(swarm->exchange(obs, commands));  // tick 1, answered
  one.delay_only_tick = 2;
  one.delay_ms = 120;
  ASSERT_TRUE(swarm->exchange(obs, commands));  // tick 2: times out
  EXPECT_NEAR(commands[0].v, 0.001, 1e-9);      // tick 1's command holds
  std::this_thread::sleep_for(150ms);           // tick 2's answer arrives now
  ASSERT_TRUE(swarm->exchange(obs, commands));  // tick 3
  EXPECT_NEAR(commands[0].v, 0.003, 1e-9);
  EXPECT_EQ(swarm->counters(0).late_responses, 1U);
  EXPECT_EQ(swarm->counters(0).response_timeouts, 1U);
  EXPECT_EQ(swarm->counters(0).responses, 2U);
}

TEST_F(HilSwarmTest, RealTimeStepsAtTheWallClockRateWithoutSync) {
  HilSwarmSettings settings;
  settings.clock = HilClock::kRealTime;
  settings.period_s = 0.01;
  settings.command_timeout_s = 0.05;
  auto swarm = make(1, settings);
  FakeFirmware one("r1");
  one.answer_poses = true;
  std::vector<Observation> obs{observation(1.0)};
  std::vector<MotionCommand> commands(1);
  ASSERT_TRUE(swarm->start_episode(obs, true));
  const auto before = std::chrono::steady_clock::now();
  for (int step = 0; step < 30; ++step)
    ASSERT_TRUE(swarm->exchange(obs, commands));
  const double took =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - before).count();
  EXPECT_GE(took, 0.28);
  EXPECT_LT(took, 2.0);
  EXPECT_TRUE(one.seen().syncs.empty());
  // The last step's frames may still be on their way.
  for (int wait = 0; wait < 100 && one.seen().poses.size() < 30; ++wait)
    std::this_thread::sleep_for(10ms);
  EXPECT_EQ(one.seen().poses.size(), 30U);
  EXPECT_GT(commands[0].v, 0.0);  // the latest answer
  EXPECT_NEAR(commands[0].omega, 1.0, 1e-3);
}

TEST_F(HilSwarmTest, TheCandumpLogHoldsBothDirections) {
  auto swarm = make(1, {}, true);
  {
    FakeFirmware one("r1");
    std::vector<Observation> obs{observation(1.0)};
    std::vector<MotionCommand> commands(1);
    ASSERT_TRUE(swarm->start_episode(obs, true));
    for (int step = 0; step < 2; ++step)
      ASSERT_TRUE(swarm->exchange(obs, commands));
  }
  ASSERT_EQ(swarm->close_logs(), "");
  std::ifstream in(folder_ + "/r1.log");
  std::stringstream text;
  text << in.rdbuf();
  const std::string log = text.str();
  EXPECT_NE(log.find(" robot1 080#01000000A0860100"), std::string::npos) << log;  // SYNC tick 1
  EXPECT_NE(log.find(" robot1 180#"), std::string::npos);
  EXPECT_NE(log.find(" robot1 190#"), std::string::npos);
  EXPECT_NE(log.find(" robot1 100#F4010000"), std::string::npos);  // 500 mm, ok, sequence 0
  EXPECT_NE(log.find(" robot1 200#"), std::string::npos);          // the robot's answer
}

TEST_F(HilSwarmTest, AWaitHookErrorEndsTheStepWithThatError) {
  auto swarm = make(1);
  FakeFirmware one("r1");
  one.silent_from = 1;
  swarm->set_wait_hook([] { return std::string("robot 1's firmware stopped (exit 1)"); });
  std::vector<Observation> obs{observation(1.0)};
  std::vector<MotionCommand> commands(1);
  ASSERT_TRUE(swarm->start_episode(obs, true));
  EXPECT_FALSE(swarm->exchange(obs, commands));
  EXPECT_EQ(swarm->error(), "robot 1's firmware stopped (exit 1)");
}

TEST_F(HilSwarmTest, WaitingForRobotsThatNeverJoinNamesTheFirstMissing) {
  auto swarm = make(2);
  FakeFirmware one("r1");
  const std::string problem = swarm->wait_for_robots(0.2);
  EXPECT_NE(problem.find("1 robot(s) did not join"), std::string::npos) << problem;
  EXPECT_NE(problem.find("robot 2 on sim:r2?node=plant"), std::string::npos) << problem;
}

TEST(HilSwarmCreate, ABadBusIsReportedWithTheRobot) {
  std::vector<HilRobotBusSettings> buses{{"sim:has space", "", "robot1"}};
  auto created = HilSwarm::create({}, buses);
  EXPECT_FALSE(created);
  EXPECT_NE(created.error.find("robot 1: "), std::string::npos) << created.error;
}

}  // namespace
}  // namespace swarm::sim::hil

namespace swarm::sim::hil {
namespace {

TEST(FaultPlan, ParsesEveryKindAndDescribesItTheSameWay) {
  const auto drop = parse_fault("drop:3=0.1", 4);
  ASSERT_TRUE(drop) << drop.error;
  EXPECT_EQ(drop.fault.kind, FaultKind::kDrop);
  EXPECT_EQ(drop.fault.robot, 3U);
  EXPECT_DOUBLE_EQ(drop.fault.probability, 0.1);
  const auto bus_off = parse_fault("bus-off:2@1.5+0.25", 4);
  ASSERT_TRUE(bus_off) << bus_off.error;
  EXPECT_EQ(bus_off.fault.kind, FaultKind::kBusOff);
  EXPECT_DOUBLE_EQ(bus_off.fault.at_s, 1.5);
  EXPECT_DOUBLE_EQ(bus_off.fault.duration_s, 0.25);
  EXPECT_EQ(describe_fault(bus_off.fault), "bus-off:2@1.5+0.25");
  const auto kill = parse_fault("kill:4@0", 4);
  ASSERT_TRUE(kill) << kill.error;
  EXPECT_EQ(describe_fault(kill.fault), "kill:4@0");
  EXPECT_TRUE(parse_fault("link-down:1@5+10", 1));
  EXPECT_TRUE(parse_fault("corrupt:1=1", 1));
}

TEST(FaultPlan, NamesWhatIsWrong) {
  const auto expect_error = [](std::string_view spec, std::string_view words) {
    const auto parsed = parse_fault(spec, 4);
    EXPECT_FALSE(parsed) << spec;
    EXPECT_NE(parsed.error.find(words), std::string::npos) << spec << ": " << parsed.error;
    EXPECT_EQ(parsed.error.rfind("--fault ", 0), 0U) << parsed.error;
  };
  expect_error("drop", "expected KIND:");
  expect_error("unplug:1@2", "unknown fault kind 'unplug'");
  expect_error("drop:0=0.1", "K must be a robot number 1..4");
  expect_error("drop:5=0.1", "K must be a robot number 1..4");
  expect_error("drop:x=0.1", "K must be");
  expect_error("drop:1=1.5", "P must be a probability");
  expect_error("drop:1=nan", "P must be a probability");
  expect_error("drop:1", "expected drop:K=P");
  expect_error("kill:1", "expected kill:K@T");
  expect_error("kill:1@-1", "T must be seconds");
  expect_error("kill:1@inf", "T must be seconds");
  expect_error("bus-off:1@2", "expected bus-off:K@T+D");
  expect_error("bus-off:1@2+0", "D must be seconds in (0, 86400]");
  expect_error("link-down:1@2+1e9", "D must be seconds");
}

}  // namespace
}  // namespace swarm::sim::hil
