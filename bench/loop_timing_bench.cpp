// Control-loop timing benchmark: one thread wakes on absolute deadlines with
// the firmware's PeriodicWakeup at --rate-hz for --seconds, runs a synthetic
// step of --step-us busy work, and records the wake-up latency (wake time
// minus deadline) in the firmware's LatencyHistogram. Memory is locked and
// the thread gets SCHED_FIFO / a CPU as the firmware would ask for them
// (warnings on stderr and in the result when refused). Prints one JSON line:
// latency p50/p99/p99.9/max/mean/min in us, overruns, skipped deadlines and
// steps. scripts/bench_loop_timing.sh runs it next to cyclictest, which is
// the machine's floor in the same session.
//
//   loop_timing_bench [--rate-hz HZ] [--seconds S] [--fifo PRIORITY] [--cpu N]
//                     [--step-us US] [--no-mlock]
//     defaults: 1000 Hz, 10 s, SCHED_OTHER, no pinning, step 0 us, mlockall
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "swarm/firmware_app/loop_timing.hpp"

namespace {

using swarm::firmware_app::apply_thread_realtime;
using swarm::firmware_app::LatencyHistogram;
using swarm::firmware_app::lock_process_memory;
using swarm::firmware_app::monotonic_now_ns;
using swarm::firmware_app::PeriodicWakeup;
using swarm::firmware_app::RealtimeOutcome;
using swarm::firmware_app::RealtimeRequest;

struct Options {
  double rate_hz = 1000.0;
  double seconds = 10.0;
  int fifo_priority = 0;
  int cpu = -1;
  double step_us = 0.0;
  bool no_mlock = false;
};

// What the loop thread leaves behind; sized before the thread starts.
struct LoopResult {
  LatencyHistogram latency;
  std::uint64_t steps = 0;
  std::uint64_t overruns = 0;
  std::uint64_t skipped_deadlines = 0;
  std::int64_t elapsed_ns = 0;
  std::int64_t worst_latency_ns = -1;
  std::int64_t worst_at_ns = 0;  // its deadline, from the start
};

void run_loop(const Options& options, const RealtimeRequest& request, RealtimeOutcome& outcome,
              LoopResult& result) {
  apply_thread_realtime(request, outcome);
  const auto period_ns = static_cast<std::int64_t>(std::llround(1e9 / options.rate_hz));
  const auto step_ns = static_cast<std::int64_t>(std::llround(options.step_us * 1e3));
  const auto run_ns = static_cast<std::int64_t>(std::llround(options.seconds * 1e9));
  // Nothing below allocates, does I/O or takes a lock: as the control loop.
  const std::int64_t start = monotonic_now_ns();
  const std::int64_t end = start + run_ns;
  PeriodicWakeup wakeup(period_ns, start);
  while (wakeup.next_deadline_ns() <= end) {
    const std::int64_t deadline = wakeup.next_deadline_ns();
    const std::int64_t latency = wakeup.wait();
    result.latency.record(latency);
    if (latency > result.worst_latency_ns) {
      result.worst_latency_ns = latency;
      result.worst_at_ns = deadline - start;
    }
    // The synthetic step: busy until step_ns after the deadline's wake-up.
    const std::int64_t step_end = monotonic_now_ns() + step_ns;
    std::int64_t now = monotonic_now_ns();
    while (now < step_end)
      now = monotonic_now_ns();
    wakeup.step_done(now);
    ++result.steps;
  }
  result.elapsed_ns = monotonic_now_ns() - start;
  result.overruns = wakeup.overruns();
  result.skipped_deadlines = wakeup.skipped_deadlines();
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
    if (!line.empty())
      lines.push_back(line);
  return lines;
}

double us(std::int64_t ns) {
  return static_cast<double>(ns) / 1e3;
}

}  // namespace

int main(int argc, char** argv) {
  Options options;
  CLI::App app{"loop_timing_bench: wake-up latency of the firmware's periodic control loop"};
  app.add_option("--rate-hz", options.rate_hz, "loop rate")
      ->check(CLI::Range(0.1, 100000.0))
      ->capture_default_str();
  app.add_option("--seconds", options.seconds, "run time")
      ->check(CLI::Range(0.01, 86400.0))
      ->capture_default_str();
  app.add_option("--fifo", options.fifo_priority,
                 "SCHED_FIFO priority of the loop thread (0: SCHED_OTHER)")
      ->check(CLI::Range(0, 99))
      ->capture_default_str();
  app.add_option("--cpu", options.cpu, "pin the loop thread to this CPU (-1: no pinning)")
      ->check(CLI::Range(-1, 65535))
      ->capture_default_str();
  app.add_option("--step-us", options.step_us, "busy work per step, us")
      ->check(CLI::Range(0.0, 1e7))
      ->capture_default_str();
  app.add_flag("--no-mlock", options.no_mlock, "do not lock the process's memory");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "loop_timing_bench: %s\n", e.what());
    return 2;
  }

  RealtimeRequest request;
  request.lock_memory = !options.no_mlock;
  request.fifo_priority = options.fifo_priority;
  request.cpu = options.cpu;
  RealtimeOutcome outcome;
  auto result = std::make_unique<LoopResult>();  // 16 KB of bins: not on a stack
  lock_process_memory(request.lock_memory, outcome);
  std::thread loop(run_loop, std::cref(options), std::cref(request), std::ref(outcome),
                   std::ref(*result));
  loop.join();

  const LatencyHistogram& h = result->latency;
  nlohmann::json out;
  out["tool"] = "loop_timing_bench";
  out["rate_hz"] = options.rate_hz;
  out["seconds"] = options.seconds;
  out["step_us"] = options.step_us;
  out["policy"] = outcome.fifo ? "SCHED_FIFO" : "SCHED_OTHER";
  out["fifo_priority"] = outcome.fifo_priority;
  out["fifo_requested"] = options.fifo_priority;
  out["cpu"] = outcome.cpu;
  out["memory_locked"] = outcome.memory_locked;
  out["steps"] = result->steps;
  out["overruns"] = result->overruns;
  out["skipped_deadlines"] = result->skipped_deadlines;
  out["elapsed_s"] = static_cast<double>(result->elapsed_ns) / 1e9;
  out["max_at_s"] = static_cast<double>(result->worst_at_ns) / 1e9;
  out["latency_us"] = {
      {"min", us(h.min_ns())},          {"p50", us(h.quantile_ns(0.50))},
      {"p99", us(h.quantile_ns(0.99))}, {"p999", us(h.quantile_ns(0.999))},
      {"max", us(h.max_ns())},          {"mean", std::round(h.mean_ns()) / 1e3},
  };
  out["quantiles_are"] = "upper edge of the histogram bin (1 us wide below 1 ms)";
  out["warnings"] = lines_of(outcome.warnings);
  for (const auto& line : lines_of(outcome.warnings))
    std::fprintf(stderr, "loop_timing_bench: warning: %s\n", line.c_str());
  std::printf("%s\n", out.dump().c_str());
  return 0;
}
