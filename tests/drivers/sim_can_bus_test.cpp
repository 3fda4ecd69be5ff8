// The simulated bus with several nodes in one process (each node is an
// independent mapping, as in separate processes); the multi-process test
// repeats the essentials across fork().
#include "swarm/drivers/sim_can_bus.hpp"

#include <gtest/gtest.h>
#include <poll.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>
#include <vector>

namespace swarm::drivers {
namespace {

can_frame data_frame(canid_t id, std::uint8_t dlc, std::uint8_t fill = 0) {
  can_frame frame{};
  frame.can_id = id;
  frame.can_dlc = dlc;
  for (std::uint8_t i = 0; i < dlc; ++i)
    frame.data[i] = static_cast<std::uint8_t>(fill + i);
  return frame;
}

bool readable(const CanPort& port, int timeout_ms = 0) {
  pollfd descriptor{port.poll_fd(), POLLIN, 0};
  return ::poll(&descriptor, 1, timeout_ms) == 1 && (descriptor.revents & POLLIN) != 0;
}

// Reads until `count` frames arrived or `timeout` passed, waiting on poll_fd.
std::vector<ReceivedFrame> read_frames(
    CanPort& port, std::size_t count,
    std::chrono::milliseconds timeout = std::chrono::milliseconds(2000)) {
  std::vector<ReceivedFrame> frames;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (frames.size() < count && std::chrono::steady_clock::now() < deadline) {
    ReceivedFrame received;
    const ReadStatus status = port.read(received);
    if (status == ReadStatus::kFrame || status == ReadStatus::kErrorFrame) {
      frames.push_back(received);
    } else if (status == ReadStatus::kEmpty) {
      readable(port, 10);
    } else {
      break;
    }
  }
  return frames;
}

class SimCanBusTest : public ::testing::Test {
 protected:
  void SetUp() override {
    directory_ = std::filesystem::temp_directory_path() /
                 ("swarm-can-test-" + std::to_string(::getpid()) + "-" +
                  ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(directory_);
  }
  void TearDown() override { std::filesystem::remove_all(directory_); }

  std::unique_ptr<SimCanPort> join(const CanPortOptions& options = {}, std::string label = {},
                                   std::string_view bus = "bus0") {
    SimCanPortSettings settings;
    settings.directory = directory_.string();
    settings.label = std::move(label);
    auto opened = SimCanPort::open(bus, options, settings);
    EXPECT_TRUE(opened) << opened.error;
    return std::move(opened.port);
  }

  std::filesystem::path directory_;
};

TEST_F(SimCanBusTest, EveryOtherNodeReceivesAFrameAndTheWriterOnlyWithLoopback) {
  CanPortOptions loopback;
  loopback.receive_own_frames = true;
  auto writer = join();
  auto reader = join();
  auto own = join(loopback);
  ASSERT_TRUE(writer && reader && own);
  EXPECT_NE(writer->node_index(), reader->node_index());
  ASSERT_EQ(writer->write(data_frame(0x123, 8, 0xa0)), WriteStatus::kSent);
  const auto got = read_frames(*reader, 1);
  ASSERT_EQ(got.size(), 1U);
  EXPECT_EQ(got[0].frame.can_id, 0x123U);
  EXPECT_EQ(got[0].frame.can_dlc, 8);
  EXPECT_EQ(got[0].frame.data[7], 0xa7);
  EXPECT_GT(got[0].timestamp_ns, 0);
  EXPECT_EQ(read_frames(*own, 1).size(), 1U);
  ReceivedFrame received;
  EXPECT_EQ(writer->read(received), ReadStatus::kEmpty)
      << "no loopback: the writer does not hear itself";
  ASSERT_EQ(own->write(data_frame(0x124, 0)), WriteStatus::kSent);
  EXPECT_EQ(read_frames(*own, 1).size(), 1U) << "loopback: it hears itself";
  EXPECT_EQ(read_frames(*writer, 1).size(), 1U);
  EXPECT_EQ(own->interface_name(), "bus0");
}

TEST_F(SimCanBusTest, AllNodesSeeOneGlobalOrder) {
  CanPortOptions loopback;
  loopback.receive_own_frames = true;
  auto a = join(loopback);
  auto b = join(loopback);
  auto c = join(loopback);
  constexpr int kFrames = 2000;
  std::thread other([&] {
    for (int i = 0; i < kFrames; ++i) {
      while (b->write(data_frame(0x200, 2, static_cast<std::uint8_t>(i))) != WriteStatus::kSent) {
      }
    }
  });
  for (int i = 0; i < kFrames; ++i) {
    while (a->write(data_frame(0x100, 2, static_cast<std::uint8_t>(i))) != WriteStatus::kSent) {
    }
  }
  other.join();
  std::vector<std::vector<ReceivedFrame>> seen;
  for (auto* port : {a.get(), b.get(), c.get()})
    seen.push_back(read_frames(*port, std::size_t{2} * kFrames));
  for (const auto& frames : seen) {
    ASSERT_EQ(frames.size(), 2U * kFrames);
    // Each writer's frames arrive in the order written.
    std::uint8_t next_a = 0;
    std::uint8_t next_b = 0;
    for (const auto& received : frames) {
      std::uint8_t& next = received.frame.can_id == 0x100 ? next_a : next_b;
      ASSERT_EQ(received.frame.data[0], next);
      ++next;
    }
  }
  for (std::size_t i = 0; i < seen[0].size(); ++i) {
    ASSERT_EQ(seen[0][i].frame.can_id, seen[1][i].frame.can_id) << "frame " << i;
    ASSERT_EQ(seen[0][i].frame.can_id, seen[2][i].frame.can_id) << "frame " << i;
    ASSERT_EQ(seen[0][i].timestamp_ns, seen[2][i].timestamp_ns);
  }
}

TEST_F(SimCanBusTest, NodesJoinAndLeaveWithoutDisturbingOthers) {
  auto a = join();
  auto b = join();
  ASSERT_EQ(a->write(data_frame(0x1, 1)), WriteStatus::kSent);
  auto late = join();
  ReceivedFrame received;
  EXPECT_EQ(late->read(received), ReadStatus::kEmpty) << "a late joiner starts at the present";
  b.reset();  // leaves
  ASSERT_EQ(a->write(data_frame(0x2, 1)), WriteStatus::kSent);
  auto got = read_frames(*late, 1);
  ASSERT_EQ(got.size(), 1U);
  EXPECT_EQ(got[0].frame.can_id, 0x2U);
  EXPECT_EQ(a->bus_statistics().live_nodes, 2U);
  // The first node leaving does not take the bus with it.
  a.reset();
  auto again = join();
  ASSERT_EQ(late->write(data_frame(0x3, 1)), WriteStatus::kSent);
  got = read_frames(*again, 1);
  ASSERT_EQ(got.size(), 1U);
  EXPECT_EQ(got[0].frame.can_id, 0x3U);
}

TEST_F(SimCanBusTest, BusHasAFixedNumberOfNodeSlotsThatFreeOnLeave) {
  std::vector<std::unique_ptr<SimCanPort>> nodes;
  for (std::size_t i = 0; i < kSimBusNodes; ++i)
    nodes.push_back(join());
  SimCanPortSettings settings;
  settings.directory = directory_.string();
  auto refused = SimCanPort::open("bus0", {}, settings);
  EXPECT_FALSE(refused);
  EXPECT_NE(refused.error.find("already has 16 nodes"), std::string::npos) << refused.error;
  nodes[3].reset();
  auto admitted = SimCanPort::open("bus0", {}, settings);
  ASSERT_TRUE(admitted) << admitted.error;
  EXPECT_EQ(admitted.port->node_index(), 3U);
}

TEST_F(SimCanBusTest, FiltersAreCanRawFilters) {
  const std::array<can_filter, 2> wanted{{{0x100, 0x7f0}, {0x080, CAN_SFF_MASK}}};
  CanPortOptions options;
  options.filters = wanted;
  auto writer = join();
  auto reader = join(options);
  for (const canid_t id : {0x080U, 0x081U, 0x105U, 0x110U, 0x10fU}) {
    ASSERT_EQ(writer->write(data_frame(id, 0)), WriteStatus::kSent);
  }
  const auto got = read_frames(*reader, 3);
  ASSERT_EQ(got.size(), 3U);
  EXPECT_EQ(got[0].frame.can_id, 0x080U);
  EXPECT_EQ(got[1].frame.can_id, 0x105U);
  EXPECT_EQ(got[2].frame.can_id, 0x10fU);
  ReceivedFrame received;
  EXPECT_EQ(reader->read(received), ReadStatus::kEmpty);
}

TEST_F(SimCanBusTest, PollDescriptorIsReadableExactlyWhenAFrameWaits) {
  auto writer = join();
  auto reader = join();
  ReceivedFrame received;
  EXPECT_EQ(reader->read(received), ReadStatus::kEmpty);
  EXPECT_FALSE(readable(*reader));
  ASSERT_EQ(writer->write(data_frame(0x10, 1)), WriteStatus::kSent);
  EXPECT_TRUE(readable(*reader, 1000));
  EXPECT_EQ(reader->read(received), ReadStatus::kFrame);
  EXPECT_EQ(reader->read(received), ReadStatus::kEmpty);
  EXPECT_FALSE(readable(*reader)) << "draining to empty clears the wake-up";
  // A second write wakes it again; a busy reader costs the writer nothing.
  ASSERT_EQ(writer->write(data_frame(0x11, 1)), WriteStatus::kSent);
  ASSERT_EQ(writer->write(data_frame(0x12, 1)), WriteStatus::kSent);
  EXPECT_TRUE(readable(*reader, 1000));
  EXPECT_EQ(read_frames(*reader, 2).size(), 2U);
  EXPECT_EQ(reader->read(received), ReadStatus::kEmpty);
  EXPECT_FALSE(readable(*reader));
}

TEST_F(SimCanBusTest, SlowReaderIsToldWhatItMissed) {
  auto writer = join();
  auto reader = join();
  const std::size_t written = kSimBusFrames + 1000;
  for (std::size_t i = 0; i < written; ++i) {
    ASSERT_EQ(writer->write(data_frame(0x100, 4, static_cast<std::uint8_t>(i))),
              WriteStatus::kSent);
  }
  const auto got = read_frames(*reader, written, std::chrono::milliseconds(200));
  EXPECT_EQ(got.size() + reader->counters().rx_lost, written);
  EXPECT_GE(reader->counters().rx_lost, 1000U);
  ASSERT_FALSE(got.empty());
  EXPECT_EQ(got.back().frame.data[0], static_cast<std::uint8_t>(written - 1));
  for (std::size_t i = 1; i < got.size(); ++i) {
    ASSERT_EQ(static_cast<std::uint8_t>(got[i].frame.data[0] - got[i - 1].frame.data[0]), 1);
  }
}

TEST_F(SimCanBusTest, InvalidFramesAreRefused) {
  auto writer = join();
  can_frame frame = data_frame(0x800, 1);
  EXPECT_EQ(writer->write(frame), WriteStatus::kInvalid);
  frame = data_frame(0x1, 8);
  frame.can_dlc = 12;
  EXPECT_EQ(writer->write(frame), WriteStatus::kInvalid);
  EXPECT_EQ(writer->counters().tx_invalid, 2U);
}

TEST_F(SimCanBusTest, DropAndCorruptionFaultsAreCounted) {
  auto writer = join();
  auto reader = join();
  SimBusModel model;
  model.drop_probability = 0.25;
  model.corrupt_probability = 0.5;
  model.seed = 42;
  ASSERT_TRUE(writer->set_bus_model(model));
  EXPECT_EQ(reader->bus_model(), model);
  constexpr int kFrames = 2000;
  const can_frame frame = data_frame(0x123, 8, 0x40);
  for (int i = 0; i < kFrames; ++i)
    ASSERT_EQ(writer->write(frame), WriteStatus::kSent);
  const auto got = read_frames(*reader, kFrames, std::chrono::milliseconds(500));
  const SimBusStatistics statistics = reader->bus_statistics();
  EXPECT_EQ(statistics.frames_delivered + statistics.frames_dropped,
            static_cast<std::uint64_t>(kFrames));
  EXPECT_EQ(got.size(), statistics.frames_delivered);
  EXPECT_NEAR(static_cast<double>(statistics.frames_dropped) / kFrames, 0.25, 0.04);
  std::size_t differ = 0;
  for (const auto& received : got) {
    int flipped = 0;
    for (int i = 0; i < 8; ++i)
      flipped += __builtin_popcount(received.frame.data[i] ^ frame.data[i]);
    ASSERT_LE(flipped, 1) << "a corrupted frame has exactly one flipped bit";
    differ += static_cast<std::size_t>(flipped);
  }
  EXPECT_EQ(differ, statistics.frames_corrupted);
  EXPECT_NEAR(static_cast<double>(statistics.frames_corrupted) / static_cast<double>(got.size()),
              0.5, 0.05);
  EXPECT_EQ(writer->counters().frames_sent, static_cast<std::uint64_t>(kFrames))
      << "a frame lost on the wire left its writer";
}

TEST_F(SimCanBusTest, FaultsRepeatWithTheSameSeed) {
  auto writer = join();
  auto reader = join();
  SimBusModel model;
  model.drop_probability = 0.5;
  model.seed = 7;
  std::vector<std::uint8_t> first;
  std::vector<std::uint8_t> second;
  for (auto* kept : {&first, &second}) {
    ASSERT_TRUE(writer->set_bus_model(model));
    for (int i = 0; i < 200; ++i) {
      ASSERT_EQ(writer->write(data_frame(0x1, 1, static_cast<std::uint8_t>(i))),
                WriteStatus::kSent);
    }
    for (const auto& received : read_frames(*reader, 200, std::chrono::milliseconds(200))) {
      kept->push_back(received.frame.data[0]);
    }
  }
  EXPECT_FALSE(first.empty());
  EXPECT_EQ(first, second);
}

TEST_F(SimCanBusTest, BitRateSpacesFramesAndFullTransmitQueueIsBusy) {
  auto writer = join();
  auto reader = join();
  SimBusModel model;
  model.bitrate = 125'000;  // an 8-byte frame takes 135 bits = 1.08 ms
  model.tx_queue_frames = 10;
  ASSERT_TRUE(writer->set_bus_model(model));
  const can_frame frame = data_frame(0x123, 8);
  EXPECT_EQ(frame_bits_on_wire(frame), 135U);
  const auto start = std::chrono::steady_clock::now();
  int sent = 0;
  int busy = 0;
  for (int i = 0; i < 20; ++i) {
    const WriteStatus status = writer->write(frame);
    sent += status == WriteStatus::kSent ? 1 : 0;
    busy += status == WriteStatus::kBusy ? 1 : 0;
  }
  // Ten fit the transmit queue; the rest are refused unless the writes
  // themselves took longer than a frame's wire time (a loaded machine).
  EXPECT_EQ(sent + busy, 20);
  EXPECT_GE(sent, 10);
  EXPECT_GE(busy, 1);
  EXPECT_EQ(writer->counters().tx_busy, static_cast<std::uint64_t>(busy));
  const auto got =
      read_frames(*reader, static_cast<std::size_t>(sent), std::chrono::milliseconds(5000));
  const auto elapsed = std::chrono::steady_clock::now() - start;
  ASSERT_EQ(got.size(), static_cast<std::size_t>(sent));
  // Never early: the last of them cannot arrive before its wire time ends.
  EXPECT_GE(elapsed, std::chrono::microseconds(sent * 1080));
  for (std::size_t i = 1; i < got.size(); ++i)
    EXPECT_GE(got[i].timestamp_ns, got[i - 1].timestamp_ns);
  const SimBusStatistics statistics = reader->bus_statistics();
  EXPECT_EQ(statistics.busy_ns, static_cast<std::uint64_t>(sent) * 1'080'000U);
  EXPECT_GT(
      statistics.load(statistics.model_since_ns + static_cast<std::int64_t>(statistics.busy_ns)),
      0.99);
}

TEST_F(SimCanBusTest, InjectedBusOffStopsOneNodeThenItRestarts) {
  auto plant = join({}, "plant");
  auto robot = join({}, "robot");
  auto bystander = join({}, "logger");
  // Long enough that no stall of a loaded machine ends it before the checks.
  EXPECT_EQ(plant->inject_bus_off(500'000'000, "robot"), 1U);
  auto got = read_frames(*robot, 1);
  ASSERT_EQ(got.size(), 1U);
  EXPECT_TRUE(got[0].error.bus_off);
  EXPECT_EQ(robot->bus_state(), BusState::kBusOff);
  EXPECT_EQ(robot->write(data_frame(0x200, 6)), WriteStatus::kBusOff);
  ASSERT_EQ(plant->write(data_frame(0x100, 4)), WriteStatus::kSent);
  EXPECT_EQ(read_frames(*bystander, 1).size(), 1U) << "others are not affected";
  // After the burst: a restarted error frame, and the bus works again.
  got = read_frames(*robot, 1, std::chrono::milliseconds(2000));
  ASSERT_EQ(got.size(), 1U);
  EXPECT_TRUE(got[0].error.restarted);
  EXPECT_EQ(robot->bus_state(), BusState::kErrorActive);
  EXPECT_EQ(robot->counters().rx_lost, 1U) << "it missed the frame sent while bus-off";
  EXPECT_EQ(robot->write(data_frame(0x200, 6)), WriteStatus::kSent);
  EXPECT_EQ(read_frames(*plant, 1).size(), 1U);
  EXPECT_EQ(plant->bus_statistics().frames_refused_bus_off, 1U);
  EXPECT_EQ(plant->inject_bus_off(1, "nobody"), 0U);
  // A label that is the caller's own hits the caller too; a huge duration
  // saturates instead of wrapping into "already over".
  EXPECT_EQ(robot->inject_bus_off(INT64_MAX, "robot"), 1U);
  got = read_frames(*robot, 1);
  ASSERT_EQ(got.size(), 1U);
  EXPECT_TRUE(got[0].error.bus_off);
  ReceivedFrame received;
  EXPECT_EQ(robot->read(received), ReadStatus::kEmpty) << "no restart for a very long time";
  EXPECT_EQ(robot->bus_state(), BusState::kBusOff);
}

TEST_F(SimCanBusTest, AFailedJoinLeavesTheOtherNodesAlone) {
  std::vector<std::unique_ptr<SimCanPort>> nodes;
  for (std::size_t i = 0; i < kSimBusNodes; ++i)
    nodes.push_back(join());
  ReceivedFrame received;
  ASSERT_EQ(nodes[0]->read(received), ReadStatus::kEmpty);  // node 0 sleeps
  SimCanPortSettings settings;
  settings.directory = directory_.string();
  EXPECT_FALSE(SimCanPort::open("bus0", {}, settings));  // the 17th
  ASSERT_EQ(nodes[1]->write(data_frame(0x10, 1)), WriteStatus::kSent);
  EXPECT_TRUE(readable(*nodes[0], 1000)) << "the refused join must not silence node 0";
  EXPECT_EQ(read_frames(*nodes[0], 1).size(), 1U);
  EXPECT_EQ(nodes[1]->bus_statistics().live_nodes, kSimBusNodes);
}

TEST_F(SimCanBusTest, AStrayWakeUpByteDoesNotKeepThePollDescriptorReadable) {
  auto node = join();
  ReceivedFrame received;
  ASSERT_EQ(node->read(received), ReadStatus::kEmpty);
  // A byte no writer accounted for (a writer that raced a join or a leave).
  const auto fifo = directory_ / ("bus0.node" + std::to_string(node->node_index()) + ".wake");
  { std::ofstream(fifo) << 'x'; }
  EXPECT_TRUE(readable(*node));
  EXPECT_EQ(node->read(received), ReadStatus::kEmpty);
  EXPECT_FALSE(readable(*node)) << "read() to empty drains it";
}

TEST(SimCanUri, ParsesNameLabelAndModel) {
  std::string name;
  SimCanPortSettings settings;
  EXPECT_EQ(SimCanPort::parse_uri(
                "robot-1.bus?node=plant&bitrate=500000&txqueue=20&drop=0.1&corrupt=0.01&seed=9",
                name, settings),
            "");
  EXPECT_EQ(name, "robot-1.bus");
  EXPECT_EQ(settings.label, "plant");
  EXPECT_TRUE(settings.apply_model);
  EXPECT_EQ(settings.model.bitrate, 500000U);
  EXPECT_EQ(settings.model.tx_queue_frames, 20U);
  EXPECT_DOUBLE_EQ(settings.model.drop_probability, 0.1);
  EXPECT_DOUBLE_EQ(settings.model.corrupt_probability, 0.01);
  EXPECT_EQ(settings.model.seed, 9U);
  SimCanPortSettings plain;
  EXPECT_EQ(SimCanPort::parse_uri("bus", name, plain), "");
  EXPECT_FALSE(plain.apply_model);
}

TEST(SimCanUri, ErrorsNameWhatIsWrong) {
  std::string name;
  const auto error = [&](std::string_view rest) {
    SimCanPortSettings settings;
    return SimCanPort::parse_uri(rest, name, settings);
  };
  EXPECT_NE(error("").find("bus name"), std::string::npos);
  EXPECT_NE(error("a/b").find("bus name 'a/b'"), std::string::npos);
  EXPECT_NE(error(".hidden").find("bus name"), std::string::npos);
  EXPECT_NE(error(std::string(49, 'x')).find("bus name"), std::string::npos);
  EXPECT_NE(error("bus?speed=1").find("unknown key 'speed'"), std::string::npos);
  EXPECT_NE(error("bus?bitrate=fast").find("bad value 'fast' for bitrate"), std::string::npos);
  EXPECT_NE(error("bus?bitrate=5").find("bitrate must be"), std::string::npos);
  EXPECT_NE(error("bus?drop=1.5").find("drop must be"), std::string::npos);
  EXPECT_NE(error("bus?txqueue=0").find("txqueue must be"), std::string::npos);
  EXPECT_NE(error("bus?node").find("not key=value"), std::string::npos);
  EXPECT_NE(error("bus?node=a b").find("node label"), std::string::npos);
  // A rejected URI leaves the caller's name and settings as they were.
  name = "kept";
  SimCanPortSettings kept;
  kept.label = "mine";
  EXPECT_FALSE(SimCanPort::parse_uri("other?node=x&bitrate=500000&drop=2", name, kept).empty());
  EXPECT_EQ(name, "kept");
  EXPECT_EQ(kept.label, "mine");
  EXPECT_FALSE(kept.apply_model);
  EXPECT_EQ(kept.model.bitrate, 0U);
  const auto opened = open_can_port("sim:bad name");
  EXPECT_FALSE(opened);
  EXPECT_NE(opened.error.find("CAN port URI 'sim:bad name'"), std::string::npos) << opened.error;
}

TEST_F(SimCanBusTest, ForeignBusFileIsReportedNotOverwritten) {
  std::filesystem::create_directories(directory_);
  const auto path = directory_ / "foreign.bus";
  { std::ofstream(path) << "not a bus"; }
  SimCanPortSettings settings;
  settings.directory = directory_.string();
  const auto opened = SimCanPort::open("foreign", {}, settings);
  EXPECT_FALSE(opened);
  EXPECT_NE(opened.error.find("has 9 bytes"), std::string::npos) << opened.error;
  EXPECT_EQ(std::filesystem::file_size(path), 9U);
}

TEST_F(SimCanBusTest, UriOpensTheSameBus) {
  ::setenv("SWARM_CAN_SIM_DIR", directory_.c_str(), 1);
  auto a = open_can_port("sim:viauri?node=a");
  auto b = open_can_port("sim:viauri?node=b&bitrate=1000000");
  ::unsetenv("SWARM_CAN_SIM_DIR");
  ASSERT_TRUE(a) << a.error;
  ASSERT_TRUE(b) << b.error;
  ASSERT_EQ(a.port->write(data_frame(0x55, 1)), WriteStatus::kSent);
  EXPECT_EQ(read_frames(*b.port, 1).size(), 1U);
  EXPECT_TRUE(std::filesystem::exists(directory_ / "viauri.bus"));
}

}  // namespace
}  // namespace swarm::drivers
