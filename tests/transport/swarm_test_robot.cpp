// A stand-in robot process for the multi-process transport tests and the
// transport benchmark: one SwarmNode, a 100 Hz loop that publishes rules,
// its estimate and its state, takes what the others publish, and prints
// one JSON line per event on stdout (flushed), CLOCK_MONOTONIC seconds in
// "t":
//   {"event":"ready","robot":R,"t":...}
//   {"event":"joined"|"left","robot":R,"member":M,"t":...}
//   {"event":"rule","robot":R,"origin":O,"sequence":S,"latency_us":L,"t":...}   (--print-rules)
//   {"event":"summary","robot":R,"rules_by_origin":{...},"members":[...],...}
// The rule's latency is its receipt time minus the publisher's stamp, which
// it carries in policy_parameters[0] (CLOCK_MONOTONIC s; one host only).
// Runs until --run-s passes or SIGTERM/SIGINT; exit 0, or 2 on bad flags.
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <string>
#include <thread>

#include "swarm/transport/swarm_node.hpp"

namespace {

std::atomic<bool> stop_requested{false};

void on_signal(int /*signal*/) {
  stop_requested.store(true);
}

double monotonic_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

int usage(const char* problem) {
  std::fprintf(stderr,
               "swarm_test_robot: %s\n"
               "usage: swarm_test_robot --robot N --domain D --profiles FILE [--partition P]\n"
               "  [--participant-profile NAME] [--discovery-server ADDR:PORT] [--rules K]\n"
               "  [--rule-period-ms M] [--start-delay-ms M] [--run-s S] [--print-rules]\n",
               problem);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  swarm::transport::SwarmNodeConfig config;
  config.rule_limits.condition_length = 22;
  config.rule_limits.actions = 7;
  long rules_to_publish = 0;
  double rule_period_s = 0.01;
  double start_delay_s = 0.0;
  double run_s = 10.0;
  bool print_rules = false;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    const bool has_value = i + 1 < argc;
    const auto value = [&] { return std::string(argv[++i]); };
    if (flag == "--robot" && has_value) {
      config.robot_id = static_cast<std::uint16_t>(std::strtoul(argv[++i], nullptr, 10));
    } else if (flag == "--domain" && has_value) {
      config.domain_id = static_cast<std::uint32_t>(std::strtoul(argv[++i], nullptr, 10));
    } else if (flag == "--profiles" && has_value) {
      config.profiles_file = value();
    } else if (flag == "--partition" && has_value) {
      config.partition = value();
    } else if (flag == "--participant-profile" && has_value) {
      config.participant_profile = value();
    } else if (flag == "--discovery-server" && has_value) {
      config.discovery_server = value();
    } else if (flag == "--rules" && has_value) {
      rules_to_publish = std::strtol(argv[++i], nullptr, 10);
    } else if (flag == "--rule-period-ms" && has_value) {
      rule_period_s = std::strtod(argv[++i], nullptr) / 1000.0;
    } else if (flag == "--start-delay-ms" && has_value) {
      start_delay_s = std::strtod(argv[++i], nullptr) / 1000.0;
    } else if (flag == "--run-s" && has_value) {
      run_s = std::strtod(argv[++i], nullptr);
    } else if (flag == "--print-rules") {
      print_rules = true;
    } else {
      return usage(("unknown or incomplete flag " + flag).c_str());
    }
  }
  if (config.robot_id == 0)
    return usage("--robot must be 1..65535");
  std::signal(SIGTERM, on_signal);
  std::signal(SIGINT, on_signal);
  auto created = swarm::transport::SwarmNode::create(config);
  if (!created) {
    std::fprintf(stderr, "swarm_test_robot: %s\n", created.error.c_str());
    return 1;
  }
  auto& node = *created.node;
  const unsigned robot = config.robot_id;
  std::printf("{\"event\":\"ready\",\"robot\":%u,\"t\":%.6f}\n", robot, monotonic_seconds());
  std::fflush(stdout);

  std::map<unsigned, long> rules_by_origin;
  swarm::transport::MembershipSnapshot known;
  const double start = monotonic_seconds();
  double next_rule = start + start_delay_s;
  double next_estimate = start;
  long published = 0;
  auto period = std::chrono::milliseconds(10);
  auto wake = std::chrono::steady_clock::now();
  while (!stop_requested.load() && monotonic_seconds() - start < run_s) {
    const double now = monotonic_seconds();
    while (published < rules_to_publish && now >= next_rule) {
      swarm::core::SharedRule rule;
      rule.condition_length = 22;
      rule.condition_care[0] = static_cast<std::uint64_t>(published) & 0x3fffffU;
      rule.condition_value[0] = rule.condition_care[0] & 0x155555U;
      rule.action = static_cast<std::uint16_t>(published % 7);
      rule.prediction = 100.0;
      rule.prediction_error = 1.0;
      rule.fitness = 0.5;
      rule.numerosity = 1;
      rule.experience = 50;
      rule.policy_parameter_count = 1;
      rule.policy_parameters[0] = monotonic_seconds();
      if (node.publish_rule(rule))
        ++published;
      next_rule += rule_period_s;
    }
    if (now >= next_estimate) {
      swarm::core::SwarmEstimate estimate;
      estimate.stamp = now;
      estimate.time_to_target = 10.0 + robot;
      node.publish_estimate(estimate);
      swarm::transport::RobotStateRecord state;
      state.stamp = now;
      state.status = swarm::transport::RobotStatus::kDriving;
      node.publish_state(state);
      next_estimate = now + 0.2;
    }
    swarm::core::SharedRule rule;
    while (node.take_rule(rule)) {
      ++rules_by_origin[rule.origin_robot];
      if (print_rules) {
        const double received = monotonic_seconds();
        std::printf(
            "{\"event\":\"rule\",\"robot\":%u,\"origin\":%u,\"sequence\":%llu,\"latency_us\":%.1f,"
            "\"t\":%.6f}\n",
            robot, static_cast<unsigned>(rule.origin_robot),
            static_cast<unsigned long long>(rule.sequence_number),
            (received - rule.policy_parameters[0]) * 1e6, received);
      }
    }
    swarm::core::SwarmEstimate estimate;
    while (node.take_estimate(estimate)) {
    }
    const swarm::transport::MembershipSnapshot members = node.members();
    for (std::size_t i = 0; i < members.count; ++i) {
      if (!known.contains(members.robots[i])) {
        std::printf("{\"event\":\"joined\",\"robot\":%u,\"member\":%u,\"t\":%.6f}\n", robot,
                    static_cast<unsigned>(members.robots[i]), monotonic_seconds());
      }
    }
    for (std::size_t i = 0; i < known.count; ++i) {
      if (!members.contains(known.robots[i])) {
        std::printf("{\"event\":\"left\",\"robot\":%u,\"member\":%u,\"t\":%.6f}\n", robot,
                    static_cast<unsigned>(known.robots[i]), monotonic_seconds());
      }
    }
    known = members;
    std::fflush(stdout);
    wake += period;
    std::this_thread::sleep_until(wake);
  }
  const auto counters = node.counters();
  std::printf("{\"event\":\"summary\",\"robot\":%u,\"published\":%ld,\"rules_by_origin\":{", robot,
              published);
  bool first = true;
  for (const auto& [origin, count] : rules_by_origin) {
    std::printf("%s\"%u\":%ld", first ? "" : ",", origin, count);
    first = false;
  }
  std::printf("},\"members\":[");
  for (std::size_t i = 0; i < known.count; ++i)
    std::printf("%s%u", i == 0 ? "" : ",", static_cast<unsigned>(known.robots[i]));
  std::printf(
      "],\"rules_published\":%llu,\"rules_received\":%llu,\"rules_rejected\":%llu,"
      "\"rules_dropped_incoming\":%llu,\"rules_dropped_outgoing\":%llu,\"t\":%.6f}\n",
      static_cast<unsigned long long>(counters.rules_published),
      static_cast<unsigned long long>(counters.rules_received),
      static_cast<unsigned long long>(counters.rules_rejected_total()),
      static_cast<unsigned long long>(counters.rules_dropped_incoming),
      static_cast<unsigned long long>(counters.rules_dropped_outgoing), monotonic_seconds());
  std::fflush(stdout);
  return 0;
}
