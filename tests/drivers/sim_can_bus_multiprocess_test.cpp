// Three processes on one simulated bus: every node sees one global order,
// loopback reaches only the nodes that asked, nodes join and leave (also by
// SIGKILL) without disturbing the others, and fault injection is counted.
// Each child is a fork() that opens its own port and reports through a pipe.
#include <gtest/gtest.h>
#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <functional>
#include <string>

#include "swarm/drivers/sim_can_bus.hpp"

namespace swarm::drivers {
namespace {

// What a child reports: counts and an order fingerprint of what it read.
struct ChildReport {
  std::uint64_t frames = 0;
  std::uint64_t fingerprint = 1469598103934665603ULL;  // FNV-1a over (id, data[0], data[1])
  std::uint64_t error_frames = 0;
  std::uint64_t bus_off_frames = 0;
  std::uint64_t restarted_frames = 0;
  std::uint64_t own_frames = 0;
  std::uint64_t rx_lost = 0;
  std::uint64_t write_refused_bus_off = 0;
  bool order_ok = true;  // each writer's frames arrived in the order written
  bool opened = false;
};

void add(ChildReport& report, const can_frame& frame) {
  for (const std::uint64_t byte :
       {std::uint64_t{frame.can_id & 0xffU}, std::uint64_t{frame.can_id >> 8U},
        std::uint64_t{frame.data[0]}, std::uint64_t{frame.data[1]}}) {
    report.fingerprint = (report.fingerprint ^ byte) * 1099511628211ULL;
  }
}

std::uint16_t counter_of(const can_frame& frame) {
  return static_cast<std::uint16_t>(frame.data[0] | frame.data[1] << 8U);
}

can_frame numbered(canid_t id, std::uint16_t counter) {
  can_frame frame{};
  frame.can_id = id;
  frame.can_dlc = 2;
  frame.data[0] = static_cast<std::uint8_t>(counter & 0xffU);
  frame.data[1] = static_cast<std::uint8_t>(counter >> 8U);
  return frame;
}

class Child {
 public:
  // Runs `body` in a child process; it gets a pipe to wait on for "go".
  explicit Child(const std::function<void(ChildReport&, int go_fd)>& body) {
    std::array<int, 2> result{};
    std::array<int, 2> go{};
    if (::pipe(result.data()) != 0 || ::pipe(go.data()) != 0)
      return;
    pid_ = ::fork();
    if (pid_ == 0) {
      ::close(result[0]);
      ::close(go[1]);
      ChildReport report;
      body(report, go[0]);
      (void)!::write(result[1], &report, sizeof report);
      ::_exit(0);
    }
    ::close(result[1]);
    ::close(go[0]);
    result_fd_ = result[0];
    go_fd_ = go[1];
  }
  ~Child() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
    if (result_fd_ >= 0)
      ::close(result_fd_);
    if (go_fd_ >= 0)
      ::close(go_fd_);
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  void go() const {
    const char byte = 1;
    (void)!::write(go_fd_, &byte, 1);
  }
  // Waits for the child's report (false on timeout or a crash).
  bool report(ChildReport& out, int timeout_ms = 20000) {
    pollfd descriptor{result_fd_, POLLIN, 0};
    if (::poll(&descriptor, 1, timeout_ms) != 1)
      return false;
    const bool got = ::read(result_fd_, &out, sizeof out) == static_cast<ssize_t>(sizeof out);
    int status = 0;
    ::waitpid(pid_, &status, 0);
    pid_ = -1;
    return got && WIFEXITED(status) && WEXITSTATUS(status) == 0;
  }
  void kill_hard() {
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, nullptr, 0);
    pid_ = -1;
  }

 private:
  pid_t pid_ = -1;
  int result_fd_ = -1;
  int go_fd_ = -1;
};

void wait_for_go(int go_fd) {
  char byte = 0;
  (void)!::read(go_fd, &byte, 1);
}

// Reads frames until `count` data frames arrived or `timeout_ms` passed.
void read_into(CanPort& port, ChildReport& report, std::uint64_t count, int timeout_ms,
               canid_t own_id = 0) {
  std::array<std::int32_t, 0x800> last{};
  last.fill(-1);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  do {
    ReceivedFrame received;
    const ReadStatus status = port.read(received);
    if (status == ReadStatus::kFrame) {
      ++report.frames;
      add(report, received.frame);
      if (received.frame.can_id == own_id)
        ++report.own_frames;
      const auto id = received.frame.can_id & CAN_SFF_MASK;
      const std::int32_t counter = counter_of(received.frame);
      if (counter <= last[id])
        report.order_ok = false;
      last[id] = counter;
    } else if (status == ReadStatus::kErrorFrame) {
      ++report.error_frames;
      report.bus_off_frames += received.error.bus_off ? 1U : 0U;
      // While bus-off, a write is refused.
      if (received.error.bus_off && port.write(numbered(0x200, 0)) == WriteStatus::kBusOff) {
        ++report.write_refused_bus_off;
      }
      report.restarted_frames += received.error.restarted ? 1U : 0U;
    } else {
      pollfd descriptor{port.poll_fd(), POLLIN, 0};
      if (timeout_ms == 0)
        break;
      ::poll(&descriptor, 1, 20);
    }
  } while (report.frames < count && std::chrono::steady_clock::now() < deadline);
  report.rx_lost = port.counters().rx_lost;
}

void write_all(CanPort& port, canid_t id, std::uint16_t count) {
  for (std::uint16_t i = 0; i < count; ++i) {
    while (port.write(numbered(id, i)) == WriteStatus::kBusy) {
    }
  }
}

class SimCanBusProcesses : public ::testing::Test {
 protected:
  void SetUp() override {
    directory_ = std::filesystem::temp_directory_path() /
                 ("swarm-can-mp-" + std::to_string(::getpid()) + "-" +
                  ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(directory_);
    settings_.directory = directory_.string();
  }
  void TearDown() override { std::filesystem::remove_all(directory_); }

  [[nodiscard]] std::unique_ptr<SimCanPort> open(const CanPortOptions& options = {},
                                                 std::string label = {}) const {
    SimCanPortSettings settings = settings_;
    settings.label = std::move(label);
    auto opened = SimCanPort::open("mp", options, settings);
    return std::move(opened.port);
  }
  // A child's body: a node that joins and waits (for a "go" that never
  // comes: it is killed).
  std::function<void(ChildReport&, int)> idle_node() const {
    return [this](ChildReport& report, int go_fd) {
      auto port = open();
      report.opened = port != nullptr;
      wait_for_go(go_fd);
    };
  }
  // A child's body: a node that joins, waits for "go", then reads `count`
  // frames or for `timeout_ms`.
  std::function<void(ChildReport&, int)> reading_node(std::uint64_t count, int timeout_ms) const {
    return [this, count, timeout_ms](ChildReport& report, int go_fd) {
      auto port = open();
      report.opened = port != nullptr;
      if (!port)
        return;
      wait_for_go(go_fd);
      read_into(*port, report, count, timeout_ms);
    };
  }
  // Waits until the bus has `count` live nodes.
  bool wait_for_nodes(const SimCanPort& port, std::size_t count) const {
    for (int i = 0; i < 2000; ++i) {
      if (port.bus_statistics().live_nodes == count)
        return true;
      ::usleep(1000);
    }
    return false;
  }

  std::filesystem::path directory_;
  SimCanPortSettings settings_;
};

TEST_F(SimCanBusProcesses, ThreeProcessesShareOneOrderAndLoopbackIsPerNode) {
  constexpr std::uint16_t kEach = 3000;
  auto observer = open();  // the parent only watches membership
  ASSERT_TRUE(observer);
  // A 1 Mbit/s bus paces the writers as a real one would (about 16,000
  // two-byte frames/s), so that no reader on this 2-core machine is lapped.
  SimBusModel model;
  model.bitrate = 1'000'000;
  ASSERT_TRUE(observer->set_bus_model(model));
  const auto writer = [&](canid_t id, bool loopback) {
    return [this, id, loopback](ChildReport& report, int go_fd) {
      CanPortOptions options;
      options.receive_own_frames = loopback;
      auto port = open(options);
      report.opened = port != nullptr;
      if (!port)
        return;
      wait_for_go(go_fd);
      // Like a node's loop: write, then read what arrived meanwhile.
      const std::uint64_t expected = loopback ? 2U * kEach : kEach;
      for (std::uint16_t i = 0; i < kEach; ++i) {
        while (port->write(numbered(id, i)) == WriteStatus::kBusy) {
          read_into(*port, report, expected, 0, id);
        }
        read_into(*port, report, expected, 0, id);
      }
      read_into(*port, report, expected, 10000, id);
    };
  };
  Child a(writer(0x101, true));
  Child b(writer(0x102, false));
  Child listener(reading_node(std::uint64_t{2} * kEach, 10000));
  ASSERT_TRUE(wait_for_nodes(*observer, 4));
  for (Child* child : {&a, &b, &listener})
    child->go();
  ChildReport ra;
  ChildReport rb;
  ChildReport rl;
  ASSERT_TRUE(a.report(ra));
  ASSERT_TRUE(b.report(rb));
  ASSERT_TRUE(listener.report(rl));
  ASSERT_TRUE(ra.opened && rb.opened && rl.opened);
  EXPECT_EQ(rl.frames, 2U * kEach);
  EXPECT_EQ(ra.frames, 2U * kEach) << "loopback: a hears both writers";
  EXPECT_EQ(ra.own_frames, kEach);
  EXPECT_EQ(rb.frames, kEach) << "no loopback: b hears only a";
  EXPECT_EQ(rb.own_frames, 0U);
  EXPECT_TRUE(ra.order_ok && rb.order_ok && rl.order_ok);
  EXPECT_EQ(ra.fingerprint, rl.fingerprint) << "a and the listener saw the same global order";
  EXPECT_EQ(ra.rx_lost + rb.rx_lost + rl.rx_lost, 0U);
  EXPECT_TRUE(wait_for_nodes(*observer, 1)) << "every child left the bus";
}

TEST_F(SimCanBusProcesses, KilledNodeLeavesAndLateJoinerHearsOnlyTheFuture) {
  auto plant = open();
  ASSERT_TRUE(plant);
  Child victim(idle_node());
  Child steady(reading_node(200, 10000));
  ASSERT_TRUE(wait_for_nodes(*plant, 3));
  steady.go();
  write_all(*plant, 0x100, 100);
  victim.kill_hard();
  EXPECT_TRUE(wait_for_nodes(*plant, 2)) << "the killed node's slot is free again";
  Child late(reading_node(100, 10000));
  ASSERT_TRUE(wait_for_nodes(*plant, 3));
  late.go();
  for (std::uint16_t i = 100; i < 200; ++i)
    ASSERT_EQ(plant->write(numbered(0x100, i)), WriteStatus::kSent);
  ChildReport rs;
  ChildReport rl;
  ASSERT_TRUE(steady.report(rs));
  ASSERT_TRUE(late.report(rl));
  EXPECT_EQ(rs.frames, 200U) << "the steady node missed nothing while another was killed";
  EXPECT_TRUE(rs.order_ok);
  EXPECT_EQ(rl.frames, 100U) << "the late joiner hears the frames after it joined";
  EXPECT_TRUE(rl.order_ok);
}

// A node that takes over the slot of a killed node (whose shared in_use
// flag the kill left set) is live to the others only once it reads the
// bus: a frame written as soon as it counts is one it hears. The plant
// watches the count without pausing, so it would catch the window between
// the new node's claim of the slot and its read cursor.
TEST_F(SimCanBusProcesses, ATakenOverSlotIsLiveOnlyOnceItsNodeReads) {
  auto plant = open();
  ASSERT_TRUE(plant);
  constexpr int kRounds = 40;
  int missed = 0;
  for (int round = 0; round < kRounds; ++round) {
    Child victim(idle_node());
    ASSERT_TRUE(wait_for_nodes(*plant, 2)) << "round " << round;
    victim.kill_hard();
    ASSERT_TRUE(wait_for_nodes(*plant, 1)) << "round " << round;
    Child late(reading_node(1, 5000));
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    while (plant->bus_statistics().live_nodes != 2 && std::chrono::steady_clock::now() < deadline) {
    }
    ASSERT_EQ(plant->bus_statistics().live_nodes, 2U) << "round " << round;
    ASSERT_EQ(plant->write(numbered(0x100, static_cast<std::uint16_t>(round))), WriteStatus::kSent);
    late.go();
    ChildReport report;
    ASSERT_TRUE(late.report(report)) << "round " << round;
    ASSERT_TRUE(report.opened);
    if (report.frames != 1U)
      ++missed;
  }
  EXPECT_EQ(missed, 0) << "rounds in which the new node missed the frame written once it counted";
}

TEST_F(SimCanBusProcesses, FaultInjectionIsCountedAcrossProcesses) {
  constexpr std::uint16_t kFrames = 4000;
  auto plant = open({}, "plant");
  ASSERT_TRUE(plant);
  SimBusModel model;
  model.drop_probability = 0.1;
  model.seed = 3;
  ASSERT_TRUE(plant->set_bus_model(model));
  Child robot([this](ChildReport& report, int go_fd) {
    auto port = open({}, "robot");
    report.opened = port != nullptr;
    if (!port)
      return;
    wait_for_go(go_fd);
    // Bus-off burst: told by error frames, its write refused meanwhile.
    read_into(*port, report, kFrames, 1500);
  });
  Child logger([this](ChildReport& report, int go_fd) {
    auto port = open({}, "logger");
    report.opened = port != nullptr;
    if (!port)
      return;
    wait_for_go(go_fd);
    read_into(*port, report, kFrames, 1500);
  });
  ASSERT_TRUE(wait_for_nodes(*plant, 3));
  robot.go();
  logger.go();
  write_all(*plant, 0x100, kFrames);
  ::usleep(200'000);  // let the readers drain before the burst (not needed for the checks)
  EXPECT_EQ(plant->inject_bus_off(100'000'000, "robot"), 1U);
  ChildReport rr;
  ChildReport rl;
  ASSERT_TRUE(robot.report(rr));
  ASSERT_TRUE(logger.report(rl));
  const SimBusStatistics statistics = plant->bus_statistics();
  EXPECT_EQ(statistics.frames_delivered + statistics.frames_dropped, kFrames);
  EXPECT_NEAR(static_cast<double>(statistics.frames_dropped) / kFrames, 0.1, 0.02);
  EXPECT_EQ(rl.frames, statistics.frames_delivered) << "every delivered frame reached the logger";
  // The robot hears everything delivered, except what passed while it was
  // bus-off (nothing, unless it was still reading when the burst began).
  EXPECT_EQ(rr.frames + rr.rx_lost, statistics.frames_delivered);
  if (rr.rx_lost == 0) {
    EXPECT_EQ(rr.fingerprint, rl.fingerprint);
  }
  EXPECT_EQ(rr.bus_off_frames, 1U) << "the robot was told it went bus-off";
  EXPECT_EQ(rr.restarted_frames, 1U) << "and that it restarted";
  EXPECT_EQ(rr.write_refused_bus_off, 1U) << "its write while bus-off was refused";
  EXPECT_EQ(rl.error_frames, 0U) << "the logger was not affected";
}

}  // namespace
}  // namespace swarm::drivers
