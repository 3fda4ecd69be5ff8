#include "swarm/transport/swarm_node.hpp"

#include <fastdds/rtps/builtin/data/WriterProxyData.h>
#include <fastrtps/attributes/LibrarySettingsAttributes.h>
#include <fastrtps/xmlparser/XMLProfileManager.h>

#include <algorithm>
#include <charconv>
#include <fastdds/dds/core/condition/GuardCondition.hpp>
#include <fastdds/dds/core/condition/WaitSet.hpp>
#include <fastdds/dds/core/status/StatusMask.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "swarm/idl/swarm_messagesPubSubTypes.h"
#include "swarm/transport/participant_qos.hpp"
#include "swarm/transport/realtime_queue.hpp"
#include "swarm/transport/topics.hpp"

namespace swarm::transport {

namespace dds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;

namespace {

// The communication thread repeats the last state this often when the
// control loop published none, so that the membership does not depend on
// the control loop's rate.
constexpr double kStateRepeatPeriodS = 0.5;

double monotonic_seconds() noexcept {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Passes of the communication thread a refused rule write is tried, and
// the longest wait between them.
constexpr int kRuleWriteAttempts = 50;
constexpr std::int64_t kRuleRetryWaitUs = 1000;

// A writer's handle, or nil for a listener's writers that do not exist (no
// received sample has the nil handle).
dds::InstanceHandle_t own_handle(const dds::DataWriter* writer) {
  return writer != nullptr ? writer->get_instance_handle() : dds::HANDLE_NIL;
}

template <typename Counter>
void add(Counter& counter, std::uint64_t amount = 1) noexcept {
  counter.fetch_add(amount, std::memory_order_relaxed);
}

}  // namespace

std::uint64_t SwarmNodeCounters::rules_rejected_total() const noexcept {
  std::uint64_t total = 0;
  for (std::size_t i = 1; i < rules_rejected.size(); ++i)
    total += rules_rejected[i];
  return total;
}

std::string validate(const SwarmNodeConfig& config) {
  if (config.profiles_file.empty())
    return "profiles_file: the Fast DDS XML profiles file is required";
  if (config.domain_id > 232)
    return "domain_id: must be 0..232 (the RTPS port mapping), got " +
           std::to_string(config.domain_id);
  if (config.partition.empty() || config.partition.size() > 64)
    return "partition: the swarm's name must have 1 to 64 characters";
  if (config.participant_profile.empty())
    return "participant_profile: must name a participant profile of the profiles file";
  if (!config.discovery_server.empty()) {
    if (!is_discovery_server_address(config.discovery_server))
      return "discovery_server: expected ADDRESS:PORT, got '" + config.discovery_server + "'";
  }
  if (config.queue_depth < 1 || config.queue_depth > 65536)
    return "queue_depth: must be 1..65536";
  if (config.rule_queue_depth < 1 || config.rule_queue_depth > 65536)
    return "rule_queue_depth: must be 1..65536";
  if (!(config.member_timeout_s > 0.0 && config.member_timeout_s <= 3600.0))
    return "member_timeout_s: must be in (0, 3600]";
  if (config.poll_period.count() < 100 || config.poll_period.count() > 1'000'000)
    return "poll_period: must be 100 us .. 1 s";
  if (!(config.revocation_list_check_period_s == 0.0 ||
        (config.revocation_list_check_period_s >= 0.1 &&
         config.revocation_list_check_period_s <= 3600.0)))
    return "revocation_list_check_period_s: must be 0 (never) or 0.1 .. 3600";
  if (config.rule_limits.condition_length == 0 || config.rule_limits.actions == 0)
    return "rule_limits: condition_length and actions must be positive";
  return validate(config.security);
}

namespace {

// With DDS Security every robot's writers carry its identity partition,
// "<swarm>.robot-<id>" (identity_partition), which only that robot's
// permissions grant and access control enforces on both ends. This
// listener learns each remote writer's partitions from discovery, so that
// a sample can be held to the robot its writer may speak for.
class WriterIdentities final : public dds::DomainParticipantListener {
 public:
  explicit WriterIdentities(std::string prefix) : prefix_(std::move(prefix)) {}

  void on_publisher_discovery(dds::DomainParticipant* /*participant*/,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    using Status = eprosima::fastrtps::rtps::WriterDiscoveryInfo::DISCOVERY_STATUS;
    const dds::InstanceHandle_t writer(info.info.guid());
    const std::lock_guard<std::mutex> lock(mutex_);
    if (info.status == Status::REMOVED_WRITER) {
      robots_.erase(writer);
      return;
    }
    std::uint16_t robot = 0;
    int identities = 0;
    for (const std::string& name : info.info.m_qos.m_partition.names()) {
      if (name.size() <= prefix_.size() || name.compare(0, prefix_.size(), prefix_) != 0)
        continue;
      unsigned id = 0;
      const char* first = name.data() + prefix_.size();
      const char* last = name.data() + name.size();
      const auto [end, error] = std::from_chars(first, last, id);
      if (error == std::errc{} && end == last && id >= 1 && id <= kMaxRobotId) {
        robot = static_cast<std::uint16_t>(id);
        ++identities;
      }
    }
    // None, or more than one (no permissions document the script makes
    // grants two): the writer speaks for nobody.
    robots_[writer] = identities == 1 ? robot : 0;
  }

  // Participants whose authentication (DDS Security's handshake) Fast DDS
  // reports failed: a robot and such a peer do not hear each other. Counted
  // to tell a failed handshake from one that never finished (README, "DDS
  // Security": a pair that never authenticated, cause not yet known).
  void onParticipantAuthentication(
      dds::DomainParticipant* /*participant*/,
      eprosima::fastrtps::rtps::ParticipantAuthenticationInfo&& info) override {
    if (info.status ==
        eprosima::fastrtps::rtps::ParticipantAuthenticationInfo::UNAUTHORIZED_PARTICIPANT)
      unauthorized_.fetch_add(1, std::memory_order_relaxed);
  }
  [[nodiscard]] std::uint64_t unauthorized() const noexcept {
    return unauthorized_.load(std::memory_order_relaxed);
  }

  // The robot that writer `writer` speaks for; 0 if none or not yet discovered.
  [[nodiscard]] std::uint16_t robot_of(const dds::InstanceHandle_t& writer) const {
    const std::lock_guard<std::mutex> lock(mutex_);
    const auto found = robots_.find(writer);
    return found == robots_.end() ? 0 : found->second;
  }

 private:
  const std::string prefix_;
  std::atomic<std::uint64_t> unauthorized_{0};
  mutable std::mutex mutex_;
  std::map<dds::InstanceHandle_t, std::uint16_t> robots_;
};

}  // namespace

std::string identity_partition(const std::string& swarm, std::uint16_t robot) {
  std::string name = swarm;
  name.append(".robot-");
  name.append(std::to_string(robot));
  return name;
}

struct SwarmNode::Implementation {
  struct Member {
    std::uint16_t robot = 0;
    double last_heard = 0.0;
    dds::InstanceHandle_t writer;  // its swarm/state writer
  };

  explicit Implementation(const SwarmNodeConfig& c)
      : config(c),
        out_rules(c.queue_depth),
        out_estimates(c.queue_depth),
        out_states(c.queue_depth),
        in_rules(c.rule_queue_depth),
        in_estimates(c.queue_depth) {
    config.rule_limits.own_robot = config.robot_id;
  }
  ~Implementation() {
    running.store(false);
    // The waker first (it may trigger the guard once more), then the
    // communication thread, woken from its wait by the guard.
    outgoing_pending.store(1);  // after running (run_waker)
    outgoing_pending.notify_one();
    if (waker.joinable())
      waker.join();
    (void)outgoing_guard.set_trigger_value(true);
    if (thread.joinable())
      thread.join();
    delete_entities();
  }
  Implementation(const Implementation&) = delete;
  Implementation& operator=(const Implementation&) = delete;

  std::string build();
  std::string create_entities();
  void delete_entities();
  void run();
  void run_waker();
  void attach(dds::WaitSet& wait_set);
  void detach(dds::WaitSet& wait_set);
  // The revocation list's file: when it changed, and its size.
  struct ListStamp {
    bool present = false;
    std::filesystem::file_time_type time{};
    std::uintmax_t size = 0;
    bool operator==(const ListStamp&) const = default;
  };
  [[nodiscard]] ListStamp revocation_list_stamp() const;
  void note_revocation_list(double now);
  void reload_if_revocation_list_changed(double now, dds::WaitSet& wait_set);
  void set_reload_problem(std::string problem) {
    const std::lock_guard<std::mutex> lock(reload_problem_mutex);
    reload_problem = std::move(problem);
  }
  // Control side (publish_*): wakes the communication thread for what was
  // just queued. Lock-free: an atomic exchange, and a futex wake when the
  // flag was clear (at most once per pass of the communication thread).
  void wake_for_outgoing() noexcept {
    if (outgoing_pending.exchange(1, std::memory_order_acq_rel) == 0)
      outgoing_pending.notify_one();
  }
  void take_rules(double now);
  void take_estimates();
  void take_states(double now);
  void follow_statuses();
  void write_outgoing(double now);
  void count_sequence_gap(std::uint16_t origin, std::uint64_t sequence) noexcept;
  void join_member(std::uint16_t robot, double now, const dds::InstanceHandle_t& writer);
  void leave_member(std::uint16_t robot);
  void leave_member_by_writer(const dds::InstanceHandle_t& writer);
  void expire_members(double now);
  void publish_membership();

  // Whether a sample from `writer` may carry `robot`: always without
  // security (nothing authenticates a sender then), else only if the
  // writer carries that robot's identity partition.
  [[nodiscard]] bool speaks_for(const dds::InstanceHandle_t& writer, std::uint16_t robot) const {
    return !identities || identities->robot_of(writer) == robot;
  }

  SwarmNodeConfig config;
  std::unique_ptr<WriterIdentities> identities;  // with security; outlives the participant
  dds::DomainParticipant* participant = nullptr;
  dds::Publisher* publisher = nullptr;
  dds::Subscriber* subscriber = nullptr;
  dds::DataWriter* rules_writer = nullptr;
  dds::DataWriter* leader_writer = nullptr;
  dds::DataWriter* state_writer = nullptr;
  dds::DataReader* rules_reader = nullptr;
  dds::DataReader* leader_reader = nullptr;
  dds::DataReader* state_reader = nullptr;

  // Control loop -> communication thread.
  RealtimeQueue<core::SharedRule> out_rules;
  RealtimeQueue<core::SwarmEstimate> out_estimates;
  RealtimeQueue<RobotStateRecord> out_states;
  // Communication thread -> control loop.
  RealtimeQueue<core::SharedRule> in_rules;
  RealtimeQueue<core::SwarmEstimate> in_estimates;
  // Sequence numbers, set on the control side (one producer each).
  std::uint64_t next_rule_sequence = 0;
  std::uint64_t next_estimate_sequence = 0;
  std::uint64_t next_state_sequence = 0;

  // Counters: written by one thread each, read by any.
  struct {
    std::atomic<std::uint64_t> rules_published{0}, rules_received{0};
    std::array<std::atomic<std::uint64_t>, kRuleRejectionKinds> rules_rejected{};
    std::atomic<std::uint64_t> estimates_published{0}, estimates_received{0};
    std::array<std::atomic<std::uint64_t>, kSampleRejectionKinds> estimates_rejected{};
    std::atomic<std::uint64_t> states_published{0}, states_received{0};
    std::array<std::atomic<std::uint64_t>, kSampleRejectionKinds> states_rejected{};
    std::atomic<std::uint64_t> leader_deadlines_missed{0}, write_failures{0};
    std::atomic<std::uint64_t> rule_write_retries{0};
    std::atomic<std::uint64_t> members_joined{0}, members_left{0};
    std::atomic<std::uint64_t> rules_lost_in_transit{0};
    std::atomic<std::uint64_t> revocation_list_reloads{0}, revocation_list_refusals{0};
  } counts;

  struct OriginSequence {
    std::uint16_t origin = 0;
    std::uint64_t next = 0;
  };
  std::array<OriginSequence, kMaxSwarmMembers> origins{};
  std::size_t origin_count = 0;

  // Membership: the communication thread's table, and the snapshot it
  // publishes to other threads (a sequence lock over atomics).
  std::array<Member, kMaxSwarmMembers> members{};
  std::size_t member_count = 0;
  std::atomic<std::uint64_t> snapshot_version{0};
  std::array<std::atomic<std::uint16_t>, kMaxSwarmMembers> snapshot_robots{};
  std::atomic<std::size_t> snapshot_count{0};
  std::atomic<std::uint64_t> snapshot_changes{0};
  bool membership_dirty = true;

  RobotStateRecord last_state{};
  bool have_state = false;
  double last_state_written = -1e300;
  std::uint32_t deadline_missed_seen = 0;
  // The refused rule being retried (write_outgoing), and the passes so far.
  core::SharedRule rule_to_retry{};
  int rule_retry_attempts = 0;

  // The control loop's wake-up of the communication thread. publish_*
  // sets outgoing_pending; the waker thread turns that into outgoing_guard's
  // trigger, which ends the communication thread's WaitSet wait. The
  // control loop never calls into Fast DDS itself: a GuardCondition's
  // trigger takes the WaitSet's mutex, which the communication thread holds
  // while it evaluates the conditions, and the control loop must not wait
  // for another thread.
  std::atomic<std::uint32_t> outgoing_pending{0};
  dds::GuardCondition outgoing_guard;
  std::atomic<std::uint64_t> communication_passes{0};

  // The revocation list in use (reload_if_revocation_list_changed).
  bool watch_revocation_list = false;
  ListStamp list_in_use{};
  ListStamp list_refused{};  // the last version refused
  double next_list_check = 0.0;
  mutable std::mutex reload_problem_mutex;
  std::string reload_problem;  // why the last version was refused; "" after a reload

  std::string buffer_warning;  // set by build(), before the threads start

  std::atomic<bool> running{true};
  std::thread thread;
  std::thread waker;
};

std::string SwarmNode::Implementation::build() {
  auto* factory = dds::DomainParticipantFactory::get_instance();
  // Profiles are loaded once per process (the factory keeps them).
  static std::mutex load_mutex;
  {
    const std::lock_guard<std::mutex> lock(load_mutex);
    if (factory->load_XML_profiles_file(config.profiles_file) != ReturnCode_t::RETCODE_OK)
      return "profiles_file: cannot load Fast DDS profiles from '" + config.profiles_file + "'";
    // No intraprocess delivery: with several participants in one process
    // (swarm_sim --transport dds, tests), Fast DDS 2.9's writer-liveliness
    // protocol delivers liveliness assertions into the other participants'
    // readers under its own lock, and two event threads doing that to each
    // other deadlock (seen: every thread waiting in
    // PDP::assert_remote_participant_liveliness / WLPListener). Samples
    // between participants of one process then go over shared memory.
    eprosima::fastrtps::LibrarySettingsAttributes library;
    library.intraprocess_delivery = eprosima::fastrtps::INTRAPROCESS_OFF;
    eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings(library);
  }
  {
    dds::DomainParticipantQos profile;
    const std::optional<std::uint64_t> limit = kernel_receive_buffer_limit();
    if (limit && factory->get_participant_qos_from_profile(config.participant_profile, profile) ==
                     ReturnCode_t::RETCODE_OK)
      buffer_warning =
          transport::receive_buffer_warning(requested_udp_receive_buffer(profile), *limit);
  }
  note_revocation_list(monotonic_seconds());
  if (std::string problem = create_entities(); !problem.empty())
    return problem;
  thread = std::thread([this] { run(); });
  waker = std::thread([this] { run_waker(); });
  return {};
}

std::string SwarmNode::Implementation::create_entities() {
  auto* factory = dds::DomainParticipantFactory::get_instance();
  dds::DomainParticipantQos participant_qos;
  if (factory->get_participant_qos_from_profile(config.participant_profile, participant_qos) !=
      ReturnCode_t::RETCODE_OK) {
    return "participant_profile: '" + config.participant_profile + "' is not in " +
           config.profiles_file;
  }
  participant_qos.name("swarm robot " + std::to_string(config.robot_id));
  if (!config.discovery_server.empty())
    use_discovery_server(participant_qos, config.discovery_server);  // validated above
  const bool secure = config.security.enabled();
  if (secure)
    enable_security(participant_qos, config.security);  // validated above
  // Why the security plugins refuse an identity or a document is only in
  // Fast DDS's log.
  std::optional<DdsLogCapture> security_log;
  if (secure)
    security_log.emplace();
  const auto refused = [&](std::string what) {
    if (!secure)
      return what;
    const std::string reason = security_refusal(config.security, *security_log);
    what.append(reason.empty() ? " (security is on: check the identity, governance and permissions)"
                               : ": " + reason);
    return what;
  };
  if (secure)
    identities = std::make_unique<WriterIdentities>(config.partition + ".robot-");
  // The listener only hears discovery (no status: the WaitSet takes those).
  participant = factory->create_participant(config.domain_id, participant_qos, identities.get(),
                                            dds::StatusMask::none());
  if (participant == nullptr) {
    return refused("cannot create the DDS participant (domain " + std::to_string(config.domain_id) +
                   ")");
  }

  dds::TypeSupport rule_type(new msg::SharedRulePubSubType());
  dds::TypeSupport leader_type(new msg::LeaderEstimatePubSubType());
  dds::TypeSupport state_type(new msg::RobotStatePubSubType());
  rule_type.register_type(participant);
  leader_type.register_type(participant);
  state_type.register_type(participant);
  auto* rules_topic = participant->create_topic(std::string(kRulesTopic), rule_type.get_type_name(),
                                                dds::TOPIC_QOS_DEFAULT);
  auto* leader_topic = participant->create_topic(
      std::string(kLeaderTopic), leader_type.get_type_name(), dds::TOPIC_QOS_DEFAULT);
  auto* state_topic = participant->create_topic(std::string(kStateTopic),
                                                state_type.get_type_name(), dds::TOPIC_QOS_DEFAULT);
  if (rules_topic == nullptr || leader_topic == nullptr || state_topic == nullptr)
    return refused("cannot create the swarm's topics");

  // The swarm's name is the partition of every publisher and subscriber.
  dds::PublisherQos publisher_qos = dds::PUBLISHER_QOS_DEFAULT;
  publisher_qos.partition().push_back(config.partition.c_str());
  // With security the writers also carry this robot's identity partition
  // (readers subscribe to the swarm's partition only, so they still match).
  if (secure)
    publisher_qos.partition().push_back(
        identity_partition(config.partition, config.robot_id).c_str());
  dds::SubscriberQos subscriber_qos = dds::SUBSCRIBER_QOS_DEFAULT;
  subscriber_qos.partition().push_back(config.partition.c_str());
  if (!config.listen_only)
    publisher = participant->create_publisher(publisher_qos);
  subscriber = participant->create_subscriber(subscriber_qos);
  if ((publisher == nullptr && !config.listen_only) || subscriber == nullptr)
    return refused("cannot create the publisher and subscriber");

  const auto make_writer = [&](dds::Topic* topic, std::string_view name) -> dds::DataWriter* {
    dds::DataWriterQos qos;
    if (publisher->get_datawriter_qos_from_profile(std::string(name), qos) !=
        ReturnCode_t::RETCODE_OK) {
      return nullptr;
    }
    return publisher->create_datawriter(topic, qos);
  };
  const auto make_reader = [&](dds::Topic* topic, std::string_view name) -> dds::DataReader* {
    dds::DataReaderQos qos;
    if (subscriber->get_datareader_qos_from_profile(std::string(name), qos) !=
        ReturnCode_t::RETCODE_OK) {
      return nullptr;
    }
    return subscriber->create_datareader(topic, qos);
  };
  const auto has_profile = [&](std::string_view name) {
    dds::DataReaderQos reader_qos;
    dds::DataWriterQos writer_qos;
    return subscriber->get_datareader_qos_from_profile(std::string(name), reader_qos) ==
               ReturnCode_t::RETCODE_OK &&
           (publisher == nullptr || publisher->get_datawriter_qos_from_profile(
                                        std::string(name), writer_qos) == ReturnCode_t::RETCODE_OK);
  };
  if (!has_profile(kRulesTopic) || !has_profile(kLeaderTopic) || !has_profile(kStateTopic)) {
    return "cannot create the writers and readers: the profiles file needs data_writer and "
           "data_reader profiles named swarm/rules, swarm/leader and swarm/state";
  }
  if (!config.listen_only) {
    rules_writer = make_writer(rules_topic, kRulesTopic);
    leader_writer = make_writer(leader_topic, kLeaderTopic);
    state_writer = make_writer(state_topic, kStateTopic);
    if (rules_writer == nullptr || leader_writer == nullptr || state_writer == nullptr) {
      return refused(
          "cannot create the writers of swarm/rules, swarm/leader and swarm/state "
          "(partition '" +
          config.partition + "')");
    }
  }
  rules_reader = make_reader(rules_topic, kRulesTopic);
  leader_reader = make_reader(leader_topic, kLeaderTopic);
  state_reader = make_reader(state_topic, kStateTopic);
  if (rules_reader == nullptr || leader_reader == nullptr || state_reader == nullptr) {
    return refused(
        "cannot create the readers of swarm/rules, swarm/leader and swarm/state "
        "(partition '" +
        config.partition + "')");
  }
  return {};
}

void SwarmNode::Implementation::delete_entities() {
  if (participant != nullptr) {
    participant->delete_contained_entities();
    dds::DomainParticipantFactory::get_instance()->delete_participant(participant);
  }
  participant = nullptr;
  publisher = nullptr;
  subscriber = nullptr;
  rules_writer = leader_writer = state_writer = nullptr;
  rules_reader = leader_reader = state_reader = nullptr;
  identities.reset();  // after the participant: it was its listener
}

// The revocation list's file as it is now (its absence included).
SwarmNode::Implementation::ListStamp SwarmNode::Implementation::revocation_list_stamp() const {
  ListStamp stamp;
  std::error_code error;
  stamp.time = std::filesystem::last_write_time(config.security.identity_crl, error);
  stamp.present = !error;
  stamp.size = stamp.present ? std::filesystem::file_size(config.security.identity_crl, error) : 0;
  return stamp;
}

void SwarmNode::Implementation::note_revocation_list(double now) {
  watch_revocation_list =
      !config.security.identity_crl.empty() && config.revocation_list_check_period_s > 0.0;
  if (watch_revocation_list)
    list_in_use = revocation_list_stamp();
  next_list_check = now + config.revocation_list_check_period_s;
}

// A revocation list that changed since the participant was made (or last
// refused) takes effect now: Fast DDS reads it only when a participant is
// made, so the participant and its endpoints are made again, with every
// check of a start. A list that fails them (not the authority's, expired,
// revoking this robot, unreadable) is refused, named in reload_problem, and
// the participant in use stays. The control loop's queues stay: what it
// publishes meanwhile waits there (or drops, counted, if they fill).
void SwarmNode::Implementation::reload_if_revocation_list_changed(double now,
                                                                  dds::WaitSet& wait_set) {
  if (!watch_revocation_list || now < next_list_check)
    return;
  next_list_check = now + config.revocation_list_check_period_s;
  const ListStamp stamp = revocation_list_stamp();
  if (participant != nullptr && (stamp == list_in_use || stamp == list_refused))
    return;  // unchanged, or refused already (waiting for the next version)
  std::string problem =
      stamp.present ? check_security_files(config.security)
                    : "security.identity_crl: no such file: " + config.security.identity_crl;
  if (problem.empty()) {
    detach(wait_set);
    delete_entities();
    // The robots heard through the old participant are heard again
    // through the new one (discovery), or not, if the list revokes them.
    while (member_count > 0)
      leave_member(members[member_count - 1].robot);
    deadline_missed_seen = 0;
    last_state_written = -1e300;  // announce this robot at once
    problem = create_entities();
    if (problem.empty()) {
      attach(wait_set);
      list_in_use = stamp;
      list_refused = {};
      set_reload_problem({});  // before the count: a reader of the count sees it
      add(counts.revocation_list_reloads);
      return;
    }
    delete_entities();  // half made: tried again at the next check
    attach(wait_set);   // the guard
  }
  list_refused = stamp;
  set_reload_problem(problem);  // before the count: a reader of the count sees it
  add(counts.revocation_list_refusals);
}

// Sequentially consistent, with the destructor's running = false then
// outgoing_pending = 1: whichever store of 1 this thread clears, it sees
// running false after it if the destructor has begun, so it cannot clear
// the destructor's wake-up and then wait again.
void SwarmNode::Implementation::run_waker() {
  for (;;) {
    outgoing_pending.wait(0);
    outgoing_pending.store(0);
    if (!running.load())
      return;
    (void)outgoing_guard.set_trigger_value(true);
  }
}

// The readers' statuses (while the node has its endpoints) and the
// control loop's guard.
void SwarmNode::Implementation::attach(dds::WaitSet& wait_set) {
  wait_set.attach_condition(outgoing_guard);
  if (participant == nullptr)
    return;
  rules_reader->get_statuscondition().set_enabled_statuses(dds::StatusMask::data_available());
  leader_reader->get_statuscondition().set_enabled_statuses(
      dds::StatusMask::data_available() << dds::StatusMask::requested_deadline_missed());
  state_reader->get_statuscondition().set_enabled_statuses(
      dds::StatusMask::data_available()
      << dds::StatusMask::liveliness_changed() << dds::StatusMask::subscription_matched());
  wait_set.attach_condition(rules_reader->get_statuscondition());
  wait_set.attach_condition(leader_reader->get_statuscondition());
  wait_set.attach_condition(state_reader->get_statuscondition());
}

void SwarmNode::Implementation::detach(dds::WaitSet& wait_set) {
  wait_set.detach_condition(outgoing_guard);
  if (participant == nullptr)
    return;
  wait_set.detach_condition(rules_reader->get_statuscondition());
  wait_set.detach_condition(leader_reader->get_statuscondition());
  wait_set.detach_condition(state_reader->get_statuscondition());
}

void SwarmNode::Implementation::run() {
  dds::WaitSet wait_set;
  attach(wait_set);
  const auto duration = [](std::int64_t us) {
    return eprosima::fastrtps::Duration_t(static_cast<std::int32_t>(us / 1'000'000),
                                          static_cast<std::uint32_t>(us % 1'000'000) * 1000U);
  };
  const std::int64_t period_us = config.poll_period.count();
  const eprosima::fastrtps::Duration_t idle_wait = duration(period_us);
  const eprosima::fastrtps::Duration_t retry_wait =
      duration(std::min<std::int64_t>(period_us, kRuleRetryWaitUs));
  dds::ConditionSeq active;
  while (running.load(std::memory_order_relaxed)) {
    // Woken by data, a status, the control loop's outgoing records, or
    // the housekeeping period (member expiry, state repeats).
    wait_set.wait(active,
                  rule_retry_attempts > 0 && participant != nullptr ? retry_wait : idle_wait);
    // Reset before the queues are drained: a record queued after the drain
    // triggers it again.
    (void)outgoing_guard.set_trigger_value(false);
    add(communication_passes);
    const double now = monotonic_seconds();
    if (participant != nullptr) {
      take_rules(now);
      take_estimates();
      take_states(now);
      follow_statuses();
    }
    expire_members(now);
    if (participant != nullptr)
      write_outgoing(now);
    reload_if_revocation_list_changed(now, wait_set);
    publish_membership();
  }
  detach(wait_set);
}

void SwarmNode::Implementation::take_rules(double /*now*/) {
  msg::SharedRule sample;
  dds::SampleInfo info;
  const auto own = own_handle(rules_writer);
  while (rules_reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
    if (!info.valid_data || info.publication_handle == own)
      continue;  // instance news, or this robot's own rule coming back
    RuleRejection verdict = validate_rule(sample, config.rule_limits);
    if (verdict == RuleRejection::kAccepted &&
        !speaks_for(info.publication_handle, sample.origin_robot()))
      verdict = RuleRejection::kNotSendersIdentity;
    if (verdict != RuleRejection::kAccepted) {
      add(counts.rules_rejected[static_cast<std::size_t>(verdict)]);
      continue;
    }
    core::SharedRule rule;
    from_message(sample, rule);
    count_sequence_gap(rule.origin_robot, rule.sequence_number);
    if (in_rules.try_push(rule))
      add(counts.rules_received);
  }
}

// Each origin numbers its rules 0, 1, 2, ...: a jump forward is rules that
// never reached this robot (its reader history of 32 per origin overwritten
// while this thread stalled, or lost on the way). A jump back is a robot
// that restarted.
void SwarmNode::Implementation::count_sequence_gap(std::uint16_t origin,
                                                   std::uint64_t sequence) noexcept {
  OriginSequence* slot = nullptr;
  for (std::size_t i = 0; i < origin_count; ++i) {
    if (origins[i].origin == origin) {
      slot = &origins[i];
      break;
    }
  }
  if (slot == nullptr) {
    if (origin_count == origins.size())
      return;  // more origins than tracked: no gap count for the rest
    slot = &origins[origin_count++];
    slot->origin = origin;
    slot->next = sequence;  // the first one heard (a late joiner starts anywhere)
  }
  if (sequence > slot->next)
    add(counts.rules_lost_in_transit, sequence - slot->next);
  slot->next = sequence + 1;
}

void SwarmNode::Implementation::take_estimates() {
  msg::LeaderEstimate sample;
  dds::SampleInfo info;
  const auto own = own_handle(leader_writer);
  while (leader_reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
    if (!info.valid_data || info.publication_handle == own)
      continue;
    SampleRejection verdict = validate_estimate(sample, config.robot_id);
    if (verdict == SampleRejection::kAccepted &&
        !speaks_for(info.publication_handle, sample.robot()))
      verdict = SampleRejection::kNotSendersIdentity;
    if (verdict != SampleRejection::kAccepted) {
      add(counts.estimates_rejected[static_cast<std::size_t>(verdict)]);
      continue;
    }
    core::SwarmEstimate estimate;
    from_message(sample, estimate);
    if (in_estimates.try_push(estimate))
      add(counts.estimates_received);
  }
}

void SwarmNode::Implementation::take_states(double now) {
  msg::RobotState sample;
  dds::SampleInfo info;
  const auto own = own_handle(state_writer);
  while (state_reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
    if (info.publication_handle == own)
      continue;
    if (!info.valid_data) {
      // A dispose or unregister: that writer's robot left. (Fast DDS 2.9
      // has no get_key_value; the writer's handle names the robot.)
      if (info.instance_state != dds::ALIVE_INSTANCE_STATE)
        leave_member_by_writer(info.publication_handle);
      continue;
    }
    SampleRejection verdict = validate_state(sample, config.robot_id);
    if (verdict == SampleRejection::kAccepted &&
        !speaks_for(info.publication_handle, sample.robot()))
      verdict = SampleRejection::kNotSendersIdentity;
    if (verdict != SampleRejection::kAccepted) {
      add(counts.states_rejected[static_cast<std::size_t>(verdict)]);
      continue;
    }
    add(counts.states_received);
    join_member(sample.robot(), now, info.publication_handle);
  }
}

void SwarmNode::Implementation::follow_statuses() {
  dds::RequestedDeadlineMissedStatus deadline;
  if (leader_reader->get_requested_deadline_missed_status(deadline) == ReturnCode_t::RETCODE_OK &&
      deadline.total_count > deadline_missed_seen) {
    add(counts.leader_deadlines_missed,
        static_cast<std::uint64_t>(deadline.total_count - deadline_missed_seen));
    deadline_missed_seen = deadline.total_count;
  }
  // A robot whose state writer lost its liveliness (it died, or its network
  // went away) or is no longer matched (it left: Fast DDS 2.9 writes no
  // sample for that) leaves now, not at the member timeout. The statuses
  // merge changes, so every member's writer is checked against the live,
  // matched ones.
  dds::LivelinessChangedStatus liveliness;
  dds::SubscriptionMatchedStatus matched;
  const bool liveliness_lost =
      state_reader->get_liveliness_changed_status(liveliness) == ReturnCode_t::RETCODE_OK &&
      liveliness.not_alive_count_change > 0;
  const bool unmatched =
      state_reader->get_subscription_matched_status(matched) == ReturnCode_t::RETCODE_OK &&
      matched.current_count_change < 0;
  if (liveliness_lost)
    leave_member_by_writer(liveliness.last_publication_handle);
  if (unmatched || liveliness_lost) {
    std::vector<dds::InstanceHandle_t> writers;
    if (state_reader->get_matched_publications(writers) == ReturnCode_t::RETCODE_OK) {
      for (std::size_t i = 0; i < member_count;) {
        if (std::find(writers.begin(), writers.end(), members[i].writer) == writers.end()) {
          leave_member(members[i].robot);
        } else {
          ++i;
        }
      }
    }
  }
}

void SwarmNode::Implementation::write_outgoing(double now) {
  if (config.listen_only)
    return;  // no writers; publish_* refused everything
  // A refused rule is written again on the next passes, before any newer
  // one (origins number their rules, receivers count gaps), and given up
  // only after kRuleWriteAttempts passes (while one is pending the thread
  // waits at most kRuleRetryWaitUs between passes).
  // Measured: with DDS Security about one write in 3,000 is refused once.
  core::SharedRule rule;
  msg::SharedRule rule_sample;
  for (;;) {
    if (rule_retry_attempts > 0) {
      rule = rule_to_retry;
    } else if (!out_rules.try_pop(rule)) {
      break;
    }
    to_message(rule, rule_sample);
    if (rules_writer->write(&rule_sample)) {
      add(counts.rules_published);
      rule_retry_attempts = 0;
      continue;
    }
    if (++rule_retry_attempts >= kRuleWriteAttempts) {
      add(counts.write_failures);  // given up
      rule_retry_attempts = 0;
      continue;
    }
    add(counts.rule_write_retries);
    rule_to_retry = rule;
    break;  // the next pass tries it again
  }
  core::SwarmEstimate estimate;
  msg::LeaderEstimate leader_sample;
  while (out_estimates.try_pop(estimate)) {
    to_message(estimate, leader_sample);
    if (leader_writer->write(&leader_sample))
      add(counts.estimates_published);
    else
      add(counts.write_failures);
  }
  RobotStateRecord state;
  bool fresh_state = false;
  while (out_states.try_pop(state)) {
    last_state = state;
    have_state = true;
    fresh_state = true;
  }
  if (!have_state) {
    // Before the control loop's first state: announce the robot anyway.
    last_state.robot = config.robot_id;
    have_state = true;
    fresh_state = true;
  }
  if (fresh_state || now - last_state_written >= kStateRepeatPeriodS) {
    if (!fresh_state) {
      last_state.sequence_number += 1;  // a repeat is a new sample
      last_state.stamp = now;
    }
    msg::RobotState state_sample;
    to_message(last_state, state_sample);
    if (state_writer->write(&state_sample)) {
      add(counts.states_published);
      last_state_written = now;
    } else {
      add(counts.write_failures);
    }
  }
}

void SwarmNode::Implementation::join_member(std::uint16_t robot, double now,
                                            const dds::InstanceHandle_t& writer) {
  for (std::size_t i = 0; i < member_count; ++i) {
    if (members[i].robot == robot) {
      members[i].last_heard = now;
      members[i].writer = writer;
      return;
    }
  }
  if (member_count == kMaxSwarmMembers)
    return;  // full: the swarm is bigger than this node keeps track of
  members[member_count++] = {robot, now, writer};
  std::sort(members.begin(), members.begin() + static_cast<std::ptrdiff_t>(member_count),
            [](const Member& a, const Member& b) { return a.robot < b.robot; });
  add(counts.members_joined);
  membership_dirty = true;
}

void SwarmNode::Implementation::leave_member(std::uint16_t robot) {
  for (std::size_t i = 0; i < member_count; ++i) {
    if (members[i].robot != robot)
      continue;
    std::move(members.begin() + static_cast<std::ptrdiff_t>(i) + 1,
              members.begin() + static_cast<std::ptrdiff_t>(member_count),
              members.begin() + static_cast<std::ptrdiff_t>(i));
    --member_count;
    add(counts.members_left);
    membership_dirty = true;
    return;
  }
}

void SwarmNode::Implementation::leave_member_by_writer(const dds::InstanceHandle_t& writer) {
  for (std::size_t i = 0; i < member_count; ++i) {
    if (members[i].writer == writer) {
      leave_member(members[i].robot);
      return;
    }
  }
}

void SwarmNode::Implementation::expire_members(double now) {
  for (std::size_t i = 0; i < member_count;) {
    if (now - members[i].last_heard > config.member_timeout_s) {
      leave_member(members[i].robot);
    } else {
      ++i;
    }
  }
}

void SwarmNode::Implementation::publish_membership() {
  if (!membership_dirty)
    return;
  membership_dirty = false;
  // Sequence lock: odd while writing; readers retry on a change.
  snapshot_version.fetch_add(1, std::memory_order_acq_rel);
  for (std::size_t i = 0; i < member_count; ++i)
    snapshot_robots[i].store(members[i].robot, std::memory_order_relaxed);
  snapshot_count.store(member_count, std::memory_order_relaxed);
  snapshot_changes.store(counts.members_joined.load() + counts.members_left.load(),
                         std::memory_order_relaxed);
  snapshot_version.fetch_add(1, std::memory_order_release);
}

SwarmNode::SwarmNode(std::unique_ptr<Implementation> implementation)
    : impl_(std::move(implementation)) {}
SwarmNode::~SwarmNode() = default;

SwarmNode::CreateResult SwarmNode::create(const SwarmNodeConfig& config) {
  CreateResult result;
  if (std::string problem = validate(config); !problem.empty()) {
    result.error = "swarm node: " + problem;
    return result;
  }
  auto implementation = std::make_unique<Implementation>(config);
  if (std::string problem = implementation->build(); !problem.empty()) {
    result.error = "swarm node: " + problem;
    return result;
  }
  result.node = std::unique_ptr<SwarmNode>(new SwarmNode(std::move(implementation)));
  return result;
}

bool SwarmNode::publish_rule(const core::SharedRule& rule) noexcept {
  if (impl_->config.listen_only)
    return false;
  core::SharedRule stamped = rule;
  stamped.origin_robot = impl_->config.robot_id;
  stamped.sequence_number = impl_->next_rule_sequence;
  if (!impl_->out_rules.try_push(stamped))
    return false;
  ++impl_->next_rule_sequence;
  impl_->wake_for_outgoing();
  return true;
}

bool SwarmNode::publish_estimate(const core::SwarmEstimate& estimate) noexcept {
  if (impl_->config.listen_only)
    return false;
  core::SwarmEstimate stamped = estimate;
  stamped.robot = impl_->config.robot_id;
  stamped.sequence_number = impl_->next_estimate_sequence;
  if (!impl_->out_estimates.try_push(stamped))
    return false;
  ++impl_->next_estimate_sequence;
  impl_->wake_for_outgoing();
  return true;
}

bool SwarmNode::publish_state(const RobotStateRecord& state) noexcept {
  if (impl_->config.listen_only)
    return false;
  RobotStateRecord stamped = state;
  stamped.robot = impl_->config.robot_id;
  stamped.sequence_number = impl_->next_state_sequence;
  if (!impl_->out_states.try_push(stamped))
    return false;
  ++impl_->next_state_sequence;
  impl_->wake_for_outgoing();
  return true;
}

bool SwarmNode::take_rule(core::SharedRule& rule) noexcept {
  return impl_->in_rules.try_pop(rule);
}

bool SwarmNode::take_estimate(core::SwarmEstimate& estimate) noexcept {
  return impl_->in_estimates.try_pop(estimate);
}

MembershipSnapshot SwarmNode::members() const noexcept {
  MembershipSnapshot snapshot;
  for (;;) {
    const std::uint64_t before = impl_->snapshot_version.load(std::memory_order_acquire);
    if ((before & 1U) != 0U)
      continue;
    snapshot.count =
        std::min(impl_->snapshot_count.load(std::memory_order_relaxed), kMaxSwarmMembers);
    for (std::size_t i = 0; i < snapshot.count; ++i)
      snapshot.robots[i] = impl_->snapshot_robots[i].load(std::memory_order_relaxed);
    snapshot.changes = impl_->snapshot_changes.load(std::memory_order_relaxed);
    std::atomic_thread_fence(std::memory_order_acquire);
    if (impl_->snapshot_version.load(std::memory_order_relaxed) == before)
      return snapshot;
  }
}

SwarmNodeCounters SwarmNode::counters() const noexcept {
  const auto& c = impl_->counts;
  SwarmNodeCounters out;
  out.rules_published = c.rules_published.load();
  out.rules_received = c.rules_received.load();
  for (std::size_t i = 0; i < kRuleRejectionKinds; ++i)
    out.rules_rejected[i] = c.rules_rejected[i].load();
  out.rules_dropped_outgoing = impl_->out_rules.dropped();
  out.rules_dropped_incoming = impl_->in_rules.dropped();
  out.rules_incoming_peak = impl_->in_rules.peak();
  out.rules_outgoing_peak = impl_->out_rules.peak();
  out.estimates_published = c.estimates_published.load();
  out.estimates_received = c.estimates_received.load();
  for (std::size_t i = 0; i < kSampleRejectionKinds; ++i) {
    out.estimates_rejected[i] = c.estimates_rejected[i].load();
    out.states_rejected[i] = c.states_rejected[i].load();
  }
  out.estimates_dropped_outgoing = impl_->out_estimates.dropped();
  out.estimates_dropped_incoming = impl_->in_estimates.dropped();
  out.states_published = c.states_published.load();
  out.states_received = c.states_received.load();
  out.states_dropped_outgoing = impl_->out_states.dropped();
  out.leader_deadlines_missed = c.leader_deadlines_missed.load();
  out.write_failures = c.write_failures.load();
  out.rule_write_retries = c.rule_write_retries.load();
  out.members_joined = c.members_joined.load();
  out.members_left = c.members_left.load();
  out.rules_lost_in_transit = c.rules_lost_in_transit.load();
  out.peers_unauthorized = impl_->identities ? impl_->identities->unauthorized() : 0;
  out.communication_passes = impl_->communication_passes.load();
  out.revocation_list_reloads = c.revocation_list_reloads.load();
  out.revocation_list_refusals = c.revocation_list_refusals.load();
  return out;
}

std::string SwarmNode::revocation_list_problem() const {
  const std::lock_guard<std::mutex> lock(impl_->reload_problem_mutex);
  return impl_->reload_problem;
}

const std::string& SwarmNode::receive_buffer_warning() const noexcept {
  return impl_->buffer_warning;
}

std::uint16_t SwarmNode::robot_id() const noexcept {
  return impl_->config.robot_id;
}

}  // namespace swarm::transport
