// One robot's node on the swarm's DDS network: it owns the domain
// participant, the three topics (swarm/rules, swarm/leader, swarm/state),
// their writers and readers, and a communication thread that does all the
// DDS work. The control loop only touches preallocated single-producer /
// single-consumer queues: every control-side call below is noexcept, never
// allocates and never blocks; a full queue drops and counts.
//
// The communication thread waits on a WaitSet for data, liveliness
// changes, missed deadlines and the control loop's outgoing records (a
// publish_* wakes it through a lock-free flag and a waker thread that
// triggers a GuardCondition; otherwise it passes every poll_period). It
// takes every sample, rejects (and counts) the ones that fail validation,
// converts the rest to core types and queues them for the control loop; it
// takes the control loop's outgoing records, converts them and writes them;
// and it keeps the membership: the robots whose swarm/state writers are
// alive (liveliness, lease from the profiles file) and that were heard
// within the member timeout. With a revocation list it takes a new version
// of the list into use (revocation_list_check_period_s).
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "swarm/core/leader_estimate.hpp"
#include "swarm/core/shared_rule.hpp"
#include "swarm/transport/participant_qos.hpp"
#include "swarm/transport/rule_validation.hpp"
#include "swarm/transport/sample_conversion.hpp"

namespace swarm::transport {

inline constexpr std::size_t kMaxSwarmMembers = 64;

struct SwarmNodeConfig {
  std::uint16_t robot_id = 1;
  std::uint32_t domain_id = 0;
  std::string partition = "swarm";  // the swarm's name: nodes of other swarms do not match
  std::string profiles_file;        // Fast DDS XML profiles (transport/profiles/swarm_profiles.xml)
  std::string participant_profile = "swarm.participant.loopback";
  // "" or "ADDRESS:PORT": be a client of that Fast DDS discovery server
  // (fast-discovery-server -i 0 -l ADDRESS -p PORT), for networks without
  // multicast.
  std::string discovery_server;
  RuleLimits rule_limits;         // own_robot is set from robot_id
  std::size_t queue_depth = 256;  // each of the queues but the incoming rules'
  // The incoming rules' queue. The control loop reads up to 16 rules at
  // each decision period (core::RobotController), about 1 arrives per
  // period, so the queue holds bursts: in lock-step HIL, about 18 times
  // faster than real time, CI twice saw more than 256 rules wait at one
  // robot (README, "Rule sharing over DDS", session 28). Two peers'
  // outgoing queues written at once after a stall are 512.
  std::size_t rule_queue_depth = 1024;
  double member_timeout_s = 3.0;  // a robot unheard on swarm/state this long leaves
  // The communication thread's longest wait when nothing arrives and
  // nothing is published: the period of its housekeeping (member expiry,
  // the state repeated every 0.5 s). Data and publish_* wake it at once.
  std::chrono::microseconds poll_period{50'000};
  // A listener (a tool such as swarm_dds): reads the swarm, has no writers,
  // and so is no member; its publish_* calls return false.
  bool listen_only = false;
  // DDS Security (authentication, access control, encryption) with this
  // participant's identity; all empty: off. The domain and partition must
  // be the ones its permissions grant.
  SecurityFiles security;
  // With security.identity_crl: how often (s) the communication thread
  // looks at that file. A new version (another time or size) takes effect
  // at once: the participant and its endpoints are made again with it,
  // after the checks of a start (check_security_files); a version that
  // fails them is refused (counted, revocation_list_problem) and the
  // participant in use stays. 0: the list is read at start only.
  double revocation_list_check_period_s = 1.0;
};

// Empty if usable, else what is wrong (naming the field).
std::string validate(const SwarmNodeConfig& config);

// With DDS Security a robot's writers carry, besides the swarm's partition,
// its identity partition "<swarm>.robot-<robot>": only its permissions
// grant publishing there (scripts/make-swarm-security.sh), and access
// control enforces that on both ends. A receiver takes a rule, estimate or
// state only from a writer whose identity partition names the sample's
// robot (RuleRejection / SampleRejection kNotSendersIdentity otherwise), so
// a robot with a valid identity still cannot speak for another.
std::string identity_partition(const std::string& swarm, std::uint16_t robot);

// Robots currently in the swarm (this one not included), sorted by id.
struct MembershipSnapshot {
  std::array<std::uint16_t, kMaxSwarmMembers> robots{};
  std::size_t count = 0;
  std::uint64_t changes = 0;  // joins plus leaves since start-up
  [[nodiscard]] bool contains(std::uint16_t robot) const noexcept {
    for (std::size_t i = 0; i < count; ++i) {
      if (robots[i] == robot)
        return true;
    }
    return false;
  }
};

struct SwarmNodeCounters {
  std::uint64_t rules_published = 0;  // written to DDS
  std::uint64_t rules_received = 0;   // accepted and queued for the control loop
  std::array<std::uint64_t, kRuleRejectionKinds> rules_rejected{};  // by RuleRejection
  std::uint64_t rules_dropped_outgoing = 0;                         // control loop's queue was full
  std::uint64_t rules_dropped_incoming = 0;  // control loop did not take them in time
  // The deepest the incoming and outgoing rule queues have been (of
  // rule_queue_depth and queue_depth): how close a run came to dropping.
  std::size_t rules_incoming_peak = 0;
  std::size_t rules_outgoing_peak = 0;
  // Gaps in an origin's sequence numbers: rules that never reached this
  // robot (its reader's history of 32 per origin overwritten while the
  // communication thread stalled, or lost on the way).
  std::uint64_t rules_lost_in_transit = 0;
  // With DDS Security: participants whose authentication Fast DDS reported
  // failed (firmware_app's dds.peers_unauthorized; README "DDS Security").
  std::uint64_t peers_unauthorized = 0;
  std::uint64_t estimates_published = 0;
  std::uint64_t estimates_received = 0;
  std::array<std::uint64_t, kSampleRejectionKinds> estimates_rejected{};
  std::uint64_t estimates_dropped_outgoing = 0;
  std::uint64_t estimates_dropped_incoming = 0;
  std::uint64_t states_published = 0;
  std::uint64_t states_received = 0;
  std::array<std::uint64_t, kSampleRejectionKinds> states_rejected{};
  std::uint64_t states_dropped_outgoing = 0;
  std::uint64_t leader_deadlines_missed = 0;  // swarm/leader instances silent past the deadline
  // Writes DDS refused: estimates and states (the next one supersedes
  // them) and rules given up after SwarmNode's retries.
  std::uint64_t write_failures = 0;
  std::uint64_t rule_write_retries = 0;  // refused rule writes tried again
  std::uint64_t members_joined = 0;
  std::uint64_t members_left = 0;
  // Passes of the communication thread (each wake-up: data, a status, an
  // outgoing record, or poll_period passed).
  std::uint64_t communication_passes = 0;
  // New versions of security.identity_crl taken into use / refused.
  std::uint64_t revocation_list_reloads = 0;
  std::uint64_t revocation_list_refusals = 0;

  [[nodiscard]] std::uint64_t rules_rejected_total() const noexcept;
};

class SwarmNode {
 public:
  struct CreateResult {
    std::unique_ptr<SwarmNode> node;
    std::string error;
    explicit operator bool() const noexcept { return node != nullptr; }
  };

  // Loads the profiles, creates the participant, topics and endpoints,
  // allocates the queues and starts the communication thread.
  static CreateResult create(const SwarmNodeConfig& config);
  ~SwarmNode();
  SwarmNode(const SwarmNode&) = delete;
  SwarmNode& operator=(const SwarmNode&) = delete;

  // ---- Control-loop side: noexcept, allocation-free, never blocks --------
  // Queues a rule to publish; the node sets its origin (this robot) and
  // sequence number. False (counted) when the queue is full.
  bool publish_rule(const core::SharedRule& rule) noexcept;
  // Queues this robot's estimate (robot id and sequence set by the node).
  bool publish_estimate(const core::SwarmEstimate& estimate) noexcept;
  // Queues this robot's state (robot id and sequence set by the node).
  bool publish_state(const RobotStateRecord& state) noexcept;
  // Takes the next received, validated rule / estimate. False when none.
  bool take_rule(core::SharedRule& rule) noexcept;
  bool take_estimate(core::SwarmEstimate& estimate) noexcept;
  // The latest membership (a consistent copy).
  [[nodiscard]] MembershipSnapshot members() const noexcept;
  // A consistent-enough copy of the counters (each one exact).
  [[nodiscard]] SwarmNodeCounters counters() const noexcept;

  [[nodiscard]] std::uint16_t robot_id() const noexcept;

  // ---- Other threads (not the control loop: takes a lock, allocates) ----
  // Why the last new version of the revocation list was refused ("" when
  // none was, or a later one was taken into use).
  [[nodiscard]] std::string revocation_list_problem() const;
  // Set once at create: receive_buffer_warning for the participant
  // profile's UDP buffers and this host's net.core.rmem_max ("" when they
  // fit or the limit cannot be read).
  [[nodiscard]] const std::string& receive_buffer_warning() const noexcept;

  struct Implementation;

 private:
  explicit SwarmNode(std::unique_ptr<Implementation> implementation);
  std::unique_ptr<Implementation> impl_;
};

}  // namespace swarm::transport
