// SwarmNode in one process: rules, estimates and state between robots over
// Fast DDS (loopback-only profile), a late joiner gets the public rule set,
// partitions keep swarms apart, membership follows liveliness, a silent
// leader instance misses its deadline, hostile samples are rejected, and
// the control-loop side allocates nothing and never blocks.
#include "swarm/transport/swarm_node.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fstream>
#include <limits>
#include <optional>
#include <thread>
#include <vector>

#include "allocation_counter.hpp"
#include "navigation_rule.hpp"
#include "swarm/idl/swarm_messagesPubSubTypes.h"
#include "swarm/transport/topics.hpp"

namespace swarm::transport {
namespace {

namespace dds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;
using namespace std::chrono_literals;

// Each test its own domain (ctest runs DDS tests in parallel).
constexpr std::uint32_t kExchangeDomain = 51;
constexpr std::uint32_t kLateJoinerDomain = 52;
constexpr std::uint32_t kPartitionDomain = 53;
constexpr std::uint32_t kMembershipDomain = 54;
constexpr std::uint32_t kDeadlineDomain = 55;
constexpr std::uint32_t kHostileDomain = 56;
constexpr std::uint32_t kRealtimeDomain = 57;
constexpr std::uint32_t kWakeDomain = 59;
constexpr std::uint32_t kShutdownDomain = 60;
constexpr std::uint32_t kBufferDomain = 66;

template <typename Predicate>
bool wait_until(Predicate done, std::chrono::milliseconds limit = 10s) {
  const auto deadline = std::chrono::steady_clock::now() + limit;
  while (!done()) {
    if (std::chrono::steady_clock::now() > deadline)
      return false;
    std::this_thread::sleep_for(5ms);
  }
  return true;
}

SwarmNodeConfig config_for(std::uint16_t robot, std::uint32_t domain,
                           std::string partition = "test") {
  SwarmNodeConfig config;
  config.robot_id = robot;
  config.domain_id = domain;
  config.partition = std::move(partition);
  config.profiles_file = SWARM_PROFILES_FILE;
  config.rule_limits.condition_length = 22;
  config.rule_limits.actions = 7;
  return config;
}

std::unique_ptr<SwarmNode> make_node(const SwarmNodeConfig& config) {
  auto created = SwarmNode::create(config);
  EXPECT_TRUE(created) << created.error;
  return std::move(created.node);
}

using testing::navigation_rule;

std::vector<core::SharedRule> take_all_rules(SwarmNode& node, std::size_t count,
                                             std::chrono::milliseconds limit = 10s) {
  std::vector<core::SharedRule> rules;
  wait_until(
      [&] {
        core::SharedRule rule;
        while (node.take_rule(rule))
          rules.push_back(rule);
        return rules.size() >= count;
      },
      limit);
  return rules;
}

TEST(SwarmNode, ConfigErrorsNameTheField) {
  SwarmNodeConfig config = config_for(1, 0);
  config.profiles_file.clear();
  EXPECT_NE(validate(config).find("profiles_file"), std::string::npos);
  config = config_for(1, 300);
  EXPECT_NE(validate(config).find("domain_id"), std::string::npos);
  config = config_for(1, 0, "");
  EXPECT_NE(validate(config).find("partition"), std::string::npos);
  config = config_for(1, 0);
  config.discovery_server = "localhost";
  EXPECT_NE(validate(config).find("discovery_server"), std::string::npos);
  config = config_for(1, 0);
  config.rule_queue_depth = 0;
  EXPECT_EQ(validate(config), "rule_queue_depth: must be 1..65536");
  config = config_for(1, 0);
  config.participant_profile = "no.such.profile";
  const auto created = SwarmNode::create(config);
  EXPECT_FALSE(created);
  EXPECT_NE(created.error.find("no.such.profile"), std::string::npos) << created.error;
  config = config_for(1, 0);
  config.profiles_file = "/no/such/profiles.xml";
  EXPECT_NE(SwarmNode::create(config).error.find("/no/such/profiles.xml"), std::string::npos);
}

// Every participant profile sets its UDP receive buffers (README, "Rule
// sharing over DDS", session 18); Fast DDS's own default sets none.
TEST(ParticipantProfiles, EveryProfileAsksForUdpReceiveBuffersOf4MiB) {
  auto* factory = dds::DomainParticipantFactory::get_instance();
  ASSERT_EQ(factory->load_XML_profiles_file(SWARM_PROFILES_FILE), ReturnCode_t::RETCODE_OK);
  for (const char* name : {"swarm.participant", "swarm.participant.loopback",
                           "swarm.participant.loopback.udp", "swarm.participant.udp"}) {
    dds::DomainParticipantQos qos;
    ASSERT_EQ(factory->get_participant_qos_from_profile(name, qos), ReturnCode_t::RETCODE_OK)
        << name;
    EXPECT_EQ(requested_udp_receive_buffer(qos), 4194304U) << name;
    EXPECT_FALSE(qos.transport().use_builtin_transports) << name;
  }
  EXPECT_EQ(requested_udp_receive_buffer(dds::PARTICIPANT_QOS_DEFAULT), 0U);
  dds::DomainParticipantQos builtin = dds::PARTICIPANT_QOS_DEFAULT;
  builtin.transport().listen_socket_buffer_size = 1 << 20;
  EXPECT_EQ(requested_udp_receive_buffer(builtin), 1U << 20);
}

TEST(ParticipantProfiles, ABufferAboveTheKernelsCapIsNamedWithTheSysctlThatRaisesIt) {
  const std::string warning = receive_buffer_warning(4194304, 212992);
  EXPECT_NE(warning.find("4194304 bytes"), std::string::npos) << warning;
  EXPECT_NE(warning.find("caps them at 212992"), std::string::npos) << warning;
  EXPECT_NE(warning.find("sysctl -w net.core.rmem_max=4194304"), std::string::npos) << warning;
  EXPECT_EQ(receive_buffer_warning(4194304, 4194304), "");
  EXPECT_EQ(receive_buffer_warning(0, 212992), "");  // nothing asked for

  const std::string folder = ::testing::TempDir();
  const std::string file = folder + "/rmem_max_" + std::to_string(::getpid());
  std::ofstream(file) << "212992\n";
  EXPECT_EQ(kernel_receive_buffer_limit(file), std::optional<std::uint64_t>(212992));
  std::ofstream(file) << "not a number\n";
  EXPECT_EQ(kernel_receive_buffer_limit(file), std::nullopt);
  std::remove(file.c_str());
  EXPECT_EQ(kernel_receive_buffer_limit(file), std::nullopt);
}

// The node names this host's cap at start when its profile asks for more.
TEST(SwarmNode, SaysWhenTheKernelCapsItsReceiveBuffers) {
  const auto limit = kernel_receive_buffer_limit();
  ASSERT_TRUE(limit.has_value()) << "/proc/sys/net/core/rmem_max";
  auto node = make_node(config_for(1, kBufferDomain));
  ASSERT_NE(node, nullptr);
  EXPECT_EQ(node->receive_buffer_warning(), receive_buffer_warning(4194304, *limit));
}

TEST(SwarmNode, RulesEstimatesAndStatesReachTheOtherRobots) {
  auto one = make_node(config_for(1, kExchangeDomain));
  auto two = make_node(config_for(2, kExchangeDomain));
  ASSERT_TRUE(one && two);
  ASSERT_TRUE(wait_until([&] { return one->members().contains(2) && two->members().contains(1); }))
      << "the robots never saw each other's state";
  ASSERT_TRUE(one->publish_rule(navigation_rule(3, 42.0)));
  const auto got = take_all_rules(*two, 1);
  ASSERT_EQ(got.size(), 1U);
  core::SharedRule expected = navigation_rule(3, 42.0);
  expected.origin_robot = 1;  // set by the node
  expected.sequence_number = 0;
  EXPECT_EQ(got[0], expected);
  core::SharedRule echo;
  EXPECT_FALSE(one->take_rule(echo)) << "a robot does not take in its own rule";

  core::SwarmEstimate estimate;
  estimate.motion.position = {1.0, 2.0};
  estimate.motion.speed = 0.3;
  estimate.target = {5.0, 2.0};
  estimate.time_to_target = 13.3;
  estimate.leader_robot = 2;
  estimate.t_leader = 12.0;
  estimate.p_system = 0.5;
  ASSERT_TRUE(two->publish_estimate(estimate));
  core::SwarmEstimate heard;
  ASSERT_TRUE(wait_until([&] { return one->take_estimate(heard); }));
  EXPECT_EQ(heard.robot, 2);
  EXPECT_EQ(heard.time_to_target, 13.3);
  EXPECT_EQ(heard.motion.position, estimate.motion.position);
  EXPECT_EQ(heard.leader_robot, 2);
  EXPECT_EQ(one->counters().estimates_received, 1U);
  EXPECT_EQ(one->counters().rules_rejected_total(), 0U);
  EXPECT_EQ(two->counters().rules_rejected_total(), 0U);
}

TEST(SwarmNode, LateJoinerGetsThePublicRuleSet) {
  auto early = make_node(config_for(1, kLateJoinerDomain));
  ASSERT_TRUE(early);
  for (std::uint16_t k = 0; k < 5; ++k)
    ASSERT_TRUE(early->publish_rule(navigation_rule(k, 10.0 + k)));
  ASSERT_TRUE(wait_until([&] { return early->counters().rules_published == 5; }));
  auto late = make_node(config_for(2, kLateJoinerDomain));
  ASSERT_TRUE(late);
  const auto got = take_all_rules(*late, 5);
  ASSERT_EQ(got.size(), 5U) << "transient-local rules reach a robot that joins later";
  for (std::uint16_t k = 0; k < 5; ++k) {
    EXPECT_EQ(got[k].action, k);
    EXPECT_EQ(got[k].sequence_number, k);
  }
}

TEST(SwarmNode, PartitionsKeepSwarmsApart) {
  auto ours = make_node(config_for(1, kPartitionDomain, "alpha"));
  auto mate = make_node(config_for(2, kPartitionDomain, "alpha"));
  auto other = make_node(config_for(3, kPartitionDomain, "beta"));
  ASSERT_TRUE(ours && mate && other);
  ASSERT_TRUE(ours->publish_rule(navigation_rule(1, 5.0)));
  EXPECT_EQ(take_all_rules(*mate, 1).size(), 1U);
  EXPECT_TRUE(take_all_rules(*other, 1, 1500ms).empty()) << "another swarm's node heard our rule";
  EXPECT_FALSE(other->members().contains(1));
}

TEST(SwarmNode, MembershipFollowsRobotsJoiningAndLeaving) {
  auto one = make_node(config_for(1, kMembershipDomain));
  ASSERT_TRUE(one);
  {
    auto two = make_node(config_for(2, kMembershipDomain));
    auto three = make_node(config_for(3, kMembershipDomain));
    ASSERT_TRUE(wait_until([&] { return one->members().count == 2; }));
    const MembershipSnapshot members = one->members();
    EXPECT_EQ(members.robots[0], 2);
    EXPECT_EQ(members.robots[1], 3);
  }  // two and three leave
  const auto left = std::chrono::steady_clock::now();
  ASSERT_TRUE(wait_until([&] { return one->members().count == 0; }, 10s));
  EXPECT_LT(std::chrono::steady_clock::now() - left, 4s) << "left within the lease (3 s)";
  EXPECT_EQ(one->counters().members_joined, 2U);
  EXPECT_EQ(one->counters().members_left, 2U);
}

TEST(SwarmNode, SilentLeaderInstanceMissesItsDeadline) {
  auto listener = make_node(config_for(1, kDeadlineDomain));
  auto speaker = make_node(config_for(2, kDeadlineDomain));
  ASSERT_TRUE(listener && speaker);
  ASSERT_TRUE(wait_until([&] { return listener->members().contains(2); }));
  core::SwarmEstimate estimate;
  estimate.time_to_target = 5.0;
  ASSERT_TRUE(speaker->publish_estimate(estimate));
  core::SwarmEstimate heard;
  ASSERT_TRUE(wait_until([&] { return listener->take_estimate(heard); }));
  EXPECT_EQ(listener->counters().leader_deadlines_missed, 0U);
  // No estimate for longer than the 1 s deadline of the profile.
  EXPECT_TRUE(wait_until([&] { return listener->counters().leader_deadlines_missed >= 1; }, 5s));
}

// A participant that is not a SwarmNode writes hostile samples on the
// swarm's topics: none may reach the robot, each is counted by kind.
class HostileWriter {
 public:
  explicit HostileWriter(std::uint32_t domain) {
    auto* factory = dds::DomainParticipantFactory::get_instance();
    factory->load_XML_profiles_file(SWARM_PROFILES_FILE);
    dds::DomainParticipantQos qos;
    factory->get_participant_qos_from_profile("swarm.participant.loopback", qos);
    participant_ = factory->create_participant(domain, qos);
    if (participant_ == nullptr)
      return;
    dds::TypeSupport rules(new msg::SharedRulePubSubType());
    dds::TypeSupport leader(new msg::LeaderEstimatePubSubType());
    dds::TypeSupport state(new msg::RobotStatePubSubType());
    rules.register_type(participant_);
    leader.register_type(participant_);
    state.register_type(participant_);
    dds::PublisherQos publisher_qos;
    publisher_qos.partition().push_back("test");
    auto* publisher = participant_->create_publisher(publisher_qos);
    const auto writer = [&](std::string_view topic_name, const std::string& type) {
      auto* topic =
          participant_->create_topic(std::string(topic_name), type, dds::TOPIC_QOS_DEFAULT);
      dds::DataWriterQos writer_qos;
      publisher->get_datawriter_qos_from_profile(std::string(topic_name), writer_qos);
      writer_qos.history().depth = 64;
      writer_qos.resource_limits().max_samples = 64 * 64;
      writer_qos.resource_limits().max_samples_per_instance = 64;
      writer_qos.resource_limits().max_instances = 64;
      return publisher->create_datawriter(topic, writer_qos);
    };
    rules_ = writer(kRulesTopic, rules.get_type_name());
    leader_ = writer(kLeaderTopic, leader.get_type_name());
    state_ = writer(kStateTopic, state.get_type_name());
  }
  ~HostileWriter() {
    if (participant_ != nullptr) {
      participant_->delete_contained_entities();
      dds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
    }
  }
  HostileWriter(const HostileWriter&) = delete;
  HostileWriter& operator=(const HostileWriter&) = delete;

  bool matched() const {
    dds::PublicationMatchedStatus status;
    rules_->get_publication_matched_status(status);
    return status.current_count > 0;
  }
  dds::DataWriter* rules_ = nullptr;
  dds::DataWriter* leader_ = nullptr;
  dds::DataWriter* state_ = nullptr;

 private:
  dds::DomainParticipant* participant_ = nullptr;
};

msg::SharedRule good_sample(std::uint16_t origin) {
  msg::SharedRule sample;
  sample.origin_robot(origin);
  sample.condition_length(22);
  sample.condition_care({0b11, 0, 0, 0});
  sample.condition_value({0b01, 0, 0, 0});
  sample.action(2);
  sample.prediction(10.0);
  sample.prediction_error(1.0);
  sample.fitness(0.5);
  sample.numerosity(1);
  sample.experience(10);
  return sample;
}

TEST(SwarmNode, HostileSamplesAreRejectedByKindAndNeverReachTheRobot) {
  auto robot = make_node(config_for(1, kHostileDomain));
  ASSERT_TRUE(robot);
  HostileWriter rogue(kHostileDomain);
  ASSERT_NE(rogue.rules_, nullptr);
  ASSERT_TRUE(wait_until([&] { return rogue.matched(); }));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<std::pair<RuleRejection, msg::SharedRule>> hostile;
  auto add = [&](RuleRejection why, auto change) {
    msg::SharedRule sample = good_sample(9);
    change(sample);
    hostile.emplace_back(why, sample);
  };
  add(RuleRejection::kOwnRobotId, [](auto& s) { s.origin_robot(1); });
  add(RuleRejection::kConditionLength, [](auto& s) { s.condition_length(300); });
  add(RuleRejection::kConditionNotCanonical, [](auto& s) { s.condition_value({0b100, 0, 0, 0}); });
  add(RuleRejection::kActionOutOfRange, [](auto& s) { s.action(7); });
  add(RuleRejection::kNonFinite, [&](auto& s) { s.prediction(nan); });
  add(RuleRejection::kFitnessOutOfRange, [](auto& s) { s.fitness(1.5); });
  add(RuleRejection::kNumerosity, [](auto& s) { s.numerosity(-4); });
  add(RuleRejection::kNegativeExperience, [](auto& s) { s.experience(-1); });
  add(RuleRejection::kPolicyParameterCount, [](auto& s) { s.policy_parameter_count(200); });
  for (auto& [why, sample] : hostile) {
    sample.origin_robot(
        sample.origin_robot() == 1 ? 1 : static_cast<std::uint16_t>(20 + static_cast<int>(why)));
    ASSERT_TRUE(rogue.rules_->write(&sample));
  }
  msg::SharedRule fine = good_sample(9);
  ASSERT_TRUE(rogue.rules_->write(&fine));  // good rules prove the path works
  fine.sequence_number(5);                  // 1..4 never sent: counted as lost
  fine.action(3);
  ASSERT_TRUE(rogue.rules_->write(&fine));
  const auto got = take_all_rules(*robot, 2);
  ASSERT_TRUE(wait_until([&] {
    return robot->counters().rules_rejected_total() == hostile.size();
  })) << "rejected "
      << robot->counters().rules_rejected_total() << " of " << hostile.size();
  ASSERT_EQ(got.size(), 2U);
  EXPECT_EQ(got[0].origin_robot, 9);
  EXPECT_EQ(robot->counters().rules_lost_in_transit, 4U);
  const SwarmNodeCounters counters = robot->counters();
  for (const auto& [why, sample] : hostile)
    EXPECT_EQ(counters.rules_rejected[static_cast<std::size_t>(why)], 1U) << describe(why);
  core::SharedRule more;
  EXPECT_FALSE(robot->take_rule(more));

  // Hostile estimates and states.
  msg::LeaderEstimate estimate;
  estimate.robot(9);
  estimate.p_system(nan);
  ASSERT_TRUE(rogue.leader_->write(&estimate));
  estimate.robot(10);
  estimate.p_system(1.5);
  ASSERT_TRUE(rogue.leader_->write(&estimate));
  estimate.robot(1);  // claims to be us
  estimate.p_system(0.5);
  ASSERT_TRUE(rogue.leader_->write(&estimate));
  msg::RobotState state;
  state.robot(11);
  state.pose({0.0, nan, 0.0});
  ASSERT_TRUE(rogue.state_->write(&state));
  ASSERT_TRUE(wait_until([&] {
    const auto c = robot->counters();
    return c.estimates_rejected[static_cast<std::size_t>(SampleRejection::kNonFinite)] == 1 &&
           c.estimates_rejected[static_cast<std::size_t>(SampleRejection::kOutOfRange)] == 1 &&
           c.estimates_rejected[static_cast<std::size_t>(SampleRejection::kOwnRobotId)] == 1 &&
           c.states_rejected[static_cast<std::size_t>(SampleRejection::kNonFinite)] == 1;
  }));
  core::SwarmEstimate heard;
  EXPECT_FALSE(robot->take_estimate(heard));
  EXPECT_FALSE(robot->members().contains(11)) << "a robot with a NaN pose joined";
}

TEST(SwarmNode, ControlLoopSideAllocatesNothingAndFullQueuesDrop) {
  SwarmNodeConfig config = config_for(1, kRealtimeDomain);
  config.queue_depth = 64;
  auto robot = make_node(config);
  auto peer = make_node(config_for(2, kRealtimeDomain));
  ASSERT_TRUE(robot && peer);
  ASSERT_TRUE(wait_until([&] { return robot->members().contains(2); }));
  // At most 32: the public rule set keeps each robot's last 32 rules.
  for (std::uint16_t k = 0; k < 30; ++k)
    ASSERT_TRUE(peer->publish_rule(navigation_rule(k % 7, k)));
  ASSERT_TRUE(wait_until([&] { return robot->counters().rules_received >= 30; }));
  // 10,000 control steps on this thread: publish, take, look at the swarm.
  const long before = swarm::testing::heap_operations_on_this_thread();
  std::size_t taken = 0;
  std::size_t published = 0;
  core::SharedRule rule = navigation_rule(1, 1.0);
  core::SwarmEstimate estimate;
  RobotStateRecord state;
  std::size_t seen = 0;
  for (int step = 0; step < 10'000; ++step) {
    core::SharedRule in;
    while (robot->take_rule(in))
      ++taken;
    published += robot->publish_rule(rule) ? 1U : 0U;
    robot->publish_estimate(estimate);
    robot->publish_state(state);
    seen += robot->members().count;
    (void)robot->counters();
  }
  const long after = swarm::testing::heap_operations_on_this_thread();
  EXPECT_EQ(after - before, 0) << "heap operations on the control loop's thread";
  EXPECT_EQ(taken, 30U);
  EXPECT_EQ(robot->counters().rules_lost_in_transit, 0U);
  // The 30 waited together before the first take: the incoming peak.
  EXPECT_EQ(robot->counters().rules_incoming_peak, 30U);
  EXPECT_GT(seen, 0U);
  // 10,000 rules into a queue of 64 that the communication thread drains
  // when it is woken: most are dropped, and every drop is counted.
  ASSERT_TRUE(wait_until([&] {
    const auto c = robot->counters();
    return c.rules_published + c.rules_dropped_outgoing == 10'000;
  }));
  EXPECT_EQ(published, 10'000 - robot->counters().rules_dropped_outgoing);
  EXPECT_GT(robot->counters().rules_dropped_outgoing, 0U);
  // Full before the drops: the outgoing peak is about the depth, not more.
  EXPECT_GT(robot->counters().rules_outgoing_peak, 32U);
  EXPECT_LE(robot->counters().rules_outgoing_peak, 64U);
}

// The communication thread sleeps until there is something to do: with a
// housekeeping period of 1 s, an idle node passes a few times a second
// (liveliness, the other's state), not a thousand times; and a rule
// published is on the other robot well before the period would have
// passed (each of 5 within 0.4 s: by chance 1 % without the wake-up).
TEST(SwarmNode, TheCommunicationThreadSleepsUntilThereIsSomethingToDo) {
  SwarmNodeConfig config = config_for(1, kWakeDomain);
  config.poll_period = 1s;
  auto one = make_node(config);
  config.robot_id = 2;
  auto two = make_node(config);
  ASSERT_TRUE(one && two);
  ASSERT_TRUE(wait_until([&] { return one->members().contains(2) && two->members().contains(1); }));
  const std::uint64_t passes_before = one->counters().communication_passes;
  std::this_thread::sleep_for(2s);
  const std::uint64_t idle_passes = one->counters().communication_passes - passes_before;
  EXPECT_LT(idle_passes, 40U) << "passes of an idle node's communication thread in 2 s";
  for (std::uint16_t k = 0; k < 5; ++k) {
    const auto published = std::chrono::steady_clock::now();
    ASSERT_TRUE(one->publish_rule(navigation_rule(k, 10.0 + k)));
    const auto got = take_all_rules(*two, 1, 400ms);
    ASSERT_EQ(got.size(), 1U) << "rule " << k << " not received within 0.4 s";
    EXPECT_EQ(got[0].sequence_number, k);
    EXPECT_LT(std::chrono::steady_clock::now() - published, 400ms);
    std::this_thread::sleep_for(150ms);
  }
}

// A node destroyed right after a publish_* stops (its waker thread cannot
// miss the stop while it clears a publish's wake-up): 30 times in a row,
// each a fresh participant.
TEST(SwarmNode, ANodeStopsRightAfterAPublish) {
  for (int k = 0; k < 30; ++k) {
    auto node = make_node(config_for(1, kShutdownDomain));
    ASSERT_TRUE(node);
    ASSERT_TRUE(node->publish_rule(navigation_rule(1, 1.0)));
    RobotStateRecord state;
    ASSERT_TRUE(node->publish_state(state));
  }
}

}  // namespace
}  // namespace swarm::transport
