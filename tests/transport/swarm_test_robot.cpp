// A stand-in robot process for the multi-process transport tests and the
// transport benchmark (bench/transport_bench.py): one SwarmNode, a control
// loop (100 Hz, --loop-hz) that publishes rules, its estimate and its state
// (every 0.2 s), takes what the others publish, and prints one JSON line
// per event on stdout (flushed), CLOCK_MONOTONIC seconds in "t":
//   {"event":"ready","robot":R,"t":...}
//   {"event":"joined"|"left","robot":R,"member":M,"t":...}
//   {"event":"publishing","robot":R,"members":M,"t":...}  (first rule due, --rules K > 0)
//   {"event":"published_all","robot":R,"published":P,"attempted":A,"t":...}  (K attempted)
//   {"event":"rule","robot":R,"origin":O,"sequence":S,"latency_us":L,"t":...}   (--print-rules)
//   {"event":"summary","robot":R,"rules_by_origin":{...},"members":[...],...}
// The summary also has the node's rejection counters by kind, keyed by the
// validators' describe() text ("rules_rejected_by_kind",
// "estimates_rejected_by_kind", "states_rejected_by_kind"; every kind, zero
// or not), and "estimates_received" and "states_received" (accepted samples).
// The rule's latency is its receipt in this control loop (take_rule) minus
// the publisher's stamp taken just before publish_rule, which the rule
// carries in policy_parameters[0] (CLOCK_MONOTONIC s; one host only); it
// includes up to one loop period of this robot. --latency-out FILE writes
// every received rule's origin, sequence, latency and receipt time as CSV
// at exit instead of one stdout line each (kept in memory meanwhile).
// Rules start --start-delay-ms after start-up, or, with --wait-members N,
// that long after this robot first sees N other members. A rule due while
// the loop was late is published in that loop (a burst); a full outgoing
// queue skips it (counted in "attempted", not in "published").
// Every rule's prediction is --rule-prediction (default 100; a value to look
// for in packet captures). --security DIR turns DDS Security on with the identity folder DIR
// (scripts/make-swarm-security.sh); --listen-only makes a listener (no
// writers, no member).
// Runs until --run-s passes or SIGTERM/SIGINT; exit 0, 1 if the node cannot
// be created (the reason on stderr), or 2 on bad flags.
#include <array>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "navigation_rule.hpp"
#include "swarm/transport/swarm_node.hpp"

namespace {

std::atomic<bool> stop_requested{false};

void on_signal(int /*signal*/) {
  stop_requested.store(true);
}

// {"<describe(kind)>":count,...} for every rejection kind (index 0 is "accepted").
template <typename Rejection, std::size_t N>
void print_rejections(const char* name, const std::array<std::uint64_t, N>& counts) {
  std::printf(",\"%s\":{", name);
  for (std::size_t kind = 1; kind < N; ++kind) {
    const std::string_view text = swarm::transport::describe(static_cast<Rejection>(kind));
    std::printf("%s\"%.*s\":%llu", kind == 1 ? "" : ",", static_cast<int>(text.size()), text.data(),
                static_cast<unsigned long long>(counts[kind]));
  }
  std::printf("}");
}

double monotonic_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

int usage(const char* problem) {
  std::fprintf(
      stderr,
      "swarm_test_robot: %s\n"
      "usage: swarm_test_robot --robot N --domain D --profiles FILE [--partition P]\n"
      "  [--participant-profile NAME] [--discovery-server ADDR:PORT] [--rules K]\n"
      "  [--rule-period-ms M] [--start-delay-ms M] [--wait-members N] [--run-s S]\n"
      "  [--loop-hz H] [--print-rules] [--latency-out FILE] [--security DIR] [--listen-only]\n"
      "  [--rule-prediction P]\n",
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
  double rule_prediction = 100.0;
  double start_delay_s = 0.0;
  double run_s = 10.0;
  bool print_rules = false;
  double loop_hz = 100.0;
  std::size_t wait_members = 0;
  std::string latency_out;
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
    } else if (flag == "--wait-members" && has_value) {
      wait_members = std::strtoul(argv[++i], nullptr, 10);
    } else if (flag == "--loop-hz" && has_value) {
      loop_hz = std::strtod(argv[++i], nullptr);
    } else if (flag == "--latency-out" && has_value) {
      latency_out = value();
    } else if (flag == "--rule-prediction" && has_value) {
      rule_prediction = std::strtod(argv[++i], nullptr);
    } else if (flag == "--security" && has_value) {
      config.security = swarm::transport::security_files_in(value());
    } else if (flag == "--listen-only") {
      config.listen_only = true;
    } else if (flag == "--print-rules") {
      print_rules = true;
    } else {
      return usage(("unknown or incomplete flag " + flag).c_str());
    }
  }
  if (config.robot_id == 0)
    return usage("--robot must be 1..65535");
  if (!(loop_hz >= 1.0 && loop_hz <= 10000.0))
    return usage("--loop-hz must be 1..10000");
  if (!(rule_period_s > 0.0))
    return usage("--rule-period-ms must be positive");
  if (wait_members > swarm::transport::kMaxSwarmMembers)
    return usage("--wait-members must be 0..64");
  std::FILE* latency_file = nullptr;
  if (!latency_out.empty()) {
    latency_file = std::fopen(latency_out.c_str(), "w");
    if (latency_file == nullptr)
      return usage(("cannot write --latency-out " + latency_out).c_str());
  }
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

  struct Receipt {
    std::uint16_t origin;
    std::uint64_t sequence;
    double latency_s;
    double received;
  };
  std::vector<Receipt> receipts;
  if (latency_file != nullptr)
    receipts.reserve(1U << 20U);  // grows beyond that (a test tool)
  std::map<unsigned, long> rules_by_origin;
  swarm::transport::MembershipSnapshot known;
  const double start = monotonic_seconds();
  bool rules_scheduled = wait_members == 0;
  double next_rule = start + start_delay_s;
  double next_estimate = start;
  long published = 0;
  long attempted = 0;
  bool announced_publishing = false;
  long long loop_overruns = 0;
  const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(1.0 / loop_hz));
  auto wake = std::chrono::steady_clock::now();
  while (!stop_requested.load() && monotonic_seconds() - start < run_s) {
    const double now = monotonic_seconds();
    if (!rules_scheduled && node.members().count >= wait_members) {
      rules_scheduled = true;
      next_rule = now + start_delay_s;
    }
    if (rules_scheduled && !announced_publishing && attempted < rules_to_publish &&
        now >= next_rule) {
      announced_publishing = true;
      std::printf("{\"event\":\"publishing\",\"robot\":%u,\"members\":%zu,\"t\":%.6f}\n", robot,
                  node.members().count, now);
    }
    while (rules_scheduled && attempted < rules_to_publish && now >= next_rule) {
      // Another condition each time; the publisher's stamp in the policy.
      swarm::core::SharedRule rule = swarm::testing::navigation_rule(
          static_cast<std::uint16_t>(published % 7), rule_prediction);
      rule.condition_care[0] = static_cast<std::uint64_t>(published) & 0x3fffffU;
      rule.condition_value[0] = rule.condition_care[0] & 0x155555U;
      rule.policy_parameter_count = 1;
      rule.policy_parameters[0] = monotonic_seconds();
      if (node.publish_rule(rule))
        ++published;
      ++attempted;
      next_rule += rule_period_s;
      if (attempted == rules_to_publish) {
        std::printf(
            "{\"event\":\"published_all\",\"robot\":%u,\"published\":%ld,\"attempted\":%ld,"
            "\"t\":%.6f}\n",
            robot, published, attempted, monotonic_seconds());
      }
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
      if (latency_file != nullptr) {
        const double received = monotonic_seconds();
        receipts.push_back({rule.origin_robot, rule.sequence_number,
                            received - rule.policy_parameters[0], received});
      }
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
    if (std::chrono::steady_clock::now() > wake)
      ++loop_overruns;  // this loop ran past its deadline: the next one starts late
    std::this_thread::sleep_until(wake);
  }
  if (latency_file != nullptr) {
    std::fprintf(latency_file, "origin,sequence,latency_us,t\n");
    for (const Receipt& receipt : receipts) {
      std::fprintf(latency_file, "%u,%llu,%.1f,%.6f\n", static_cast<unsigned>(receipt.origin),
                   static_cast<unsigned long long>(receipt.sequence), receipt.latency_s * 1e6,
                   receipt.received);
    }
    std::fclose(latency_file);
  }
  const auto counters = node.counters();
  std::printf(R"({"event":"summary","robot":%u,"published":%ld,"rules_by_origin":{)", robot,
              published);
  bool first = true;
  for (const auto& [origin, count] : rules_by_origin) {
    std::printf("%s\"%u\":%ld", first ? "" : ",", origin, count);
    first = false;
  }
  std::printf("},\"members\":[");
  for (std::size_t i = 0; i < known.count; ++i)
    std::printf("%s%u", i == 0 ? "" : ",", static_cast<unsigned>(known.robots[i]));
  std::printf("]");
  print_rejections<swarm::transport::RuleRejection>("rules_rejected_by_kind",
                                                    counters.rules_rejected);
  print_rejections<swarm::transport::SampleRejection>("estimates_rejected_by_kind",
                                                      counters.estimates_rejected);
  print_rejections<swarm::transport::SampleRejection>("states_rejected_by_kind",
                                                      counters.states_rejected);
  std::printf(R"(,"estimates_received":%llu,"states_received":%llu)",
              static_cast<unsigned long long>(counters.estimates_received),
              static_cast<unsigned long long>(counters.states_received));
  std::printf(
      ",\"rules_published\":%llu,\"rules_received\":%llu,\"rules_rejected\":%llu,"
      "\"rules_dropped_incoming\":%llu,\"rules_dropped_outgoing\":%llu,\"rules_attempted\":%ld,"
      "\"write_failures\":%llu,\"rule_write_retries\":%llu,\"loop_hz\":%.1f,\"loop_overruns\":%lld,"
      "\"t\":%.6f}\n",
      static_cast<unsigned long long>(counters.rules_published),
      static_cast<unsigned long long>(counters.rules_received),
      static_cast<unsigned long long>(counters.rules_rejected_total()),
      static_cast<unsigned long long>(counters.rules_dropped_incoming),
      static_cast<unsigned long long>(counters.rules_dropped_outgoing), attempted,
      static_cast<unsigned long long>(counters.write_failures),
      static_cast<unsigned long long>(counters.rule_write_retries), loop_hz, loop_overruns,
      monotonic_seconds());
  std::fflush(stdout);
  return 0;
}
