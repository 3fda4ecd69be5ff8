#include "swarm/firmware_app/loop_report.hpp"

#include <cstdio>
#include <nlohmann/json.hpp>

namespace swarm::firmware_app {
namespace {

double us(std::int64_t ns) {
  return static_cast<double>(ns) * 1e-3;
}

nlohmann::json histogram_json(const LatencyHistogram& h) {
  return {{"count", h.count()},
          {"p50_us", us(h.quantile_ns(0.50))},
          {"p99_us", us(h.quantile_ns(0.99))},
          {"p999_us", us(h.quantile_ns(0.999))},
          {"max_us", us(h.max_ns())},
          {"min_us", us(h.min_ns())},
          {"mean_us", h.mean_ns() * 1e-3}};
}

const char* status_name(LoopStatus status) {
  switch (status) {
    case LoopStatus::kIdle:
      return "idle";
    case LoopStatus::kDriving:
      return "driving";
    case LoopStatus::kAtGoal:
      return "at_goal";
    case LoopStatus::kSafeStop:
      return "safe_stop";
    case LoopStatus::kFault:
      return "fault";
  }
  return "unknown";
}

}  // namespace

std::string loop_statistics_json(const ControlLoop& loop, const RunFacts& facts) {
  const LoopCounters& c = loop.counters();
  nlohmann::json faults = nlohmann::json::object();
  for (std::size_t bit = 0; bit < kFaultKinds; ++bit)
    faults[fault_name(bit)] = c.fault_steps[bit];
  const auto& learner = loop.controller().navigator().learner();
  const core::XcsCounters learned = learner.counters();
  const auto& decode = loop.sensors().counters();
  nlohmann::json j = {
      {"run_seconds", facts.run_seconds},
      {"startup_to_first_step_s", facts.startup_to_first_step_s},
      {"steps", c.steps},
      {"overruns", loop.overruns()},
      {"skipped_deadlines", loop.skipped_deadlines()},
      {"wakeup_latency", histogram_json(loop.wakeup_latency())},
      {"step_time", histogram_json(loop.step_time())},
      {"decisions", c.decisions},
      {"committed_motions", c.committed_motions},
      {"stall_recoveries", c.stall_recoveries},
      {"gated_decisions", c.gated_decisions},
      {"status", status_name(loop.status())},
      {"fault_steps", faults},
      {"fault_entries", c.fault_entries},
      {"resumes", c.resumes},
      {"safe_stop_steps", c.safe_stop_steps},
      {"episodes_finished", c.episodes_finished},
      {"episodes_interrupted", c.episodes_interrupted},
      {"goal_frames", c.goal_frames},
      {"frames_read", c.frames_read},
      {"frames_rejected", decode.rejected_total()},
      {"sync_frames", c.sync_frames},
      {"sync_missed", c.sync_missed},
      {"sync_timeouts", c.sync_timeouts},
      {"motor_frames", c.motor_frames},
      {"motor_write_failures", c.motor_write_failures},
      {"motor_clamped", loop.motor().counters().clamped},
      {"motor_rate_limited", loop.motor().counters().rate_limited},
      {"heartbeats", c.heartbeats},
      {"states_published", c.states_published},
      {"rules_published", loop.controller().rules_published()},
      {"rules_taken", loop.controller().rules_taken()},
      {"rules_over_bound", loop.controller().rules_over_bound()},
      {"learning_steps", learner.time()},
      {"macro_classifiers", learned.macro_classifiers},
      {"micro_classifiers", learned.micro_classifiers},
      {"population_loaded", facts.population_loaded},
      {"map_cells_loaded", facts.map_cells_loaded},
      {"saves", facts.saves},
      {"save_failures", facts.save_failures},
      {"skipped_saves", facts.skipped_saves},
      {"dds",
       {{"enabled", facts.dds},
        {"rules_written", facts.dds_rules_written},
        {"rules_received", facts.dds_rules_received},
        {"rules_rejected", facts.dds_rules_rejected},
        {"peers_unauthorized", facts.dds_peers_unauthorized},
        {"rules_lost_in_transit", facts.dds_rules_lost_in_transit},
        {"rules_dropped_incoming", facts.dds_rules_dropped_incoming},
        {"rules_dropped_outgoing", facts.dds_rules_dropped_outgoing},
        {"rules_incoming_peak", facts.dds_rules_incoming_peak},
        {"rules_outgoing_peak", facts.dds_rules_outgoing_peak},
        {"write_failures", facts.dds_write_failures},
        {"rule_write_retries", facts.dds_rule_write_retries},
        {"estimates_received", facts.dds_estimates_received},
        {"states_published", facts.dds_states_published},
        {"revocation_list_reloads", facts.dds_revocation_list_reloads},
        {"revocation_list_refusals", facts.dds_revocation_list_refusals},
        {"members", facts.dds_members}}},
      {"realtime",
       {{"memory_locked", facts.realtime.memory_locked},
        {"fifo", facts.realtime.fifo},
        {"fifo_priority", facts.realtime.fifo_priority},
        {"pinned", facts.realtime.pinned},
        {"cpu", facts.realtime.cpu},
        {"warnings", facts.realtime.warnings}}},
  };
  return j.dump(2) + "\n";
}

std::string loop_summary_text(const ControlLoop& loop, const RunFacts& facts) {
  const LoopCounters& c = loop.counters();
  const LatencyHistogram& w = loop.wakeup_latency();
  const LatencyHistogram& s = loop.step_time();
  char buffer[1024];
  std::string out;
  std::snprintf(buffer, sizeof buffer,
                "control loop: %llu steps in %.1f s, %llu overruns, %llu decisions, status %s\n",
                static_cast<unsigned long long>(c.steps), facts.run_seconds,
                static_cast<unsigned long long>(loop.overruns()),
                static_cast<unsigned long long>(c.decisions), status_name(loop.status()));
  out += buffer;
  std::snprintf(buffer, sizeof buffer,
                "  wake-up latency us: p50 %.1f  p99 %.1f  p99.9 %.1f  max %.1f\n"
                "  step time us:       p50 %.1f  p99 %.1f  p99.9 %.1f  max %.1f\n",
                us(w.quantile_ns(0.5)), us(w.quantile_ns(0.99)), us(w.quantile_ns(0.999)),
                us(w.max_ns()), us(s.quantile_ns(0.5)), us(s.quantile_ns(0.99)),
                us(s.quantile_ns(0.999)), us(s.max_ns()));
  out += buffer;
  std::snprintf(
      buffer, sizeof buffer, "  safety: %llu fault entries, %llu resumes, %llu safe-stop steps;",
      static_cast<unsigned long long>(c.fault_entries), static_cast<unsigned long long>(c.resumes),
      static_cast<unsigned long long>(c.safe_stop_steps));
  out += buffer;
  bool any = false;
  for (std::size_t bit = 0; bit < kFaultKinds; ++bit) {
    if (c.fault_steps[bit] == 0)
      continue;
    std::snprintf(buffer, sizeof buffer, " %s %llu", fault_name(bit),
                  static_cast<unsigned long long>(c.fault_steps[bit]));
    out += buffer;
    any = true;
  }
  out += any ? " (steps)\n" : " no faults\n";
  std::snprintf(buffer, sizeof buffer,
                "  CAN: %llu frames read, %llu motor frames (%llu failed), %llu SYNC\n"
                "  learning: %llu rules published, %llu taken, population %zu saved %llu times"
                " (%llu failed)\n",
                static_cast<unsigned long long>(c.frames_read),
                static_cast<unsigned long long>(c.motor_frames),
                static_cast<unsigned long long>(c.motor_write_failures),
                static_cast<unsigned long long>(c.sync_frames),
                static_cast<unsigned long long>(loop.controller().rules_published()),
                static_cast<unsigned long long>(loop.controller().rules_taken()),
                loop.controller().navigator().learner().counters().macro_classifiers,
                static_cast<unsigned long long>(facts.saves),
                static_cast<unsigned long long>(facts.save_failures));
  out += buffer;
  return out;
}

}  // namespace swarm::firmware_app
