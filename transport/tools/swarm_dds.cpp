// swarm_dds: what a swarm says on DDS, from the command line.
//   swarm_dds echo TOPIC [--count N] [--timeout SECONDS] [--condition-length L] [--actions A]
//   swarm_dds members [--timeout SECONDS] [--watch]
// and on both, configured exactly as a robot is (SwarmNodeConfig):
//   [--domain N] [--partition NAME] [--profiles FILE] [--participant-profile NAME]
//   [--discovery-server ADDRESS:PORT]
// echo reads TOPIC (swarm/rules, swarm/leader or swarm/state) with a plain
// DataReader that has the topic's QoS from the profiles file, in the swarm's
// partition, and prints every sample as one JSON line, flushed: every field
// of the IDL type (arrays as arrays, the status enum by name, a NaN or an
// infinity as the string "NaN", "Infinity" or "-Infinity"; rules also as a
// "condition" string of 0, 1 and #), then "valid" and "rejection" (what the
// library's validators say of it, as a robot with id 0 and --condition-length
// and --actions would judge it) and "instance_state". A sample without data
// (its writers went away, or it was disposed) is a line with the topic's key
// (as an earlier sample of the instance had it, else its "instance_handle")
// and its "instance_state" only; it does not count towards --count. Fast DDS
// 2.9 makes such samples only for an explicit dispose or unregister, so when
// an instance loses its last writer (the robot exited, or its liveliness
// lapsed) echo prints that line itself, with "instance_state":
// "not_alive_no_writers" and "reason": "writer gone" or "liveliness lost".
// members runs a listen-only SwarmNode (it writes nothing, so it is no
// member) and prints {"members":[ids...],"count":n} after --timeout
// (default 4 s, enough for discovery); with --watch, one line per change,
// {"event":"joined"|"left","robot":id,"t":seconds since start}, until
// --timeout (default: until a signal); robots already in the swarm show as
// joined. A robot leaves when its swarm/state liveliness lapses or it has
// been silent for SwarmNodeConfig::member_timeout_s (3 s).
// Exit codes: 0 done (also on SIGINT or SIGTERM); 2 bad usage (an unknown
// topic or flag, a bad value, an unreadable or invalid profiles file, an
// unknown profile); 1 a failure while running, or echo --count ending at
// --timeout before N samples ("timeout: received K of N samples").
// Fast DDS's own log goes to stderr, so stdout holds the JSON lines only.

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fastdds/dds/core/condition/WaitSet.hpp>
#include <fastdds/dds/core/status/StatusMask.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/log/Log.hpp>
#include <fastdds/dds/log/StdoutErrConsumer.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <thread>
#include <utility>
#include <vector>

#include "swarm/core/ternary_format.hpp"
#include "swarm/idl/swarm_messagesPubSubTypes.h"
#include "swarm/transport/participant_qos.hpp"
#include "swarm/transport/rule_validation.hpp"
#include "swarm/transport/sample_conversion.hpp"
#include "swarm/transport/swarm_node.hpp"
#include "swarm/transport/topics.hpp"

namespace {

namespace dds = eprosima::fastdds::dds;
namespace msg = swarm::msg;
using Json = nlohmann::ordered_json;
using swarm::transport::RuleLimits;
using swarm::transport::SwarmNode;
using swarm::transport::SwarmNodeConfig;

constexpr int kExitSuccess = 0;
constexpr int kExitFailure = 1;
constexpr int kExitBadInput = 2;

// The tool's robot id: robots are 1..65535, so 0 is nobody's and no sample
// is judged as "claims the receiver's id".
constexpr std::uint16_t kToolRobotId = 0;
// How often the tool looks at the clock and the stop signal.
constexpr std::chrono::milliseconds kPollPeriod{50};

// Set by SIGINT/SIGTERM; a signal handler can touch nothing else.
volatile std::sig_atomic_t stop_signal = 0;

extern "C" void request_stop(int) {
  stop_signal = 1;
}

// No SA_RESTART: the waits below are short anyway.
void handle_stop_signals() {
  struct sigaction action {};
  action.sa_handler = request_stop;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

// Fast DDS logs to stdout by default; stdout is for the JSON lines.
void send_fast_dds_log_to_stderr() {
  auto log_to_stderr = std::make_unique<dds::StdoutErrConsumer>();
  log_to_stderr->stderr_threshold(dds::Log::Kind::Info);
  dds::Log::ClearConsumers();
  dds::Log::RegisterConsumer(std::move(log_to_stderr));
}

// The flags that say which swarm to look at, as in SwarmNodeConfig.
struct NetworkOptions {
  std::uint32_t domain = 0;
  std::string partition = "swarm";
  std::string profiles = SWARM_DEFAULT_PROFILES_FILE;
  std::string participant_profile = "swarm.participant.loopback";
  std::string discovery_server;
};

struct EchoOptions {
  std::string topic;
  std::optional<std::uint64_t> count;
  std::optional<double> timeout_s;
  std::uint16_t condition_length = 22;
  std::uint16_t actions = 7;
};

struct MembersOptions {
  std::optional<double> timeout_s;
  bool watch = false;
};

SwarmNodeConfig node_config(const NetworkOptions& network) {
  SwarmNodeConfig config;
  config.robot_id = kToolRobotId;
  config.domain_id = network.domain;
  config.partition = network.partition;
  config.profiles_file = network.profiles;
  config.participant_profile = network.participant_profile;
  config.discovery_server = network.discovery_server;
  config.listen_only = true;
  return config;
}

// Loads the profiles file and looks up the participant profile: empty if
// both are usable, else what is wrong (naming the flag).
std::string load_profiles(const NetworkOptions& network, dds::DomainParticipantQos& qos) {
  if (std::string problem = swarm::transport::validate(node_config(network)); !problem.empty())
    return problem;
  if (!std::ifstream(network.profiles)) {
    return "--profiles: cannot read '" + network.profiles + "': " + std::strerror(errno);
  }
  auto* factory = dds::DomainParticipantFactory::get_instance();
  if (factory->load_XML_profiles_file(network.profiles) != ReturnCode_t::RETCODE_OK)
    return "--profiles: '" + network.profiles + "' is not a valid Fast DDS profiles file";
  if (factory->get_participant_qos_from_profile(network.participant_profile, qos) !=
      ReturnCode_t::RETCODE_OK) {
    return "--participant-profile: '" + network.participant_profile +
           "' is not a participant profile of " + network.profiles;
  }
  return {};
}

// ---- JSON for the samples -------------------------------------------------

// JSON has no NaN or infinity: those become strings, finite numbers stay numbers.
Json number(double x) {
  if (std::isnan(x))
    return "NaN";
  if (std::isinf(x))
    return x > 0 ? "Infinity" : "-Infinity";
  return x;
}

template <std::size_t N>
Json numbers(const std::array<double, N>& xs) {
  Json out = Json::array();
  for (const double x : xs)
    out.push_back(number(x));
  return out;
}

template <std::size_t N>
Json words(const std::array<std::uint64_t, N>& ws) {
  Json out = Json::array();
  for (const std::uint64_t w : ws)
    out.push_back(w);
  return out;
}

std::string status_name(msg::RobotStatus status) {
  switch (status) {
    case msg::IDLE:
      return "IDLE";
    case msg::DRIVING:
      return "DRIVING";
    case msg::AT_GOAL:
      return "AT_GOAL";
    case msg::SAFE_STOP:
      return "SAFE_STOP";
    case msg::FAULT:
      return "FAULT";
  }
  return "unknown(" + std::to_string(static_cast<std::uint32_t>(status)) + ")";
}

std::string instance_state_name(dds::InstanceStateKind state) {
  switch (state) {
    case dds::ALIVE_INSTANCE_STATE:
      return "alive";
    case dds::NOT_ALIVE_DISPOSED_INSTANCE_STATE:
      return "not_alive_disposed";
    case dds::NOT_ALIVE_NO_WRITERS_INSTANCE_STATE:
      return "not_alive_no_writers";
    default:
      return "unknown(" + std::to_string(static_cast<unsigned>(state)) + ")";
  }
}

Json to_json(const msg::SharedRule& s, const RuleLimits& limits) {
  const std::size_t length =
      std::min<std::size_t>(s.condition_length(), std::size_t{64} * msg::kMaxConditionWords);
  const auto verdict = swarm::transport::validate_rule(s, limits);
  return Json{
      {"origin_robot", s.origin_robot()},
      {"sequence_number", s.sequence_number()},
      {"condition_length", s.condition_length()},
      {"condition_value", words(s.condition_value())},
      {"condition_care", words(s.condition_care())},
      {"condition", swarm::core::format_ternary(s.condition_value(), s.condition_care(), length)},
      {"action", s.action()},
      {"prediction", number(s.prediction())},
      {"prediction_error", number(s.prediction_error())},
      {"fitness", number(s.fitness())},
      {"numerosity", s.numerosity()},
      {"experience", s.experience()},
      {"policy_parameter_count", s.policy_parameter_count()},
      {"policy_parameters", numbers(s.policy_parameters())},
      {"valid", verdict == swarm::transport::RuleRejection::kAccepted},
      {"rejection", swarm::transport::describe(verdict)}};
}

Json to_json(const msg::LeaderEstimate& s, const RuleLimits& limits) {
  const auto verdict = swarm::transport::validate_estimate(s, limits.own_robot);
  return Json{{"robot", s.robot()},
              {"sequence_number", s.sequence_number()},
              {"stamp_s", number(s.stamp_s())},
              {"position", numbers(s.position())},
              {"speed", number(s.speed())},
              {"azimuth", number(s.azimuth())},
              {"target", numbers(s.target())},
              {"time_to_target", number(s.time_to_target())},
              {"at_target", s.at_target()},
              {"leader_robot", s.leader_robot()},
              {"t_leader", number(s.t_leader())},
              {"p_system", number(s.p_system())},
              {"swarm_size", s.swarm_size()},
              {"valid", verdict == swarm::transport::SampleRejection::kAccepted},
              {"rejection", swarm::transport::describe(verdict)}};
}

Json to_json(const msg::RobotState& s, const RuleLimits& limits) {
  const auto verdict = swarm::transport::validate_state(s, limits.own_robot);
  return Json{{"robot", s.robot()},
              {"sequence_number", s.sequence_number()},
              {"stamp_s", number(s.stamp_s())},
              {"pose", numbers(s.pose())},
              {"speed", number(s.speed())},
              {"turn_rate", number(s.turn_rate())},
              {"status", status_name(s.status())},
              {"episode", s.episode()},
              {"learning_steps", s.learning_steps()},
              {"macro_classifiers", s.macro_classifiers()},
              {"micro_classifiers", s.micro_classifiers()},
              {"loop_steps", s.loop_steps()},
              {"loop_overruns", s.loop_overruns()},
              {"loop_wakeup_p99_us", number(s.loop_wakeup_p99_us())},
              {"valid", verdict == swarm::transport::SampleRejection::kAccepted},
              {"rejection", swarm::transport::describe(verdict)}};
}

// The key of a sample without data.
Json key_json(const msg::SharedRule& key) {
  return Json{{"origin_robot", key.origin_robot()}};
}
Json key_json(const msg::LeaderEstimate& key) {
  return Json{{"robot", key.robot()}};
}
Json key_json(const msg::RobotState& key) {
  return Json{{"robot", key.robot()}};
}

// One line on stdout, flushed. False if stdout failed.
bool print_line(const Json& line) {
  const std::string text = line.dump(-1, ' ', false, Json::error_handler_t::replace) + '\n';
  return std::fputs(text.c_str(), stdout) >= 0 && std::fflush(stdout) == 0;
}

// ---- The clock --------------------------------------------------------------

class TimeLimit {
 public:
  explicit TimeLimit(std::optional<double> seconds) {
    if (seconds)
      end_ = start_ +
             std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(*seconds));
  }
  [[nodiscard]] bool passed() const { return end_ && Clock::now() >= *end_; }
  // The next wait: the poll period, or less when the limit is nearer.
  [[nodiscard]] std::chrono::nanoseconds next_wait() const {
    std::chrono::nanoseconds wait = kPollPeriod;
    if (end_)
      wait = std::clamp<std::chrono::nanoseconds>(*end_ - Clock::now(), {}, wait);
    return wait;
  }
  [[nodiscard]] double elapsed_s() const {
    return std::chrono::duration<double>(Clock::now() - start_).count();
  }

 private:
  using Clock = std::chrono::steady_clock;
  Clock::time_point start_ = Clock::now();
  std::optional<Clock::time_point> end_;
};

// ---- echo ---------------------------------------------------------------------

// Writers that went away, one entry per event as the reader's listener
// hears of them (on a Fast DDS thread). Fast DDS 2.9 makes no sample without
// data when an instance loses its last writer (only for an explicit dispose
// or unregister), so echo reports that from these events itself.
class WriterLossListener : public dds::DataReaderListener {
 public:
  struct Loss {
    dds::InstanceHandle_t writer;
    const char* reason;
  };
  void on_subscription_matched(dds::DataReader* /*reader*/,
                               const dds::SubscriptionMatchedStatus& status) override {
    if (status.current_count_change < 0)
      add({status.last_publication_handle, "writer gone"});
  }
  void on_liveliness_changed(dds::DataReader* /*reader*/,
                             const dds::LivelinessChangedStatus& status) override {
    if (status.not_alive_count_change > 0)
      add({status.last_publication_handle, "liveliness lost"});
  }
  std::vector<Loss> take() {
    const std::lock_guard<std::mutex> lock(mutex_);
    return std::exchange(losses_, {});
  }

 private:
  void add(const Loss& loss) {
    const std::lock_guard<std::mutex> lock(mutex_);
    losses_.push_back(loss);
  }
  std::mutex mutex_;
  std::vector<Loss> losses_;
};

// The participant and everything in it; deleted with it.
class EchoParticipant {
 public:
  EchoParticipant() = default;
  ~EchoParticipant() {
    if (participant != nullptr) {
      participant->delete_contained_entities();
      dds::DomainParticipantFactory::get_instance()->delete_participant(participant);
    }
  }
  EchoParticipant(const EchoParticipant&) = delete;
  EchoParticipant& operator=(const EchoParticipant&) = delete;

  dds::DomainParticipant* participant = nullptr;
  dds::DataReader* reader = nullptr;
};

struct Outcome {
  int exit_code = kExitSuccess;
  std::string error;
};

// Creates the participant (profile, then discovery server as SwarmNode
// applies it), the topic and its reader in the partition.
template <typename PubSubType>
Outcome create_reader(const NetworkOptions& network, const std::string& topic_name,
                      dds::DataReaderListener& listener, EchoParticipant& out) {
  dds::DomainParticipantQos qos;
  if (std::string problem = load_profiles(network, qos); !problem.empty())
    return {kExitBadInput, problem};
  qos.name("swarm_dds echo");
  if (!network.discovery_server.empty())
    swarm::transport::use_discovery_server(qos, network.discovery_server);  // checked by the flag
  auto* factory = dds::DomainParticipantFactory::get_instance();
  out.participant = factory->create_participant(network.domain, qos);
  if (out.participant == nullptr)
    return {kExitFailure,
            "cannot create the DDS participant (domain " + std::to_string(network.domain) + ")"};
  dds::TypeSupport type(new PubSubType());
  if (type.register_type(out.participant) != ReturnCode_t::RETCODE_OK)
    return {kExitFailure, "cannot register the type of " + topic_name};
  auto* topic =
      out.participant->create_topic(topic_name, type.get_type_name(), dds::TOPIC_QOS_DEFAULT);
  dds::SubscriberQos subscriber_qos = dds::SUBSCRIBER_QOS_DEFAULT;
  subscriber_qos.partition().push_back(network.partition.c_str());
  auto* subscriber = out.participant->create_subscriber(subscriber_qos);
  if (topic == nullptr || subscriber == nullptr)
    return {kExitFailure, "cannot create the topic " + topic_name + " and its subscriber"};
  dds::DataReaderQos reader_qos;
  if (subscriber->get_datareader_qos_from_profile(topic_name, reader_qos) !=
      ReturnCode_t::RETCODE_OK) {
    return {kExitBadInput,
            "--profiles: " + network.profiles + " has no data_reader profile '" + topic_name + "'"};
  }
  out.reader = subscriber->create_datareader(topic, reader_qos, &listener,
                                             dds::StatusMask::subscription_matched()
                                                 << dds::StatusMask::liveliness_changed());
  if (out.reader == nullptr)
    return {kExitFailure, "cannot create the reader of " + topic_name};
  return {};
}

// The instances echo has seen and their writers that are still there.
class InstanceWriters {
 public:
  void heard(const dds::InstanceHandle_t& instance, const dds::InstanceHandle_t& writer,
             const Json& key) {
    Instance& entry = instances_[instance];
    if (entry.key.is_null())
      entry.key = key;
    entry.writers.insert(writer);
  }
  // The key of an instance seen before, or its handle.
  [[nodiscard]] Json key(const dds::InstanceHandle_t& instance) const {
    if (const auto it = instances_.find(instance); it != instances_.end())
      return it->second.key;
    static constexpr char kHex[] = "0123456789abcdef";
    std::string hex;
    for (std::size_t i = 0; i < 16; ++i) {  // a 16-octet handle (RTPS key hash)
      const unsigned octet = instance.value[i];
      hex += kHex[octet >> 4U];
      hex += kHex[octet & 0xfU];
    }
    return Json{{"instance_handle", hex}};
  }
  // The instance was disposed or unregistered: it has no writers until
  // one writes it again.
  void ended(const dds::InstanceHandle_t& instance) {
    if (const auto it = instances_.find(instance); it != instances_.end())
      it->second.writers.clear();
  }
  // The keys of the instances that had `writer` as their last writer.
  std::vector<Json> lose(const dds::InstanceHandle_t& writer) {
    std::vector<Json> orphaned;
    for (auto& [handle, entry] : instances_) {
      if (entry.writers.erase(writer) > 0 && entry.writers.empty())
        orphaned.push_back(entry.key);
    }
    return orphaned;
  }

 private:
  struct Instance {
    Json key;
    std::set<dds::InstanceHandle_t> writers;
  };
  std::map<dds::InstanceHandle_t, Instance> instances_;
};

template <typename Sample, typename PubSubType>
Outcome echo_topic(const NetworkOptions& network, const EchoOptions& options,
                   const TimeLimit& limit) {
  WriterLossListener losses;  // outlives the reader
  EchoParticipant dds_side;
  if (Outcome created = create_reader<PubSubType>(network, options.topic, losses, dds_side);
      created.exit_code != kExitSuccess) {
    return created;
  }
  RuleLimits limits;
  limits.condition_length = options.condition_length;
  limits.actions = options.actions;
  limits.own_robot = kToolRobotId;

  dds::DataReader& reader = *dds_side.reader;
  dds::WaitSet wait_set;
  reader.get_statuscondition().set_enabled_statuses(dds::StatusMask::data_available());
  wait_set.attach_condition(reader.get_statuscondition());
  InstanceWriters instances;
  std::uint64_t received = 0;
  Sample sample;
  dds::SampleInfo info;
  dds::ConditionSeq active;
  Outcome outcome;
  const auto print = [&](const Json& line) {
    if (!print_line(line))
      outcome = {kExitFailure, std::string("stdout: ") + std::strerror(errno)};
    return outcome.exit_code == kExitSuccess;
  };
  const auto done = [&] {
    return outcome.exit_code != kExitSuccess || (options.count && received >= *options.count);
  };
  while (stop_signal == 0 && !done()) {
    while (!done() && reader.take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
      Json line;
      if (info.valid_data) {
        line = to_json(sample, limits);
        instances.heard(info.instance_handle, info.publication_handle, key_json(sample));
        ++received;
      } else {
        // DataReader::get_key_value is not implemented in Fast DDS 2.9.
        line = instances.key(info.instance_handle);
        if (info.instance_state != dds::ALIVE_INSTANCE_STATE)
          instances.ended(info.instance_handle);
      }
      line["instance_state"] = instance_state_name(info.instance_state);
      print(line);
    }
    for (const WriterLossListener::Loss& loss : losses.take()) {
      for (Json line : instances.lose(loss.writer)) {
        line["instance_state"] = instance_state_name(dds::NOT_ALIVE_NO_WRITERS_INSTANCE_STATE);
        line["reason"] = loss.reason;
        if (!done())
          print(line);
      }
    }
    if (done())
      break;
    if (limit.passed()) {
      if (options.count) {
        outcome = {kExitFailure, "timeout: received " + std::to_string(received) + " of " +
                                     std::to_string(*options.count) + " samples"};
      }
      break;
    }
    const auto wait = limit.next_wait();  // under a second
    wait_set.wait(active,
                  eprosima::fastrtps::Duration_t(0, static_cast<std::uint32_t>(wait.count())));
  }
  wait_set.detach_condition(reader.get_statuscondition());
  return outcome;
}

Outcome echo(const NetworkOptions& network, const EchoOptions& options) {
  const TimeLimit limit(options.timeout_s);
  if (options.topic == swarm::transport::kRulesTopic)
    return echo_topic<msg::SharedRule, msg::SharedRulePubSubType>(network, options, limit);
  if (options.topic == swarm::transport::kLeaderTopic)
    return echo_topic<msg::LeaderEstimate, msg::LeaderEstimatePubSubType>(network, options, limit);
  return echo_topic<msg::RobotState, msg::RobotStatePubSubType>(network, options, limit);
}

// ---- members ----------------------------------------------------------------

Json robot_list(const swarm::transport::MembershipSnapshot& members) {
  Json out = Json::array();
  for (std::size_t i = 0; i < members.count; ++i)
    out.push_back(members.robots[i]);
  return out;
}

Outcome members(const NetworkOptions& network, const MembersOptions& options) {
  const TimeLimit limit(options.timeout_s ? options.timeout_s
                        : options.watch   ? std::nullopt
                                          : std::optional<double>(4.0));
  dds::DomainParticipantQos unused;
  if (std::string problem = load_profiles(network, unused); !problem.empty())
    return {kExitBadInput, problem};
  SwarmNodeConfig config = node_config(network);
  config.queue_depth = 16;  // rules and estimates are taken and dropped
  auto created = SwarmNode::create(config);
  if (!created)
    return {kExitFailure, created.error};
  SwarmNode& node = *created.node;
  swarm::transport::MembershipSnapshot known;
  while (stop_signal == 0 && !limit.passed()) {
    std::this_thread::sleep_for(limit.next_wait());
    swarm::core::SharedRule rule;
    while (node.take_rule(rule)) {
    }
    swarm::core::SwarmEstimate estimate;
    while (node.take_estimate(estimate)) {
    }
    if (!options.watch)
      continue;
    const swarm::transport::MembershipSnapshot now = node.members();
    const double t = std::round(limit.elapsed_s() * 1000.0) / 1000.0;
    bool printed = true;
    for (std::size_t i = 0; i < now.count; ++i) {
      if (!known.contains(now.robots[i]))
        printed = printed && print_line({{"event", "joined"}, {"robot", now.robots[i]}, {"t", t}});
    }
    for (std::size_t i = 0; i < known.count; ++i) {
      if (!now.contains(known.robots[i]))
        printed = printed && print_line({{"event", "left"}, {"robot", known.robots[i]}, {"t", t}});
    }
    if (!printed)
      return {kExitFailure, std::string("stdout: ") + std::strerror(errno)};
    known = now;
  }
  if (options.watch)
    return {};
  const swarm::transport::MembershipSnapshot now = node.members();
  if (!print_line({{"members", robot_list(now)}, {"count", now.count}}))
    return {kExitFailure, std::string("stdout: ") + std::strerror(errno)};
  return {};
}

// ---- Command line -------------------------------------------------------------

void add_network_options(CLI::App* command, NetworkOptions& o) {
  command->add_option("--domain", o.domain, "DDS domain id")
      ->check(CLI::Range(std::uint32_t{0}, std::uint32_t{232}))
      ->capture_default_str();
  command->add_option("--partition", o.partition, "the swarm's name (DDS partition)")
      ->check([](const std::string& name) {
        return name.empty() || name.size() > 64 ? std::string("must have 1 to 64 characters")
                                                : std::string();
      })
      ->capture_default_str();
  command->add_option("--profiles", o.profiles, "Fast DDS XML profiles file")
      ->capture_default_str();
  command
      ->add_option("--participant-profile", o.participant_profile,
                   "participant profile of the profiles file")
      ->capture_default_str();
  command
      ->add_option("--discovery-server", o.discovery_server,
                   "be a client of this Fast DDS discovery server (id 0), IPv4 ADDRESS:PORT")
      ->check([](const std::string& text) {
        return swarm::transport::is_discovery_server_address(text)
                   ? std::string()
                   : std::string("expected IPv4 ADDRESS:PORT");
      });
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"swarm_dds: what a swarm says on DDS (rules, leader estimates, states, members)"};
  app.require_subcommand(1);
  app.footer(
      "Output: one JSON line per sample or event on stdout, flushed.\n"
      "Exit codes: 0 done (also on SIGINT/SIGTERM); 2 bad usage; 1 failure while running,\n"
      "or echo --count reached --timeout first.\n"
      "The default participant profile keeps DDS on loopback; robots on a network use\n"
      "--participant-profile swarm.participant.");

  NetworkOptions network;
  EchoOptions echo_options;
  auto* echo_cmd = app.add_subcommand("echo", "print every sample of a topic as a JSON line");
  echo_cmd->add_option("TOPIC", echo_options.topic, "swarm/rules, swarm/leader or swarm/state")
      ->required()
      ->check(CLI::IsMember({std::string(swarm::transport::kRulesTopic),
                             std::string(swarm::transport::kLeaderTopic),
                             std::string(swarm::transport::kStateTopic)}));
  echo_cmd->add_option("--count", echo_options.count, "exit 0 after N samples with data")
      ->check(CLI::Range(std::uint64_t{1}, std::uint64_t{1'000'000'000'000}));
  echo_cmd
      ->add_option("--timeout", echo_options.timeout_s,
                   "total time limit in seconds (default: none)")
      ->check(CLI::Range(0.001, 1.0e7));
  echo_cmd
      ->add_option("--condition-length", echo_options.condition_length,
                   "rules: the condition length a robot expects")
      ->check(CLI::Range(std::uint16_t{1}, std::uint16_t{64U * msg::kMaxConditionWords}))
      ->capture_default_str();
  echo_cmd->add_option("--actions", echo_options.actions, "rules: actions are 0..A-1")
      ->check(CLI::Range(std::uint16_t{1}, std::uint16_t{65535}))
      ->capture_default_str();
  add_network_options(echo_cmd, network);

  MembersOptions members_options;
  auto* members_cmd =
      app.add_subcommand("members", "list the robots of the swarm (from swarm/state liveliness)");
  members_cmd
      ->add_option("--timeout", members_options.timeout_s,
                   "seconds to listen (default 4; with --watch: until a signal)")
      ->check(CLI::Range(0.001, 1.0e7));
  members_cmd->add_flag("--watch", members_options.watch,
                        "print a line per robot that joins or leaves");
  add_network_options(members_cmd, network);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitSuccess : kExitBadInput;
  }

  send_fast_dds_log_to_stderr();
  handle_stop_signals();

  const Outcome outcome =
      *echo_cmd ? echo(network, echo_options) : members(network, members_options);
  if (!outcome.error.empty())
    std::fprintf(stderr, "swarm_dds: %s\n", outcome.error.c_str());
  return outcome.exit_code;
}
