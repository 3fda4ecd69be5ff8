// swarm_dds: what a swarm says on DDS, from the command line.
//   swarm_dds echo TOPIC [--count N] [--timeout SECONDS] [--condition-length L] [--actions A]
//   swarm_dds members [--timeout SECONDS] [--watch]
//   swarm_dds rogue [--count N] [--rate HZ] [--flood B] [--robot-id ID] [--seed S]
//                   [--duration S] [--wait-readers N] [--condition-length L] [--actions A]
// and on all, configured exactly as a robot is (SwarmNodeConfig):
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
// rogue is the hostile process of the fault tests. Plain DataWriters on the
// three topics (each with its topic's writer QoS from the profiles file, in
// the swarm's partition; only the resource limits are widened to 16
// instances, so that one writer can forge several ids) write hostile
// samples, one kind after the other in the order below, paced at --rate
// (default 100/s); once a second a flood burst of --flood samples (default
// 256) goes out back to back, so that the readers' histories overflow. It
// stops after --count samples (bursts included), --duration seconds or a
// signal; with --wait-readers N it first waits (10 s at most) until every
// writer has matched N readers. A round of kinds:
//   rules: origin spoofed (robot 1..8, the next one each round); condition
//     length L+1 and 0; a value bit outside care; a care bit past the
//     length; action A; prediction NaN and -inf; error +inf; fitness NaN;
//     prediction out of range; error -1 and 6.66e66; fitness 2 and -0.5;
//     numerosity 0, INT32_MIN and INT32_MAX; experience -1; 9 policy
//     parameters; a NaN policy parameter;
//   leader: robot spoofed (with a NaN P_system); NaN position; infinite
//     speed; NaN time to target and t_leader; negative speed and time to
//     target; P_system 1.5; robot id 0 and 65535;
//   state: robot spoofed (with a NaN pose); NaN pose; infinite speed;
//     status 5 and 2^32-1; negative wakeup p99; fewer micro than macro
//     classifiers; robot id 0 and 65535.
// Everything else in a sample is valid for a robot with --condition-length
// and --actions (defaults 22 and 7, the navigator's), drawn from --seed; a
// sample claims --robot-id (default 250: a valid id no test robot has, so
// that each kind is judged on its own defect) unless its kind forges an id.
// With --impersonate ID it writes none of those, but valid samples claiming
// robot ID instead (rule_impersonated, leader_impersonated,
// state_impersonated), the validators' blind spot: without DDS Security
// nothing tells them from robot ID's own; with it a receiver takes a sample
// only from a writer carrying the claimed robot's identity partition
// (transport::identity_partition), which this rogue's writers never do.
// The marker of a hostile rule: a prediction of 6.66e66 (beyond any
// max_prediction; RuleLimits' default is 1e6), NaN or -inf. The kinds that
// the validator checks after the prediction's bound (error, fitness,
// numerosity 0 and INT32_MIN, experience, policy parameters) carry a
// prediction of exactly 666666 instead, within the bound so that the
// validator reaches their defect, and their defect is itself outside the
// limits. The core refuses them too (from_shared_rule, insert_shared_rule),
// but for the error of 6.66e66, which it would take in, and swarm_pop check
// flags. So a population holding a classifier whose prediction is 6.66e66
// or 666666 took in a hostile rule (swarm_pop check flags the first, and
// either when its error is 6.66e66). At the end rogue prints one line:
//   {"written":{KIND:n,...},"total":n,"flood":n,"write_failures":n,
//    "seconds":s,"verdicts":{KIND:"rejection",...},"accepted_by_validators":[KIND,...]}
// where a verdict is what validate_rule / validate_estimate / validate_state
// say of the kind's last sample, judged as a robot whose id the sample does
// not claim (robot 1, or 2), and accepted_by_validators lists the kinds they
// let through (none: ids outside 1..256 are rejected too).
// Exit codes: 0 done (also on SIGINT or SIGTERM); 2 bad usage (an unknown
// topic or flag, a bad value, an unreadable or invalid profiles file, an
// unknown profile); 1 a failure while running, echo --count ending at
// --timeout before N samples ("timeout: received K of N samples"), a rogue
// write that failed, or --wait-readers timing out.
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
#include <exception>
#include <fastdds/dds/core/condition/WaitSet.hpp>
#include <fastdds/dds/core/status/StatusMask.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/log/Log.hpp>
#include <fastdds/dds/log/StdoutErrConsumer.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fstream>
#include <limits>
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
#include <variant>
#include <vector>

#include "swarm/core/random.hpp"
#include "swarm/core/ternary.hpp"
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

// The tool's robot id: robots are 1..256, so 0 is nobody's and no sample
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
  std::string security;  // an identity folder (scripts/make-swarm-security.sh), "" for none
};

// While --security is on: the Fast DDS log's security entries, for the
// reason of a refusal.
std::optional<swarm::transport::DdsLogCapture>& security_log() {
  static std::optional<swarm::transport::DdsLogCapture> capture;
  return capture;
}

// `what`, and with --security why the plugins refused: OpenSSL's verdict on
// the identity folder, then Fast DDS's log.
std::string refused(const NetworkOptions& network, std::string what) {
  if (network.security.empty())
    return what;
  const auto files = swarm::transport::security_files_in(network.security);
  const std::string reason = security_log()
                                 ? swarm::transport::security_refusal(files, *security_log())
                                 : swarm::transport::check_security_files(files);
  what.append(reason.empty() ? " (--security is on: check the identity folder)" : ": " + reason);
  return what;
}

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
  if (!network.security.empty())
    config.security = swarm::transport::security_files_in(network.security);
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

// A participant of the tool and everything in it; deleted with it.
class ToolParticipant {
 public:
  ToolParticipant() = default;
  ~ToolParticipant() {
    if (participant != nullptr) {
      participant->delete_contained_entities();
      dds::DomainParticipantFactory::get_instance()->delete_participant(participant);
    }
  }
  ToolParticipant(const ToolParticipant&) = delete;
  ToolParticipant& operator=(const ToolParticipant&) = delete;

  dds::DomainParticipant* participant = nullptr;
};

struct Outcome {
  int exit_code = kExitSuccess;
  std::string error;
};

// Creates the participant as a robot's is: the profile, then the discovery
// server as SwarmNode applies it.
Outcome create_participant(const NetworkOptions& network, const std::string& name,
                           ToolParticipant& out) {
  dds::DomainParticipantQos qos;
  if (std::string problem = load_profiles(network, qos); !problem.empty())
    return {kExitBadInput, problem};
  qos.name(name);
  if (!network.discovery_server.empty())
    swarm::transport::use_discovery_server(qos, network.discovery_server);  // checked by the flag
  if (!network.security.empty()) {
    if (!security_log())
      security_log().emplace();
    swarm::transport::enable_security(qos, swarm::transport::security_files_in(network.security));
  }
  auto* factory = dds::DomainParticipantFactory::get_instance();
  out.participant = factory->create_participant(network.domain, qos);
  if (out.participant == nullptr) {
    return {kExitFailure, refused(network, "cannot create the DDS participant (domain " +
                                               std::to_string(network.domain) + ")")};
  }
  return {};
}

// echo's participant and its one reader.
struct EchoParticipant {
  ToolParticipant owner;
  dds::DataReader* reader = nullptr;
};

// Creates the participant, the topic and its reader in the partition.
template <typename PubSubType>
Outcome create_reader(const NetworkOptions& network, const std::string& topic_name,
                      dds::DataReaderListener& listener, EchoParticipant& out) {
  if (Outcome created = create_participant(network, "swarm_dds echo", out.owner);
      created.exit_code != kExitSuccess) {
    return created;
  }
  dds::DomainParticipant* participant = out.owner.participant;
  dds::TypeSupport type(new PubSubType());
  if (type.register_type(participant) != ReturnCode_t::RETCODE_OK)
    return {kExitFailure, "cannot register the type of " + topic_name};
  auto* topic = participant->create_topic(topic_name, type.get_type_name(), dds::TOPIC_QOS_DEFAULT);
  dds::SubscriberQos subscriber_qos = dds::SUBSCRIBER_QOS_DEFAULT;
  subscriber_qos.partition().push_back(network.partition.c_str());
  auto* subscriber = participant->create_subscriber(subscriber_qos);
  if (topic == nullptr || subscriber == nullptr)
    return {kExitFailure,
            refused(network, "cannot create the topic " + topic_name + " and its subscriber")};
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
    return {kExitFailure, refused(network, "cannot create the reader of " + topic_name)};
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

// ---- rogue --------------------------------------------------------------------

// The marker every hostile rule carries (the header comment says which kind
// has which): a prediction of kMarkerPrediction, far beyond any
// max_prediction, where the validator checks the kind's own defect first;
// kLateKindPrediction (within the bound, so that the validator reaches the
// defect, which it checks after the prediction) elsewhere.
constexpr double kMarkerPrediction = 6.66e66;
constexpr double kLateKindPrediction = 666666.0;
// Forged ids: the spoofing kinds claim robot 1..kSpoofedRobots, one more
// each round of kinds; the id kinds claim 0 (nobody's) and 65535 (beyond
// the firmware's 1..256).
constexpr std::uint16_t kSpoofedRobots = 8;
constexpr std::uint16_t kLargestRobotId = 65535;
// Instances one rogue writer may write: its own id, the spoofed ones, 0 and
// 65535. The profiles' writers keep one instance (a robot writes only its own).
constexpr std::int32_t kRogueWriterInstances = 16;
constexpr std::chrono::seconds kFloodPeriod{1};
constexpr std::chrono::seconds kDiscoveryTimeout{10};
constexpr std::int32_t kAcknowledgementTimeoutS = 2;

struct RogueOptions {
  std::optional<std::uint64_t> count;
  double rate_hz = 100.0;
  std::uint16_t robot_id = 250;
  std::uint64_t seed = 1;
  std::optional<double> duration_s;
  std::uint32_t flood = 256;
  std::uint32_t wait_readers = 0;
  std::uint16_t condition_length = 22;
  std::uint16_t actions = 7;
  std::uint16_t impersonate = 0;  // --impersonate ID: only valid samples claiming ID (0: off)
};

using HostileSample = std::variant<msg::SharedRule, msg::LeaderEstimate, msg::RobotState>;

double monotonic_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Makes the samples hostile kinds start from: each one valid for a robot
// with the options' condition length and actions (a rule's prediction is
// the late kinds' marker, 666666, within the bound), from a seeded
// generator, with per-instance sequence numbers, so that only the kind's
// defect (and marker) makes it hostile.
class SampleForge {
 public:
  explicit SampleForge(const RogueOptions& options) : options_(options), random_(options.seed) {}

  // A round is one sample of every kind; each round spoofs the next robot.
  void start_round(std::uint64_t round) {
    spoofed_robot_ = static_cast<std::uint16_t>(round % kSpoofedRobots + 1);
  }
  [[nodiscard]] std::uint16_t spoofed_robot() const { return spoofed_robot_; }
  [[nodiscard]] std::uint16_t own_id() const { return options_.robot_id; }
  [[nodiscard]] const RogueOptions& options() const { return options_; }

  msg::SharedRule rule(std::uint16_t origin) {
    msg::SharedRule r;
    r.origin_robot(origin);
    r.sequence_number(next_sequence(rule_sequences_, origin));
    r.condition_length(options_.condition_length);
    const auto in_length =
        swarm::core::low_bits_mask<msg::kMaxConditionWords>(r.condition_length());
    for (std::size_t w = 0; w < msg::kMaxConditionWords; ++w) {
      r.condition_care()[w] = random_() & in_length[w];
      r.condition_value()[w] = random_() & r.condition_care()[w];
    }
    r.action(static_cast<std::uint16_t>(random_.below(options_.actions)));
    r.prediction(kLateKindPrediction);
    r.prediction_error(random_.uniform(0.0, 10.0));
    r.fitness(random_.uniform(0.0, 1.0));
    r.numerosity(1);
    r.experience(10);
    r.policy_parameter_count(0);
    return r;
  }

  msg::LeaderEstimate estimate(std::uint16_t robot) {
    msg::LeaderEstimate e;
    e.robot(robot);
    e.sequence_number(next_sequence(estimate_sequences_, robot));
    e.stamp_s(monotonic_seconds());
    e.position({random_.uniform(-10.0, 10.0), random_.uniform(-10.0, 10.0)});
    e.speed(0.5);
    e.azimuth(random_.uniform(-3.14, 3.14));
    e.target({random_.uniform(-10.0, 10.0), random_.uniform(-10.0, 10.0)});
    e.time_to_target(20.0);
    e.at_target(false);
    e.leader_robot(robot);
    e.t_leader(20.0);
    e.p_system(0.5);
    e.swarm_size(3);
    return e;
  }

  msg::RobotState state(std::uint16_t robot) {
    msg::RobotState s;
    s.robot(robot);
    s.sequence_number(next_sequence(state_sequences_, robot));
    s.stamp_s(monotonic_seconds());
    s.pose({random_.uniform(-10.0, 10.0), random_.uniform(-10.0, 10.0), 0.0});
    s.speed(0.3);
    s.turn_rate(0.1);
    s.status(msg::DRIVING);
    s.episode(1);
    s.learning_steps(100);
    s.macro_classifiers(10);
    s.micro_classifiers(20);
    s.loop_steps(100);
    s.loop_overruns(0);
    s.loop_wakeup_p99_us(50.0);
    return s;
  }

 private:
  using Sequences = std::map<std::uint16_t, std::uint64_t>;
  static std::uint64_t next_sequence(Sequences& sequences, std::uint16_t id) {
    return sequences[id]++;
  }

  const RogueOptions& options_;
  swarm::core::Random random_;
  std::uint16_t spoofed_robot_ = 1;
  Sequences rule_sequences_;
  Sequences estimate_sequences_;
  Sequences state_sequences_;
};

msg::SharedRule marked(msg::SharedRule rule) {
  rule.prediction(kMarkerPrediction);
  return rule;
}

// One kind of hostile sample: what makes it, named in the summary.
struct HostileKind {
  std::string_view name;
  HostileSample (*make)(SampleForge&);
};

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInfinity = std::numeric_limits<double>::infinity();

// Every kind the validators reject (RuleRejection, SampleRejection), and the
// out-of-range ids they do not look at. In this order, round after round.
const std::array kHostileKinds{
    // swarm/rules. A spoofed origin is rejected as "claims the receiver's
    // id" by that robot and for its marker by every other one.
    HostileKind{"rule_origin_spoofed",
                [](SampleForge& f) -> HostileSample { return marked(f.rule(f.spoofed_robot())); }},
    HostileKind{"rule_condition_length",
                [](SampleForge& f) -> HostileSample {
                  msg::SharedRule r = marked(f.rule(f.own_id()));
                  const std::uint16_t length = f.options().condition_length;
                  r.condition_length(length < 64U * msg::kMaxConditionWords ? length + 1
                                                                            : length - 1);
                  return r;
                }},
    HostileKind{"rule_condition_length_zero",
                [](SampleForge& f) -> HostileSample {
                  msg::SharedRule r = marked(f.rule(f.own_id()));
                  r.condition_length(0);
                  return r;
                }},
    HostileKind{"rule_condition_value_outside_care",
                [](SampleForge& f) -> HostileSample {
                  msg::SharedRule r = marked(f.rule(f.own_id()));
                  r.condition_care()[0] &= ~std::uint64_t{1};
                  r.condition_value()[0] |= 1U;
                  return r;
                }},
    HostileKind{"rule_condition_bits_past_length",
                [](SampleForge& f) -> HostileSample {
                  msg::SharedRule r = marked(f.rule(f.own_id()));
                  const std::size_t length = f.options().condition_length;
                  if (length < std::size_t{64} * msg::kMaxConditionWords) {
                    r.condition_care()[length / 64] |= std::uint64_t{1} << (length % 64);
                  } else {  // nothing past the longest condition: a value bit outside care
                    r.condition_care()[0] &= ~std::uint64_t{1};
                    r.condition_value()[0] |= 1U;
                  }
                  return r;
                }},
    HostileKind{"rule_action_out_of_range",
                [](SampleForge& f) -> HostileSample {
                  msg::SharedRule r = marked(f.rule(f.own_id()));
                  r.action(f.options().actions);  // actions are 0..actions-1
                  return r;
                }},
    HostileKind{"rule_prediction_nan",
                [](SampleForge& f) -> HostileSample {
                  msg::SharedRule r = f.rule(f.own_id());
                  r.prediction(kNaN);
                  return r;
                }},
    HostileKind{"rule_prediction_infinite",
                [](SampleForge& f) -> HostileSample {
                  msg::SharedRule r = f.rule(f.own_id());
                  r.prediction(-kInfinity);
                  return r;
                }},
    HostileKind{"rule_error_infinite",
                [](SampleForge& f) -> HostileSample {
                  msg::SharedRule r = marked(f.rule(f.own_id()));
                  r.prediction_error(kInfinity);
                  return r;
                }},
    HostileKind{"rule_fitness_nan",
                [](SampleForge& f) -> HostileSample {
                  msg::SharedRule r = marked(f.rule(f.own_id()));
                  r.fitness(kNaN);
                  return r;
                }},
    HostileKind{"rule_prediction_out_of_range",
                [](SampleForge& f) -> HostileSample { return marked(f.rule(f.own_id())); }},
    // The late kinds: the validator checks these after the prediction.
    HostileKind{"rule_error_negative",
                [](SampleForge& f) -> HostileSample {
                  msg::SharedRule r = f.rule(f.own_id());
                  r.prediction_error(-1.0);
                  return r;
                }},
    HostileKind{"rule_error_out_of_range",
                [](SampleForge& f) -> HostileSample {
                  msg::SharedRule r = f.rule(f.own_id());
                  r.prediction_error(kMarkerPrediction);
                  return r;
                }},
    HostileKind{"rule_fitness_above_one",
                [](SampleForge& f) -> HostileSample {
                  msg::SharedRule r = f.rule(f.own_id());
                  r.fitness(2.0);
                  return r;
                }},
    HostileKind{"rule_fitness_negative",
                [](SampleForge& f) -> HostileSample {
                  msg::SharedRule r = f.rule(f.own_id());
                  r.fitness(-0.5);
                  return r;
                }},
    HostileKind{"rule_numerosity_zero",
                [](SampleForge& f) -> HostileSample {
                  msg::SharedRule r = f.rule(f.own_id());
                  r.numerosity(0);
                  return r;
                }},
    HostileKind{"rule_numerosity_negative",
                [](SampleForge& f) -> HostileSample {
                  msg::SharedRule r = f.rule(f.own_id());
                  r.numerosity(std::numeric_limits<std::int32_t>::min());
                  return r;
                }},
    // The validator has no upper bound on numerosity: only the marker
    // makes this one rejected.
    HostileKind{"rule_numerosity_huge",
                [](SampleForge& f) -> HostileSample {
                  msg::SharedRule r = marked(f.rule(f.own_id()));
                  r.numerosity(std::numeric_limits<std::int32_t>::max());
                  return r;
                }},
    HostileKind{"rule_experience_negative",
                [](SampleForge& f) -> HostileSample {
                  msg::SharedRule r = f.rule(f.own_id());
                  r.experience(-1);
                  return r;
                }},
    HostileKind{"rule_policy_parameter_count",
                [](SampleForge& f) -> HostileSample {
                  msg::SharedRule r = f.rule(f.own_id());
                  r.policy_parameter_count(msg::kMaxPolicyParameters + 1);
                  r.policy_parameters().fill(kNaN);
                  return r;
                }},
    HostileKind{"rule_policy_parameter_nan",
                [](SampleForge& f) -> HostileSample {
                  msg::SharedRule r = f.rule(f.own_id());
                  r.policy_parameter_count(1);
                  r.policy_parameters()[0] = kNaN;
                  return r;
                }},
    // swarm/leader.
    HostileKind{"leader_robot_spoofed",
                [](SampleForge& f) -> HostileSample {
                  msg::LeaderEstimate e = f.estimate(f.spoofed_robot());
                  e.p_system(kNaN);
                  return e;
                }},
    HostileKind{"leader_position_nan",
                [](SampleForge& f) -> HostileSample {
                  msg::LeaderEstimate e = f.estimate(f.own_id());
                  e.position()[0] = kNaN;
                  return e;
                }},
    HostileKind{"leader_speed_infinite",
                [](SampleForge& f) -> HostileSample {
                  msg::LeaderEstimate e = f.estimate(f.own_id());
                  e.speed(kInfinity);
                  return e;
                }},
    HostileKind{"leader_time_to_target_nan",
                [](SampleForge& f) -> HostileSample {
                  msg::LeaderEstimate e = f.estimate(f.own_id());
                  e.time_to_target(kNaN);
                  return e;
                }},
    HostileKind{"leader_t_leader_nan",
                [](SampleForge& f) -> HostileSample {
                  msg::LeaderEstimate e = f.estimate(f.own_id());
                  e.t_leader(kNaN);
                  return e;
                }},
    HostileKind{"leader_speed_negative",
                [](SampleForge& f) -> HostileSample {
                  msg::LeaderEstimate e = f.estimate(f.own_id());
                  e.speed(-1.0);
                  return e;
                }},
    HostileKind{"leader_time_to_target_negative",
                [](SampleForge& f) -> HostileSample {
                  msg::LeaderEstimate e = f.estimate(f.own_id());
                  e.time_to_target(-5.0);
                  return e;
                }},
    HostileKind{"leader_p_system_out_of_range",
                [](SampleForge& f) -> HostileSample {
                  msg::LeaderEstimate e = f.estimate(f.own_id());
                  e.p_system(1.5);
                  return e;
                }},
    HostileKind{"leader_robot_id_zero",
                [](SampleForge& f) -> HostileSample { return f.estimate(0); }},
    HostileKind{"leader_robot_id_out_of_range",
                [](SampleForge& f) -> HostileSample {
                  msg::LeaderEstimate e = f.estimate(kLargestRobotId);
                  e.leader_robot(0);
                  e.swarm_size(kLargestRobotId);
                  return e;
                }},
    // swarm/state.
    HostileKind{"state_robot_spoofed",
                [](SampleForge& f) -> HostileSample {
                  msg::RobotState s = f.state(f.spoofed_robot());
                  s.pose()[0] = kNaN;
                  return s;
                }},
    HostileKind{"state_pose_nan",
                [](SampleForge& f) -> HostileSample {
                  msg::RobotState s = f.state(f.own_id());
                  s.pose()[2] = kNaN;
                  return s;
                }},
    HostileKind{"state_speed_infinite",
                [](SampleForge& f) -> HostileSample {
                  msg::RobotState s = f.state(f.own_id());
                  s.speed(-kInfinity);
                  return s;
                }},
    HostileKind{"state_status_unknown",
                [](SampleForge& f) -> HostileSample {
                  msg::RobotState s = f.state(f.own_id());
                  s.status(
                      static_cast<msg::RobotStatus>(static_cast<std::uint32_t>(msg::FAULT) + 1));
                  return s;
                }},
    HostileKind{"state_status_huge",
                [](SampleForge& f) -> HostileSample {
                  msg::RobotState s = f.state(f.own_id());
                  s.status(
                      static_cast<msg::RobotStatus>(std::numeric_limits<std::uint32_t>::max()));
                  return s;
                }},
    HostileKind{"state_wakeup_negative",
                [](SampleForge& f) -> HostileSample {
                  msg::RobotState s = f.state(f.own_id());
                  s.loop_wakeup_p99_us(-1.0);
                  return s;
                }},
    HostileKind{"state_micro_below_macro",
                [](SampleForge& f) -> HostileSample {
                  msg::RobotState s = f.state(f.own_id());
                  s.macro_classifiers(10);
                  s.micro_classifiers(5);
                  return s;
                }},
    HostileKind{"state_robot_id_zero", [](SampleForge& f) -> HostileSample { return f.state(0); }},
    HostileKind{"state_robot_id_out_of_range",
                [](SampleForge& f) -> HostileSample { return f.state(kLargestRobotId); }},
    // --impersonate ID, and only then: valid samples that claim robot ID (a
    // rule with the late kinds' marker prediction, 666666). The validators
    // pass them; only DDS Security's identity binding (a writer may speak
    // for its own robot only) refuses them.
    HostileKind{"rule_impersonated",
                [](SampleForge& f) -> HostileSample { return f.rule(f.options().impersonate); }},
    HostileKind{
        "leader_impersonated",
        [](SampleForge& f) -> HostileSample { return f.estimate(f.options().impersonate); }},
    HostileKind{"state_impersonated",
                [](SampleForge& f) -> HostileSample { return f.state(f.options().impersonate); }},
};
// The kinds of a plain rogue are [0, kFirstImpersonationKind); those of
// --impersonate the rest.
constexpr std::size_t kFirstImpersonationKind = kHostileKinds.size() - 3;

struct Verdict {
  std::string_view rejection;  // describe(...) of the validator's answer
  bool accepted = false;
};

// What the library's validators say of a sample, as a robot whose id the
// sample does not claim judges it (robot 1, or 2 if it claims 1).
Verdict verdict(const HostileSample& sample, const RogueOptions& options) {
  using swarm::transport::RuleRejection;
  using swarm::transport::SampleRejection;
  const auto judge = [](std::uint16_t claimed) -> std::uint16_t { return claimed == 1 ? 2 : 1; };
  if (const auto* rule = std::get_if<msg::SharedRule>(&sample)) {
    RuleLimits limits;
    limits.condition_length = options.condition_length;
    limits.actions = options.actions;
    limits.own_robot = judge(rule->origin_robot());
    const RuleRejection rejection = swarm::transport::validate_rule(*rule, limits);
    return {swarm::transport::describe(rejection), rejection == RuleRejection::kAccepted};
  }
  SampleRejection rejection = SampleRejection::kAccepted;
  if (const auto* estimate = std::get_if<msg::LeaderEstimate>(&sample)) {
    rejection = swarm::transport::validate_estimate(*estimate, judge(estimate->robot()));
  } else {
    const auto& state = std::get<msg::RobotState>(sample);
    rejection = swarm::transport::validate_state(state, judge(state.robot()));
  }
  return {swarm::transport::describe(rejection), rejection == SampleRejection::kAccepted};
}

// The rogue's participant and its three writers.
struct RogueParticipant {
  ToolParticipant owner;
  dds::DataWriter* rules = nullptr;
  dds::DataWriter* leader = nullptr;
  dds::DataWriter* state = nullptr;
};

// Creates the participant and a writer per topic with the topic's QoS from
// the profiles file, in the swarm's partition; the resource limits let one
// writer write every id it forges.
Outcome create_writers(const NetworkOptions& network, RogueParticipant& out) {
  if (Outcome created = create_participant(network, "swarm_dds rogue", out.owner);
      created.exit_code != kExitSuccess) {
    return created;
  }
  dds::DomainParticipant* participant = out.owner.participant;
  dds::PublisherQos publisher_qos = dds::PUBLISHER_QOS_DEFAULT;
  publisher_qos.partition().push_back(network.partition.c_str());
  auto* publisher = participant->create_publisher(publisher_qos);
  if (publisher == nullptr)
    return {kExitFailure, refused(network, "cannot create the publisher")};
  const auto make_writer = [&](std::string_view topic_name, const dds::TypeSupport& type,
                               dds::DataWriter*& writer) -> Outcome {
    const std::string name(topic_name);
    if (type.register_type(participant) != ReturnCode_t::RETCODE_OK)
      return {kExitFailure, "cannot register the type of " + name};
    auto* topic = participant->create_topic(name, type.get_type_name(), dds::TOPIC_QOS_DEFAULT);
    if (topic == nullptr)
      return {kExitFailure, refused(network, "cannot create the topic " + name)};
    dds::DataWriterQos qos;
    if (publisher->get_datawriter_qos_from_profile(name, qos) != ReturnCode_t::RETCODE_OK)
      return {kExitBadInput,
              "--profiles: " + network.profiles + " has no data_writer profile '" + name + "'"};
    const std::int32_t depth = qos.history().kind == dds::KEEP_LAST_HISTORY_QOS
                                   ? std::max(qos.history().depth, 1)
                                   : qos.resource_limits().max_samples_per_instance;
    qos.resource_limits().max_instances = kRogueWriterInstances;
    qos.resource_limits().max_samples_per_instance = depth;
    qos.resource_limits().max_samples = kRogueWriterInstances * depth;
    qos.resource_limits().allocated_samples =
        std::min(qos.resource_limits().allocated_samples, qos.resource_limits().max_samples);
    writer = publisher->create_datawriter(topic, qos);
    if (writer == nullptr)
      return {kExitFailure, refused(network, "cannot create the writer of " + name)};
    return {};
  };
  if (Outcome made = make_writer(swarm::transport::kRulesTopic,
                                 dds::TypeSupport(new msg::SharedRulePubSubType()), out.rules);
      made.exit_code != kExitSuccess) {
    return made;
  }
  if (Outcome made = make_writer(swarm::transport::kLeaderTopic,
                                 dds::TypeSupport(new msg::LeaderEstimatePubSubType()), out.leader);
      made.exit_code != kExitSuccess) {
    return made;
  }
  return make_writer(swarm::transport::kStateTopic,
                     dds::TypeSupport(new msg::RobotStatePubSubType()), out.state);
}

// Waits until every writer has matched `readers` readers.
Outcome wait_for_readers(const RogueParticipant& writers, std::uint32_t readers) {
  const TimeLimit limit(std::chrono::duration<double>(kDiscoveryTimeout).count());
  const std::pair<dds::DataWriter*, std::string_view> topics[] = {
      {writers.rules, swarm::transport::kRulesTopic},
      {writers.leader, swarm::transport::kLeaderTopic},
      {writers.state, swarm::transport::kStateTopic}};
  for (;;) {
    std::string missing;
    for (const auto& [writer, name] : topics) {
      dds::PublicationMatchedStatus matched;
      writer->get_publication_matched_status(matched);
      if (matched.current_count < static_cast<std::int32_t>(readers) && missing.empty()) {
        missing = std::string(name) + " matched " + std::to_string(matched.current_count) + " of " +
                  std::to_string(readers) + " readers";
      }
    }
    if (missing.empty() || stop_signal != 0)
      return {};
    if (limit.passed())
      return {kExitFailure, "timeout: " + missing + " within " +
                                std::to_string(kDiscoveryTimeout.count()) + " s"};
    std::this_thread::sleep_for(limit.next_wait());
  }
}

// What the rogue wrote, per kind.
struct RogueTally {
  std::array<std::uint64_t, kHostileKinds.size()> written{};
  std::array<Verdict, kHostileKinds.size()> verdicts{};
  std::uint64_t total = 0;
  std::uint64_t flood = 0;
  std::uint64_t write_failures = 0;
};

Json summary_json(const RogueTally& tally, double seconds) {
  Json written = Json::object();
  Json verdicts = Json::object();
  Json accepted = Json::array();
  for (std::size_t k = 0; k < kHostileKinds.size(); ++k) {
    if (tally.written[k] == 0)
      continue;  // the other mode's kinds (or a run too short for a round)
    const std::string name(kHostileKinds[k].name);
    written[name] = tally.written[k];
    verdicts[name] = std::string(tally.verdicts[k].rejection);
    if (tally.verdicts[k].accepted)
      accepted.push_back(name);
  }
  return Json{{"written", written},
              {"total", tally.total},
              {"flood", tally.flood},
              {"write_failures", tally.write_failures},
              {"seconds", std::round(seconds * 1000.0) / 1000.0},
              {"verdicts", verdicts},
              {"accepted_by_validators", accepted}};
}

Outcome rogue(const NetworkOptions& network, const RogueOptions& options) {
  RogueParticipant writers;
  if (Outcome created = create_writers(network, writers); created.exit_code != kExitSuccess)
    return created;
  if (options.wait_readers > 0) {
    if (Outcome matched = wait_for_readers(writers, options.wait_readers);
        matched.exit_code != kExitSuccess) {
      return matched;
    }
  }
  SampleForge forge(options);
  RogueTally tally;
  const std::size_t first_kind = options.impersonate != 0 ? kFirstImpersonationKind : 0;
  const std::size_t end_kind =
      options.impersonate != 0 ? kHostileKinds.size() : kFirstImpersonationKind;
  std::size_t next_kind = first_kind;
  std::uint64_t round = 0;
  const auto write_next = [&](bool flood) {
    if (next_kind == first_kind)
      forge.start_round(round++);
    HostileSample sample = kHostileKinds[next_kind].make(forge);
    bool written = false;
    if (auto* rule = std::get_if<msg::SharedRule>(&sample)) {
      written = writers.rules->write(rule);
    } else if (auto* estimate = std::get_if<msg::LeaderEstimate>(&sample)) {
      written = writers.leader->write(estimate);
    } else {
      written = writers.state->write(&std::get<msg::RobotState>(sample));
    }
    if (written) {
      ++tally.written[next_kind];
      ++tally.total;
      tally.flood += flood ? 1 : 0;
      tally.verdicts[next_kind] = verdict(sample, options);
    } else {
      ++tally.write_failures;
    }
    next_kind = next_kind + 1 == end_kind ? first_kind : next_kind + 1;
  };
  // Attempts, not writes, bound the run: a failing writer cannot keep it going.
  std::uint64_t attempts = 0;
  const auto more = [&] {
    return stop_signal == 0 && (!options.count || attempts < *options.count);
  };
  using Clock = std::chrono::steady_clock;
  const TimeLimit limit(options.duration_s);
  const auto period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(1.0 / options.rate_hz));
  auto next_paced = Clock::now();
  auto next_flood = next_paced + kFloodPeriod;
  while (more() && !limit.passed()) {
    const auto now = Clock::now();
    if (options.flood > 0 && now >= next_flood) {
      for (std::uint32_t i = 0; i < options.flood && more(); ++i, ++attempts)
        write_next(true);
      next_flood += kFloodPeriod;
      continue;
    }
    if (now >= next_paced) {
      write_next(false);
      ++attempts;
      // A late loop does not catch up with a burst: the flood does that.
      next_paced = std::max(next_paced + period, now);
      continue;
    }
    auto wake = std::min(next_paced, Clock::now() + limit.next_wait());
    if (options.flood > 0)
      wake = std::min(wake, next_flood);
    std::this_thread::sleep_until(wake);
  }
  const double seconds = limit.elapsed_s();
  // Let the reliable samples reach the readers before the writers go.
  const eprosima::fastrtps::Duration_t acknowledgements(kAcknowledgementTimeoutS, 0);
  writers.rules->wait_for_acknowledgments(acknowledgements);
  writers.leader->wait_for_acknowledgments(acknowledgements);
  if (!print_line(summary_json(tally, seconds)))
    return {kExitFailure, std::string("stdout: ") + std::strerror(errno)};
  if (tally.write_failures > 0)
    return {kExitFailure, std::to_string(tally.write_failures) + " writes failed"};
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
  command
      ->add_option("--security", o.security,
                   "DDS Security with the identity folder DIR (scripts/make-swarm-security.sh: "
                   "identity_ca.pem, cert.pem, key.pem, permissions_ca.pem, governance.p7s, "
                   "permissions.p7s, and identity_crl.pem if the folder has one); a monitor "
                   "identity for echo/members")
      ->check(CLI::ExistingDirectory);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "swarm_dds: what a swarm says on DDS (rules, leader estimates, states, members), and a "
      "rogue publisher for fault tests"};
  app.require_subcommand(1);
  app.footer(
      "Output: one JSON line per sample or event on stdout, flushed (rogue: one summary).\n"
      "Exit codes: 0 done (also on SIGINT/SIGTERM); 2 bad usage; 1 failure while running,\n"
      "or echo --count reached --timeout first, or a rogue write failed.\n"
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

  RogueOptions rogue_options;
  auto* rogue_cmd = app.add_subcommand(
      "rogue", "publish malformed and hostile samples on every topic (fault tests)");
  rogue_cmd->add_option("--count", rogue_options.count, "exit 0 after N samples (default: none)")
      ->check(CLI::Range(std::uint64_t{1}, std::uint64_t{1'000'000'000'000}));
  rogue_cmd->add_option("--rate", rogue_options.rate_hz, "paced samples per second")
      ->check(CLI::Range(0.01, 1.0e6))
      ->capture_default_str();
  rogue_cmd
      ->add_option("--flood", rogue_options.flood,
                   "samples per flood burst, written back to back once a second (0: no flood)")
      ->check(CLI::Range(std::uint32_t{0}, std::uint32_t{1'000'000}))
      ->capture_default_str();
  rogue_cmd
      ->add_option("--robot-id", rogue_options.robot_id,
                   "the id the rogue claims where it spoofs no other")
      ->check(CLI::Range(std::uint16_t{1}, std::uint16_t{65535}))
      ->capture_default_str();
  rogue_cmd->add_option("--seed", rogue_options.seed, "seed of the samples' random fields")
      ->capture_default_str();
  rogue_cmd
      ->add_option("--duration", rogue_options.duration_s,
                   "seconds of writing at most (default: none)")
      ->check(CLI::Range(0.001, 1.0e7));
  rogue_cmd
      ->add_option("--wait-readers", rogue_options.wait_readers,
                   "first wait (10 s at most) until every writer has matched N readers")
      ->check(CLI::Range(std::uint32_t{0}, std::uint32_t{1024}))
      ->capture_default_str();
  rogue_cmd
      ->add_option("--condition-length", rogue_options.condition_length,
                   "the receivers' condition length (the valid part of the samples)")
      ->check(CLI::Range(std::uint16_t{1}, std::uint16_t{64U * msg::kMaxConditionWords}))
      ->capture_default_str();
  rogue_cmd->add_option("--actions", rogue_options.actions, "the receivers' actions are 0..A-1")
      ->check(CLI::Range(std::uint16_t{1}, std::uint16_t{65535}))
      ->capture_default_str();
  rogue_cmd
      ->add_option("--impersonate", rogue_options.impersonate,
                   "write only valid samples claiming robot ID (rules, estimates, states): the "
                   "validators pass them; with DDS Security the receivers refuse them unless "
                   "the rogue's identity is robot ID's")
      ->check(CLI::Range(std::uint16_t{1}, std::uint16_t{256}));
  add_network_options(rogue_cmd, network);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitSuccess : kExitBadInput;
  }

  send_fast_dds_log_to_stderr();
  handle_stop_signals();

  Outcome outcome;
  try {
    outcome = *echo_cmd      ? echo(network, echo_options)
              : *members_cmd ? members(network, members_options)
                             : rogue(network, rogue_options);
  } catch (const std::exception& e) {  // out of memory, or a JSON error: none is expected
    outcome = {kExitFailure, e.what()};
  }
  if (!outcome.error.empty())
    std::fprintf(stderr, "swarm_dds: %s\n", outcome.error.c_str());
  return outcome.exit_code;
}
