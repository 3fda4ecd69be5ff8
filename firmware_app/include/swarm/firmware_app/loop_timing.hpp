// Timing of the control loop: a fixed-bin latency histogram (no allocation,
// percentiles to the bin), the periodic wake-up on absolute deadlines
// (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME)) with overrun counting,
// and the real-time set-up of the control thread (mlockall, SCHED_FIFO,
// CPU affinity) with a clear warning and a fall-back when not permitted.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

namespace swarm::firmware_app {

// Latencies in nanoseconds in fixed bins: 1 us wide up to 1 ms, then 100 us
// wide up to 100 ms, plus one overflow bin; the exact maximum is kept too.
// record() is O(1), noexcept and allocation-free.
class LatencyHistogram {
 public:
  static constexpr std::size_t kFineBins = 1000;    // [0, 1 ms) by 1 us
  static constexpr std::size_t kCoarseBins = 990;   // [1 ms, 100 ms) by 100 us
  static constexpr std::size_t kBins = kFineBins + kCoarseBins + 1;  // + overflow

  void record(std::int64_t latency_ns) noexcept;
  void clear() noexcept;

  [[nodiscard]] std::uint64_t count() const noexcept { return count_; }
  [[nodiscard]] std::int64_t max_ns() const noexcept { return max_ns_; }
  [[nodiscard]] std::int64_t min_ns() const noexcept { return min_ns_; }
  [[nodiscard]] double mean_ns() const noexcept;
  // The upper edge of the bin holding the q-quantile (0 < q <= 1), in ns;
  // max_ns() for the overflow bin; 0 when empty.
  [[nodiscard]] std::int64_t quantile_ns(double q) const noexcept;
  [[nodiscard]] const std::array<std::uint64_t, kBins>& bins() const noexcept { return bins_; }
  // The lower edge of bin b, ns.
  static std::int64_t bin_lower_ns(std::size_t b) noexcept;

 private:
  std::array<std::uint64_t, kBins> bins_{};
  std::uint64_t count_ = 0;
  double sum_ns_ = 0.0;
  std::int64_t max_ns_ = 0;
  std::int64_t min_ns_ = 0;
};

std::int64_t monotonic_now_ns() noexcept;

// Wakes at start + k * period on CLOCK_MONOTONIC, absolute deadlines (no
// drift). A step that ends after its next deadline is an overrun: the
// missed deadlines are skipped (counted), never run back to back.
class PeriodicWakeup {
 public:
  PeriodicWakeup(std::int64_t period_ns, std::int64_t start_ns) noexcept;
  // Sleeps until the next deadline; returns the wake-up latency (actual
  // wake time minus the deadline, ns, >= 0).
  std::int64_t wait() noexcept;
  // Call after the step: counts an overrun (and skips deadlines) when the
  // step ran past the next deadline.
  void step_done(std::int64_t now_ns) noexcept;
  [[nodiscard]] std::uint64_t overruns() const noexcept { return overruns_; }
  [[nodiscard]] std::uint64_t skipped_deadlines() const noexcept { return skipped_; }
  [[nodiscard]] std::int64_t next_deadline_ns() const noexcept { return next_ns_; }
  [[nodiscard]] std::int64_t period_ns() const noexcept { return period_ns_; }

 private:
  std::int64_t period_ns_;
  std::int64_t next_ns_;
  std::uint64_t overruns_ = 0;
  std::uint64_t skipped_ = 0;
};

struct RealtimeRequest {
  bool lock_memory = true;
  int fifo_priority = 0;  // 0: leave the scheduling policy
  int cpu = -1;           // -1: no affinity
};

struct RealtimeOutcome {
  bool memory_locked = false;
  bool fifo = false;
  int fifo_priority = 0;
  bool pinned = false;
  int cpu = -1;
  std::string warnings;  // one line per thing that was asked for and not granted
};

// mlockall for the process (call once, from the main thread, after
// start-up allocation; MCL_CURRENT | MCL_FUTURE).
void lock_process_memory(bool wanted, RealtimeOutcome& outcome);
// SCHED_FIFO and affinity for the calling thread (call on the control thread
// before its first step). Falls back to what is permitted and says why.
void apply_thread_realtime(const RealtimeRequest& request, RealtimeOutcome& outcome);

}  // namespace swarm::firmware_app
