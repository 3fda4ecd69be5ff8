// Loop timing: the latency histogram, the absolute-deadline wake-up and the
// real-time set-up of the control thread (see loop_timing.hpp).
#include "swarm/firmware_app/loop_timing.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>
#include <string>

namespace swarm::firmware_app {

namespace {

constexpr std::int64_t kNsPerUs = 1'000;
constexpr std::int64_t kFineWidthNs = kNsPerUs;          // 1 us
constexpr std::int64_t kCoarseWidthNs = 100 * kNsPerUs;  // 100 us
constexpr std::int64_t kFineEndNs = 1'000'000;           // 1 ms
constexpr std::int64_t kCoarseEndNs = 100'000'000;       // 100 ms
constexpr std::int64_t kNsPerSecond = 1'000'000'000;
constexpr std::size_t kOverflowBin = LatencyHistogram::kBins - 1;
// Above this CPU index the affinity request is refused without asking the
// kernel (CPU_ALLOC would size a mask for it).
constexpr int kHighestCpuIndexAsked = 65'535;

static_assert(kFineEndNs / kFineWidthNs == LatencyHistogram::kFineBins);
static_assert((kCoarseEndNs - kFineEndNs) / kCoarseWidthNs == LatencyHistogram::kCoarseBins);

timespec to_timespec(std::int64_t ns) noexcept {
  timespec t{};
  t.tv_sec = static_cast<time_t>(ns / kNsPerSecond);
  t.tv_nsec = static_cast<long>(ns % kNsPerSecond);
  return t;
}

// "EPERM, Operation not permitted".
std::string error_text(int error) {
  const char* name = strerrorname_np(error);
  const char* description = strerrordesc_np(error);
  std::string text = name != nullptr ? name : "error " + std::to_string(error);
  if (description != nullptr)
    text += std::string(", ") + description;
  return text;
}

void add_warning(RealtimeOutcome& outcome, const std::string& line) {
  outcome.warnings += line;
  outcome.warnings += '\n';
}

// The CPUs in the calling thread's affinity mask, "0-3,6" style.
std::string allowed_cpus_of_this_thread() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof(set), &set) != 0)
    return "unknown";
  constexpr auto kCpus = static_cast<std::size_t>(CPU_SETSIZE);
  std::string list;
  std::size_t cpu = 0;
  while (cpu < kCpus) {
    if (!CPU_ISSET(cpu, &set)) {
      ++cpu;
      continue;
    }
    std::size_t last = cpu;
    while (last + 1 < kCpus && CPU_ISSET(last + 1, &set))
      ++last;
    if (!list.empty())
      list += ',';
    list += std::to_string(cpu);
    if (last > cpu)
      list += '-' + std::to_string(last);
    cpu = last + 1;
  }
  return list.empty() ? "none" : list;
}

int pin_this_thread(int cpu) {
  if (cpu > kHighestCpuIndexAsked)
    return EINVAL;
  const auto cpus = static_cast<std::size_t>(cpu) + 1;
  cpu_set_t* set = CPU_ALLOC(cpus);
  if (set == nullptr)
    return ENOMEM;
  const std::size_t size = CPU_ALLOC_SIZE(cpus);
  CPU_ZERO_S(size, set);
  CPU_SET_S(static_cast<std::size_t>(cpu), size, set);
  const int error = pthread_setaffinity_np(pthread_self(), size, set);
  CPU_FREE(set);
  return error;
}

}  // namespace

// ---------------------------------------------------------------- histogram

std::size_t LatencyHistogram::bin_of(std::int64_t latency_ns) noexcept {
  if (latency_ns < kFineEndNs)
    return latency_ns <= 0 ? 0 : static_cast<std::size_t>(latency_ns / kFineWidthNs);
  if (latency_ns < kCoarseEndNs)
    return kFineBins + static_cast<std::size_t>((latency_ns - kFineEndNs) / kCoarseWidthNs);
  return kOverflowBin;
}

std::int64_t LatencyHistogram::bin_lower_ns(std::size_t b) noexcept {
  if (b < kFineBins)
    return static_cast<std::int64_t>(b) * kFineWidthNs;
  if (b < kOverflowBin)
    return kFineEndNs + static_cast<std::int64_t>(b - kFineBins) * kCoarseWidthNs;
  return kCoarseEndNs;
}

void LatencyHistogram::record(std::int64_t latency_ns) noexcept {
  const std::int64_t value = std::max<std::int64_t>(latency_ns, 0);
  ++bins_[bin_of(value)];
  if (count_ == 0) {
    min_ns_ = value;
    max_ns_ = value;
  } else {
    min_ns_ = std::min(min_ns_, value);
    max_ns_ = std::max(max_ns_, value);
  }
  ++count_;
  sum_ns_ += static_cast<double>(value);
}

void LatencyHistogram::clear() noexcept {
  bins_.fill(0);
  count_ = 0;
  sum_ns_ = 0.0;
  max_ns_ = 0;
  min_ns_ = 0;
}

double LatencyHistogram::mean_ns() const noexcept {
  return count_ == 0 ? 0.0 : sum_ns_ / static_cast<double>(count_);
}

std::int64_t LatencyHistogram::quantile_ns(double q) const noexcept {
  if (count_ == 0)
    return 0;
  // rank = ceil(q * count) in [1, count]. q * count can land a rounding
  // error above a whole number (0.07 * 100 = 7.000000000000001), which would
  // move the rank one up, so a whole number within that error counts as one.
  const auto n = static_cast<double>(count_);
  const double wanted = std::clamp(q, 0.0, 1.0) * n;  // NaN: 0 (lowest bin)
  double rank = std::floor(wanted);
  if (wanted - rank > 1e-9 * std::max(1.0, wanted))
    rank += 1.0;
  const std::uint64_t target =
      std::clamp<std::uint64_t>(static_cast<std::uint64_t>(rank), 1, count_);
  std::uint64_t cumulative = 0;
  for (std::size_t b = 0; b < kBins; ++b) {
    cumulative += bins_[b];
    if (cumulative >= target)
      return b == kOverflowBin ? max_ns_ : bin_lower_ns(b + 1);
  }
  return max_ns_;  // not reached: the bins sum to count_
}

// ---------------------------------------------------------------- wake-up

std::int64_t monotonic_now_ns() noexcept {
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);
  return static_cast<std::int64_t>(now.tv_sec) * kNsPerSecond + now.tv_nsec;
}

PeriodicWakeup::PeriodicWakeup(std::int64_t period_ns, std::int64_t start_ns) noexcept
    : period_ns_(std::max<std::int64_t>(period_ns, 1)), next_ns_(start_ns + period_ns_) {}

std::int64_t PeriodicWakeup::wait() noexcept {
  const std::int64_t deadline = next_ns_;
  if (deadline > 0) {
    const timespec when = to_timespec(deadline);
    // clock_nanosleep returns the error number; EINTR (a signal handler
    // ran) sleeps again towards the same absolute deadline.
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &when, nullptr) == EINTR) {
    }
  }
  const std::int64_t woke = monotonic_now_ns();
  next_ns_ = deadline + period_ns_;
  return std::max<std::int64_t>(woke - deadline, 0);
}

void PeriodicWakeup::step_done(std::int64_t now_ns) noexcept {
  if (now_ns < next_ns_)
    return;
  ++overruns_;
  const std::int64_t passed = (now_ns - next_ns_) / period_ns_ + 1;
  skipped_ += static_cast<std::uint64_t>(passed);
  next_ns_ += passed * period_ns_;
}

// ---------------------------------------------------------------- real time

void note_memory_lock(int error, RealtimeOutcome& outcome) {
  outcome.memory_locked = error == 0;
  if (error == 0)
    return;
  std::string line = "mlockall(MCL_CURRENT | MCL_FUTURE) failed (" + error_text(error) +
                     "): memory stays pageable, so page faults can delay the loop";
  if (error == EPERM || error == ENOMEM)
    line +=
        "; grant CAP_IPC_LOCK (run as root, or setcap cap_ipc_lock+ep on the program) or raise "
        "RLIMIT_MEMLOCK (ulimit -l unlimited; 'memlock' in /etc/security/limits.conf; "
        "LimitMEMLOCK=infinity in a systemd unit)";
  add_warning(outcome, line);
}

void note_fifo(int error, int priority, RealtimeOutcome& outcome) {
  outcome.fifo = error == 0;
  outcome.fifo_priority = error == 0 ? priority : 0;
  if (error == 0)
    return;
  const std::string prio = std::to_string(priority);
  std::string line = "SCHED_FIFO priority " + prio + " refused (" + error_text(error) +
                     "): the thread falls back to SCHED_OTHER";
  if (error == EPERM)
    line +=
        "; grant CAP_SYS_NICE (run as root, or setcap cap_sys_nice+ep on the program) or "
        "raise RLIMIT_RTPRIO to " +
        prio + " or more (ulimit -r " + prio + "; 'rtprio' in /etc/security/limits.conf; " +
        "LimitRTPRIO=" + prio +
        " in a systemd unit); in a container or cgroup, real-time runtime must be granted "
        "too (cpu.rt_runtime_us, docker --cap-add=SYS_NICE)";
  add_warning(outcome, line);
}

void note_affinity(int error, int cpu, const std::string& allowed_cpus, RealtimeOutcome& outcome) {
  outcome.pinned = error == 0;
  outcome.cpu = error == 0 ? cpu : -1;
  if (error == 0)
    return;
  std::string line = "pinning to CPU " + std::to_string(cpu) + " failed (" + error_text(error) +
                     "): the thread keeps its affinity";
  if (error == EINVAL)
    line = "CPU " + std::to_string(cpu) +
           " does not exist or is not allowed (allowed: " + allowed_cpus +
           "): the thread keeps its affinity";
  add_warning(outcome, line);
}

int clamp_fifo_priority(int requested, int lowest, int highest, RealtimeOutcome& outcome) {
  const int used = std::clamp(requested, lowest, std::max(lowest, highest));
  if (used != requested)
    add_warning(outcome, "SCHED_FIFO priority " + std::to_string(requested) + " is outside " +
                             std::to_string(lowest) + ".." + std::to_string(highest) + ": using " +
                             std::to_string(used));
  return used;
}

void lock_process_memory(bool wanted, RealtimeOutcome& outcome) {
  if (!wanted) {
    outcome.memory_locked = false;
    return;
  }
  const int error = mlockall(MCL_CURRENT | MCL_FUTURE) == 0 ? 0 : errno;
  note_memory_lock(error, outcome);
}

void apply_thread_realtime(const RealtimeRequest& request, RealtimeOutcome& outcome) {
  if (request.fifo_priority != 0) {
    const int priority =
        clamp_fifo_priority(request.fifo_priority, sched_get_priority_min(SCHED_FIFO),
                            sched_get_priority_max(SCHED_FIFO), outcome);
    sched_param param{};
    param.sched_priority = priority;
    note_fifo(pthread_setschedparam(pthread_self(), SCHED_FIFO, &param), priority, outcome);
  }
  if (request.cpu >= 0) {
    const int error = pin_this_thread(request.cpu);
    note_affinity(error, request.cpu, error == 0 ? std::string() : allowed_cpus_of_this_thread(),
                  outcome);
  }
}

}  // namespace swarm::firmware_app
