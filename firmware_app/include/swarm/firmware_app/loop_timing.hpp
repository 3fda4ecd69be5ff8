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
// A negative latency counts as 0 (in the bins, the mean, min and max).
// record() is O(1), noexcept and allocation-free.
class LatencyHistogram {
 public:
  static constexpr std::size_t kFineBins = 1000;                     // [0, 1 ms) by 1 us
  static constexpr std::size_t kCoarseBins = 990;                    // [1 ms, 100 ms) by 100 us
  static constexpr std::size_t kBins = kFineBins + kCoarseBins + 1;  // + overflow

  void record(std::int64_t latency_ns) noexcept;
  void clear() noexcept;

  [[nodiscard]] std::uint64_t count() const noexcept { return count_; }
  [[nodiscard]] std::int64_t max_ns() const noexcept { return max_ns_; }
  [[nodiscard]] std::int64_t min_ns() const noexcept { return min_ns_; }
  [[nodiscard]] double mean_ns() const noexcept;
  // The upper edge of the first bin where the cumulative count reaches
  // ceil(q * count()), in ns; max_ns() for the overflow bin; 0 when empty.
  // q is clamped to (0, 1]: q <= 0 gives the lowest occupied bin.
  [[nodiscard]] std::int64_t quantile_ns(double q) const noexcept;
  [[nodiscard]] const std::array<std::uint64_t, kBins>& bins() const noexcept { return bins_; }
  // The lower edge of bin b, ns (b >= kBins: the overflow bin's).
  static std::int64_t bin_lower_ns(std::size_t b) noexcept;
  // The bin that holds a latency of latency_ns (negative: bin 0).
  static std::size_t bin_of(std::int64_t latency_ns) noexcept;

 private:
  std::array<std::uint64_t, kBins> bins_{};
  std::uint64_t count_ = 0;
  double sum_ns_ = 0.0;
  std::int64_t max_ns_ = 0;
  std::int64_t min_ns_ = 0;
};

std::int64_t monotonic_now_ns() noexcept;

// Wakes at start + k * period (k = 1, 2, ...) on CLOCK_MONOTONIC, absolute
// deadlines (no drift). A step that ends after its next deadline is an
// overrun: the missed deadlines are skipped (counted), never run back to
// back. Use: wait(); step; step_done(monotonic_now_ns()); repeat.
class PeriodicWakeup {
 public:
  // period_ns < 1 is taken as 1.
  PeriodicWakeup(std::int64_t period_ns, std::int64_t start_ns) noexcept;
  // Sleeps until the next deadline (restarting after signals) and moves the
  // next deadline one period on; returns the wake-up latency (actual wake
  // time minus the deadline, ns, >= 0).
  std::int64_t wait() noexcept;
  // Call after the step: when now_ns >= the next deadline, counts one overrun
  // and moves the next deadline to the first start + k * period after now_ns,
  // counting every deadline passed over as skipped.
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

// The decisions of the two functions above from the system's answers (an
// error number, 0 for success), kept pure so that every fall-back path is
// testable with or without privileges. Each sets its fields of the outcome
// and appends one warning line when the request was not granted.
void note_memory_lock(int error, RealtimeOutcome& outcome);
// priority: the one asked for the system call (after clamping).
void note_fifo(int error, int priority, RealtimeOutcome& outcome);
// allowed_cpus: the CPUs the calling thread may use, "0-1" style (named in the
// warning).
void note_affinity(int error, int cpu, const std::string& allowed_cpus, RealtimeOutcome& outcome);
// The SCHED_FIFO priority used for a request: clamped to [lowest, highest]
// (sched_get_priority_min/max), with a warning line when it had to move.
int clamp_fifo_priority(int requested, int lowest, int highest, RealtimeOutcome& outcome);

}  // namespace swarm::firmware_app
