#include "swarm/sim/hil/swarm_monitor.hpp"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>

#include "swarm/core/navigation_encoding.hpp"

namespace swarm::sim::hil {
namespace {

std::int64_t monotonic_now_ns() noexcept {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<std::int64_t>(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
}

// JSON has no infinity: an unknown time is null.
void print_number(std::FILE* file, double value) {
  if (std::isfinite(value))
    std::fprintf(file, "%.6g", value);
  else
    std::fputs("null", file);
}

}  // namespace

std::string identity_folder_problem(const std::string& folder) {
  return transport::validate(transport::security_files_in(folder));
}

SwarmMonitor::CreateResult SwarmMonitor::create(const SwarmMonitorSettings& settings) {
  CreateResult result;
  transport::SwarmNodeConfig config;
  config.robot_id = 0;  // heard as nobody: a listener is no member
  config.listen_only = true;
  config.domain_id = settings.domain_id;
  config.partition = settings.partition;
  config.profiles_file = settings.profiles_file;
  config.participant_profile = settings.participant_profile;
  if (!settings.security_folder.empty())
    config.security = transport::security_files_in(settings.security_folder);
  // The robots' rules, judged as a robot judges them.
  config.rule_limits.condition_length = static_cast<std::uint16_t>(core::kNavigationConditionBits);
  config.rule_limits.actions = static_cast<std::uint16_t>(core::kMotionPrimitives);
  auto created = transport::SwarmNode::create(config);
  if (!created) {
    result.error = "swarm monitor: " + created.error;
    return result;
  }
  std::unique_ptr<SwarmMonitor> monitor(new SwarmMonitor());
  monitor->node_ = std::move(created.node);
  monitor->path_ = settings.path;
  monitor->file_ = std::fopen(settings.path.c_str(), "w");
  if (monitor->file_ == nullptr) {
    result.error = "swarm monitor: cannot write " + settings.path + ": " + std::strerror(errno);
    return result;
  }
  monitor->start_ns_ = monotonic_now_ns();
  result.monitor = std::move(monitor);
  return result;
}

SwarmMonitor::~SwarmMonitor() {
  (void)close();
}

double SwarmMonitor::seconds() const {
  return static_cast<double>(monotonic_now_ns() - start_ns_) / 1e9;
}

transport::MembershipSnapshot SwarmMonitor::members() const noexcept {
  return node_->members();
}

void SwarmMonitor::poll() {
  if (file_ == nullptr)
    return;
  const double t = seconds();
  const transport::MembershipSnapshot now = node_->members();
  for (std::size_t i = 0; i < now.count; ++i) {
    if (!last_members_.contains(now.robots[i])) {
      std::fprintf(file_, "{\"t\":%.3f,\"event\":\"joined\",\"robot\":%u}\n", t, now.robots[i]);
      ++changes_;
    }
  }
  for (std::size_t i = 0; i < last_members_.count; ++i) {
    if (!now.contains(last_members_.robots[i])) {
      std::fprintf(file_, "{\"t\":%.3f,\"event\":\"left\",\"robot\":%u}\n", t,
                   last_members_.robots[i]);
      ++changes_;
    }
  }
  last_members_ = now;
  core::SharedRule rule;
  while (node_->take_rule(rule)) {
    MonitoredRobot& r = robots_[rule.origin_robot];
    ++r.rules;
    r.last_rule_sequence = rule.sequence_number;
    std::fprintf(file_, "{\"t\":%.3f,\"event\":\"rule\",\"origin\":%u,\"sequence\":%llu}\n", t,
                 rule.origin_robot, static_cast<unsigned long long>(rule.sequence_number));
  }
  core::SwarmEstimate estimate;
  while (node_->take_estimate(estimate)) {
    MonitoredRobot& r = robots_[estimate.robot];
    ++r.estimates;
    const bool leader_changed = estimate.leader_robot != r.last_leader;
    r.last_leader = estimate.leader_robot;
    double& last_line = last_estimate_line_s_[estimate.robot];
    if (!leader_changed && r.estimates > 1 && t - last_line < 1.0)
      continue;
    last_line = t;
    std::fprintf(file_, R"({"t":%.3f,"event":"estimate","robot":%u,"leader":%u,"t_leader":)", t,
                 estimate.robot, estimate.leader_robot);
    print_number(file_, estimate.t_leader);
    std::fputs(",\"p_system\":", file_);
    print_number(file_, estimate.p_system);
    std::fprintf(file_, ",\"swarm_size\":%u}\n", estimate.swarm_size);
  }
}

std::string SwarmMonitor::close() {
  if (file_ == nullptr)
    return {};
  poll();
  const bool failed = std::fclose(file_) != 0;
  file_ = nullptr;
  return failed ? "swarm monitor: writing " + path_ + " failed" : std::string();
}

}  // namespace swarm::sim::hil
