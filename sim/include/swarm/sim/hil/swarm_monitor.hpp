// What the swarm says on DDS during a HIL run, heard from the plant's side
// of the network (the plant namespace in multi-host mode): a listen-only
// transport::SwarmNode (no member, writes nothing) whose membership, rules
// and leader estimates are written as JSON lines to DIR/hil/swarm.jsonl,
// each with "t", wall seconds since the monitor started:
//
//   {"t":..,"event":"joined"|"left","robot":ID}
//   {"t":..,"event":"rule","origin":ID,"sequence":N}
//   {"t":..,"event":"estimate","robot":ID,"leader":ID,"t_leader":S,"p_system":P,"swarm_size":N}
//     (one per robot and second at most: the robots publish at the decision rate)
//
// The fault tests read it to see a robot leave and rejoin the swarm, the
// rules it published while away arrive after its link returns, and the
// leader the others elect. Built only with DDS.
#pragma once

#include <cstdint>
#include <cstdio>
#include <map>
#include <memory>
#include <string>

#include "swarm/transport/swarm_node.hpp"

namespace swarm::sim::hil {

struct SwarmMonitorSettings {
  std::uint32_t domain_id = 0;
  std::string partition = "swarm";
  std::string profiles_file;
  std::string participant_profile = "swarm.participant.loopback";
  std::string path;  // the JSON lines file
  // DDS Security: the monitor's identity folder (make-swarm-security.sh's
  // "monitor", subscribe-only). Empty: off.
  std::string security_folder;
};

// Per origin robot, what the monitor heard.
struct MonitoredRobot {
  std::uint64_t rules = 0;
  std::uint64_t last_rule_sequence = 0;
  std::uint64_t estimates = 0;
  std::uint16_t last_leader = 0;
};

// Empty if `folder` is a usable DDS Security identity folder (the six files
// of transport::security_files_in), else what is wrong. swarm_sim hil
// checks --security's robot and monitor folders with it.
std::string identity_folder_problem(const std::string& folder);

class SwarmMonitor {
 public:
  struct CreateResult {
    std::unique_ptr<SwarmMonitor> monitor;
    std::string error;
    explicit operator bool() const noexcept { return monitor != nullptr; }
  };
  static CreateResult create(const SwarmMonitorSettings& settings);
  ~SwarmMonitor();
  SwarmMonitor(const SwarmMonitor&) = delete;
  SwarmMonitor& operator=(const SwarmMonitor&) = delete;

  // Takes in what arrived since the last call and writes its lines.
  void poll();
  // Flushes and closes the file; "" or the error.
  std::string close();

  [[nodiscard]] const std::map<std::uint16_t, MonitoredRobot>& robots() const noexcept {
    return robots_;
  }
  [[nodiscard]] transport::MembershipSnapshot members() const noexcept;
  [[nodiscard]] std::uint64_t membership_changes() const noexcept { return changes_; }
  // Samples the monitor's node rejected (malformed or hostile rules).
  [[nodiscard]] std::uint64_t rules_rejected() const noexcept {
    return node_->counters().rules_rejected_total();
  }

 private:
  SwarmMonitor() = default;
  double seconds() const;

  std::unique_ptr<transport::SwarmNode> node_;
  std::FILE* file_ = nullptr;
  std::string path_;
  std::int64_t start_ns_ = 0;
  transport::MembershipSnapshot last_members_{};
  std::uint64_t changes_ = 0;
  std::map<std::uint16_t, MonitoredRobot> robots_;
  std::map<std::uint16_t, double> last_estimate_line_s_;
};

}  // namespace swarm::sim::hil
