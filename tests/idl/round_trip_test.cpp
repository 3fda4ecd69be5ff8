// One sample of each swarm message type goes from one Fast DDS participant
// to another (loopback/shared memory only) and every field is compared.
#include <gtest/gtest.h>

#include <chrono>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <string>
#include <thread>

#include "swarm/idl/swarm_messages.h"
#include "swarm/idl/swarm_messagesPubSubTypes.h"
#include "swarm/transport/participant_qos.hpp"

namespace {

namespace dds = eprosima::fastdds::dds;
using namespace std::chrono_literals;

// Each test has its own domain, distinct from every other DDS test's
// (ctest runs tests in parallel).
constexpr dds::DomainId_t kSharedRuleDomain = 41;
constexpr dds::DomainId_t kLeaderDomain = 42;
constexpr dds::DomainId_t kStateDomain = 43;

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

// Two participants, one writer and one reader of type T on one topic, over
// shared memory or over UDPv4 on 127.0.0.1 only.
template <typename T, typename PubSubType>
class Pair {
 public:
  Pair(dds::DomainId_t domain, const std::string& topic_name, bool shared_memory) {
    auto* factory = dds::DomainParticipantFactory::get_instance();
    swarm::transport::ParticipantOptions options;
    options.shared_memory = shared_memory;
    options.name = "writer";
    writer_participant_ =
        factory->create_participant(domain, swarm::transport::make_participant_qos(options));
    options.name = "reader";
    reader_participant_ =
        factory->create_participant(domain, swarm::transport::make_participant_qos(options));
    if (writer_participant_ == nullptr || reader_participant_ == nullptr)
      return;
    dds::TypeSupport writer_type(new PubSubType());
    dds::TypeSupport reader_type(new PubSubType());
    writer_type.register_type(writer_participant_);
    reader_type.register_type(reader_participant_);
    auto* writer_topic = writer_participant_->create_topic(topic_name, writer_type.get_type_name(),
                                                           dds::TOPIC_QOS_DEFAULT);
    auto* reader_topic = reader_participant_->create_topic(topic_name, reader_type.get_type_name(),
                                                           dds::TOPIC_QOS_DEFAULT);
    dds::DataWriterQos writer_qos = dds::DATAWRITER_QOS_DEFAULT;
    writer_qos.reliability().kind = dds::RELIABLE_RELIABILITY_QOS;
    writer_qos.durability().kind = dds::TRANSIENT_LOCAL_DURABILITY_QOS;
    dds::DataReaderQos reader_qos = dds::DATAREADER_QOS_DEFAULT;
    reader_qos.reliability().kind = dds::RELIABLE_RELIABILITY_QOS;
    reader_qos.durability().kind = dds::TRANSIENT_LOCAL_DURABILITY_QOS;
    writer_ = writer_participant_->create_publisher(dds::PUBLISHER_QOS_DEFAULT)
                  ->create_datawriter(writer_topic, writer_qos);
    reader_ = reader_participant_->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT)
                  ->create_datareader(reader_topic, reader_qos);
  }
  ~Pair() {
    for (auto* participant : {writer_participant_, reader_participant_}) {
      if (participant == nullptr)
        continue;
      participant->delete_contained_entities();
      dds::DomainParticipantFactory::get_instance()->delete_participant(participant);
    }
  }
  Pair(const Pair&) = delete;
  Pair& operator=(const Pair&) = delete;

  bool ready() const { return writer_ != nullptr && reader_ != nullptr; }

  // Writes `sample` once matched and returns what the reader takes.
  bool send(T& sample, T& received) {
    const bool matched = wait_until([&] {
      dds::PublicationMatchedStatus status;
      writer_->get_publication_matched_status(status);
      return status.current_count > 0;
    });
    if (!matched)
      return false;
    if (!writer_->write(&sample))
      return false;
    dds::SampleInfo info;
    return wait_until([&] {
      return reader_->take_next_sample(&received, &info) == ReturnCode_t::RETCODE_OK &&
             info.valid_data;
    });
  }

 private:
  dds::DomainParticipant* writer_participant_ = nullptr;
  dds::DomainParticipant* reader_participant_ = nullptr;
  dds::DataWriter* writer_ = nullptr;
  dds::DataReader* reader_ = nullptr;
};

TEST(IdlRoundTrip, SharedRuleKeepsEveryField) {
  for (const bool shared_memory : {true, false}) {
    SCOPED_TRACE(shared_memory ? "shared memory" : "UDPv4 loopback");
    Pair<swarm::msg::SharedRule, swarm::msg::SharedRulePubSubType> pair(
        kSharedRuleDomain, "swarm/rules", shared_memory);
    ASSERT_TRUE(pair.ready());
    swarm::msg::SharedRule sent;
    sent.origin_robot(3);
    sent.sequence_number(0x1122334455667788ULL);
    sent.condition_length(200);
    sent.condition_value({1, 0x8000000000000000ULL, 0xabcdef, 0});
    sent.condition_care({3, 0xf000000000000000ULL, 0xffffff, 0xff});
    sent.action(5);
    sent.prediction(987.25);
    sent.prediction_error(12.5);
    sent.fitness(0.375);
    sent.numerosity(-4);
    sent.experience(123456);
    sent.policy_parameter_count(3);
    sent.policy_parameters({0.5, -1.25, 2.0, 0, 0, 0, 0, 1e-300});
    swarm::msg::SharedRule received;
    ASSERT_TRUE(pair.send(sent, received));
    EXPECT_EQ(received.origin_robot(), 3);
    EXPECT_EQ(received.sequence_number(), 0x1122334455667788ULL);
    EXPECT_EQ(received.condition_length(), 200);
    EXPECT_EQ(received.condition_value(), sent.condition_value());
    EXPECT_EQ(received.condition_care(), sent.condition_care());
    EXPECT_EQ(received.action(), 5);
    EXPECT_EQ(received.prediction(), 987.25);
    EXPECT_EQ(received.prediction_error(), 12.5);
    EXPECT_EQ(received.fitness(), 0.375);
    EXPECT_EQ(received.numerosity(), -4);
    EXPECT_EQ(received.experience(), 123456);
    EXPECT_EQ(received.policy_parameter_count(), 3);
    EXPECT_EQ(received.policy_parameters(), sent.policy_parameters());
    EXPECT_TRUE(received == sent);
  }
}

TEST(IdlRoundTrip, LeaderEstimateKeepsEveryField) {
  for (const bool shared_memory : {true, false}) {
    SCOPED_TRACE(shared_memory ? "shared memory" : "UDPv4 loopback");
    Pair<swarm::msg::LeaderEstimate, swarm::msg::LeaderEstimatePubSubType> pair(
        kLeaderDomain, "swarm/leader", shared_memory);
    ASSERT_TRUE(pair.ready());
    swarm::msg::LeaderEstimate sent;
    sent.robot(5);
    sent.leader_robot(2);
    sent.sequence_number(77);
    sent.stamp_s(12.75);
    sent.position({1.5, -2.25});
    sent.speed(0.3);
    sent.azimuth(-3.0);
    sent.target({9.0, 4.5});
    sent.time_to_target(51.5);
    sent.at_target(true);
    sent.t_leader(42.0);
    sent.p_system(0.75);
    sent.swarm_size(4);
    swarm::msg::LeaderEstimate received;
    ASSERT_TRUE(pair.send(sent, received));
    EXPECT_EQ(received.robot(), 5);
    EXPECT_EQ(received.leader_robot(), 2);
    EXPECT_EQ(received.sequence_number(), 77U);
    EXPECT_EQ(received.stamp_s(), 12.75);
    EXPECT_EQ(received.position(), sent.position());
    EXPECT_EQ(received.speed(), 0.3);
    EXPECT_EQ(received.azimuth(), -3.0);
    EXPECT_EQ(received.target(), sent.target());
    EXPECT_EQ(received.time_to_target(), 51.5);
    EXPECT_TRUE(received.at_target());
    EXPECT_EQ(received.t_leader(), 42.0);
    EXPECT_EQ(received.p_system(), 0.75);
    EXPECT_EQ(received.swarm_size(), 4);
  }
}

TEST(IdlRoundTrip, RobotStateKeepsEveryField) {
  for (const bool shared_memory : {true, false}) {
    SCOPED_TRACE(shared_memory ? "shared memory" : "UDPv4 loopback");
    Pair<swarm::msg::RobotState, swarm::msg::RobotStatePubSubType> pair(kStateDomain, "swarm/state",
                                                                        shared_memory);
    ASSERT_TRUE(pair.ready());
    swarm::msg::RobotState sent;
    sent.robot(9);
    sent.sequence_number(5);
    sent.stamp_s(1.0);
    sent.pose({1.0, 2.0, 0.5});
    sent.speed(0.25);
    sent.turn_rate(-0.5);
    sent.status(swarm::msg::SAFE_STOP);
    sent.episode(17);
    sent.learning_steps(1ULL << 40U);
    sent.macro_classifiers(812);
    sent.micro_classifiers(2000);
    sent.loop_steps(123);
    sent.loop_overruns(2);
    sent.loop_wakeup_p99_us(55.5);
    swarm::msg::RobotState received;
    ASSERT_TRUE(pair.send(sent, received));
    EXPECT_EQ(received.robot(), 9);
    EXPECT_EQ(received.sequence_number(), 5U);
    EXPECT_EQ(received.stamp_s(), 1.0);
    EXPECT_EQ(received.pose(), sent.pose());
    EXPECT_EQ(received.speed(), 0.25);
    EXPECT_EQ(received.turn_rate(), -0.5);
    EXPECT_EQ(received.status(), swarm::msg::SAFE_STOP);
    EXPECT_EQ(received.episode(), 17U);
    EXPECT_EQ(received.learning_steps(), 1ULL << 40U);
    EXPECT_EQ(received.macro_classifiers(), 812U);
    EXPECT_EQ(received.micro_classifiers(), 2000U);
    EXPECT_EQ(received.loop_steps(), 123U);
    EXPECT_EQ(received.loop_overruns(), 2U);
    EXPECT_EQ(received.loop_wakeup_p99_us(), 55.5);
  }
}

}  // namespace
