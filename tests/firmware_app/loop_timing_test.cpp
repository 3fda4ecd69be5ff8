// Loop timing: histogram bins and quantiles exactly on synthetic values, the
// wake-up's absolute deadlines and overrun skipping, the real-time set-up's
// fall-backs (pure decisions, and for real in an unprivileged child), and
// no heap operation on the loop's path. No timing is asserted.
#include "swarm/firmware_app/loop_timing.hpp"

#include <gmock/gmock.h>
#include <grp.h>
#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <ctime>
#include <string>
#include <thread>

#include "allocation_counter.hpp"

#if defined(__SANITIZE_ADDRESS__)
#define SWARM_TEST_UNDER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define SWARM_TEST_UNDER_ASAN 1
#endif
#endif
#ifndef SWARM_TEST_UNDER_ASAN
#define SWARM_TEST_UNDER_ASAN 0
#endif

namespace swarm::firmware_app {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

constexpr std::int64_t kUs = 1'000;
constexpr std::int64_t kMs = 1'000'000;

// ------------------------------------------------------------- histogram

TEST(LatencyHistogram, BinEdgesAreOneMicrosecondThenHundredMicrosecondsThenOverflow) {
  using H = LatencyHistogram;
  EXPECT_EQ(H::bin_lower_ns(0), 0);
  EXPECT_EQ(H::bin_lower_ns(1), 1 * kUs);
  EXPECT_EQ(H::bin_lower_ns(999), 999 * kUs);
  EXPECT_EQ(H::bin_lower_ns(1000), 1 * kMs);
  EXPECT_EQ(H::bin_lower_ns(1001), 1 * kMs + 100 * kUs);
  EXPECT_EQ(H::bin_lower_ns(1989), 99 * kMs + 900 * kUs);
  EXPECT_EQ(H::bin_lower_ns(1990), 100 * kMs);
  EXPECT_EQ(H::bin_lower_ns(H::kBins + 7), 100 * kMs);

  EXPECT_EQ(H::bin_of(-5), 0u);
  EXPECT_EQ(H::bin_of(0), 0u);
  EXPECT_EQ(H::bin_of(999), 0u);
  EXPECT_EQ(H::bin_of(1000), 1u);
  EXPECT_EQ(H::bin_of(1 * kMs - 1), 999u);
  EXPECT_EQ(H::bin_of(1 * kMs), 1000u);
  EXPECT_EQ(H::bin_of(1 * kMs + 100 * kUs - 1), 1000u);
  EXPECT_EQ(H::bin_of(1 * kMs + 100 * kUs), 1001u);
  EXPECT_EQ(H::bin_of(100 * kMs - 1), 1989u);
  EXPECT_EQ(H::bin_of(100 * kMs), 1990u);
  EXPECT_EQ(H::bin_of(INT64_MAX), 1990u);
  for (std::size_t b = 0; b < H::kBins; ++b)
    EXPECT_EQ(H::bin_of(H::bin_lower_ns(b)), b) << "bin " << b;
}

TEST(LatencyHistogram, RecordsIntoTheRightBinsAndKeepsMinMaxMean) {
  LatencyHistogram h;
  h.record(2'500);              // bin 2
  h.record(2'999);              // bin 2
  h.record(2 * kMs + 345'678);  // [2.3 ms, 2.4 ms): bin 1013
  h.record(150 * kMs);          // overflow
  EXPECT_EQ(h.count(), 4u);
  EXPECT_EQ(h.bins()[2], 2u);
  EXPECT_EQ(h.bins()[1013], 1u);
  EXPECT_EQ(h.bins()[1990], 1u);
  EXPECT_EQ(h.min_ns(), 2'500);
  EXPECT_EQ(h.max_ns(), 150 * kMs);
  EXPECT_DOUBLE_EQ(h.mean_ns(), (2'500.0 + 2'999.0 + 2'345'678.0 + 150'000'000.0) / 4.0);
}

TEST(LatencyHistogram, NegativeLatenciesCountAsZero) {
  LatencyHistogram h;
  h.record(-40);
  h.record(-1'000'000);
  EXPECT_EQ(h.count(), 2u);
  EXPECT_EQ(h.bins()[0], 2u);
  EXPECT_EQ(h.min_ns(), 0);
  EXPECT_EQ(h.max_ns(), 0);
  EXPECT_DOUBLE_EQ(h.mean_ns(), 0.0);
  EXPECT_EQ(h.quantile_ns(1.0), 1 * kUs);
}

TEST(LatencyHistogram, QuantileIsTheUpperEdgeOfTheBinReachingCeilQTimesCount) {
  LatencyHistogram h;
  for (std::int64_t k = 1; k <= 100; ++k)
    h.record(k * kUs);                        // k us sits in bin k, whose upper edge is k + 1 us
  EXPECT_EQ(h.quantile_ns(0.5), 51 * kUs);    // rank 50
  EXPECT_EQ(h.quantile_ns(0.99), 100 * kUs);  // rank 99
  EXPECT_EQ(h.quantile_ns(1.0), 101 * kUs);   // rank 100
  EXPECT_EQ(h.quantile_ns(0.001), 2 * kUs);   // rank ceil(0.1) = 1
  EXPECT_EQ(h.quantile_ns(0.505), 52 * kUs);  // rank ceil(50.5) = 51
  // 0.07 * 100 is 7.000000000000001 in doubles: still rank 7.
  EXPECT_EQ(h.quantile_ns(0.07), 8 * kUs);
  EXPECT_EQ(h.quantile_ns(0.0), 2 * kUs);  // clamped: lowest occupied bin
  EXPECT_EQ(h.quantile_ns(7.0), 101 * kUs);
  EXPECT_EQ(h.max_ns(), 100 * kUs);
  EXPECT_EQ(h.min_ns(), 1 * kUs);
  EXPECT_DOUBLE_EQ(h.mean_ns(), 50'500.0);
}

TEST(LatencyHistogram, TailQuantilesAndTheOverflowBin) {
  LatencyHistogram h;
  for (int i = 0; i < 999; ++i)
    h.record(5 * kUs + 300);
  h.record(500 * kUs);
  EXPECT_EQ(h.quantile_ns(0.5), 6 * kUs);
  EXPECT_EQ(h.quantile_ns(0.999), 6 * kUs);  // rank 999
  EXPECT_EQ(h.quantile_ns(1.0), 501 * kUs);
  h.record(3 * kMs + 50 * kUs);  // coarse bin [3.0 ms, 3.1 ms)
  EXPECT_EQ(h.quantile_ns(1.0), 3 * kMs + 100 * kUs);
  h.record(250 * kMs + 17);  // overflow: the exact maximum
  EXPECT_EQ(h.quantile_ns(1.0), 250 * kMs + 17);
  EXPECT_EQ(h.max_ns(), 250 * kMs + 17);
}

TEST(LatencyHistogram, EmptyAndCleared) {
  LatencyHistogram h;
  EXPECT_EQ(h.count(), 0u);
  EXPECT_EQ(h.quantile_ns(0.5), 0);
  EXPECT_DOUBLE_EQ(h.mean_ns(), 0.0);
  h.record(7 * kUs);
  h.record(200 * kMs);
  h.clear();
  EXPECT_EQ(h.count(), 0u);
  EXPECT_EQ(h.max_ns(), 0);
  EXPECT_EQ(h.min_ns(), 0);
  EXPECT_EQ(h.quantile_ns(1.0), 0);
  for (auto n : h.bins())
    EXPECT_EQ(n, 0u);
  h.record(9 * kUs);
  EXPECT_EQ(h.min_ns(), 9 * kUs);
  EXPECT_EQ(h.quantile_ns(0.5), 10 * kUs);
}

// ------------------------------------------------------------- wake-up

void sleep_until(std::int64_t deadline_ns) {
  timespec when{};
  when.tv_sec = static_cast<time_t>(deadline_ns / 1'000'000'000);
  when.tv_nsec = static_cast<long>(deadline_ns % 1'000'000'000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &when, nullptr) == EINTR) {
  }
}

void busy_until(std::int64_t deadline_ns) {
  while (monotonic_now_ns() < deadline_ns) {
  }
}

TEST(PeriodicWakeup, FirstDeadlineIsOnePeriodAfterTheStart) {
  const PeriodicWakeup w(2 * kMs, 10 * kMs);
  EXPECT_EQ(w.next_deadline_ns(), 12 * kMs);
  EXPECT_EQ(w.period_ns(), 2 * kMs);
  EXPECT_EQ(w.overruns(), 0u);
  EXPECT_EQ(PeriodicWakeup(0, 5).period_ns(), 1);
}

TEST(PeriodicWakeup, DeadlinesAreAbsoluteAndDoNotDrift) {
  // 50 periods of 2 ms, each with a step of 300 us busy work: relative sleeps
  // would drift by the steps; the k-th deadline must be start + k * period.
  // A step that the machine delays past its deadline skips deadlines, which
  // keeps them on the same grid, so k counts the skipped ones too.
  constexpr std::int64_t kPeriod = 2 * kMs;
  const std::int64_t start = monotonic_now_ns();
  PeriodicWakeup w(kPeriod, start);
  std::int64_t k = 1;
  for (int step = 0; step < 50; ++step) {
    const std::int64_t deadline = w.next_deadline_ns();
    ASSERT_EQ(deadline, start + k * kPeriod) << "step " << step;
    const std::int64_t latency = w.wait();
    const std::int64_t woke = monotonic_now_ns();
    EXPECT_GE(latency, 0);
    EXPECT_GE(woke, deadline) << "woke before the deadline";
    EXPECT_LE(latency, woke - deadline);
    EXPECT_EQ(w.next_deadline_ns(), deadline + kPeriod);
    busy_until(woke + 300 * kUs);
    const auto skipped_before = w.skipped_deadlines();
    w.step_done(monotonic_now_ns());
    k += 1 + static_cast<std::int64_t>(w.skipped_deadlines() - skipped_before);
  }
  EXPECT_EQ(w.next_deadline_ns(),
            start + (51 + static_cast<std::int64_t>(w.skipped_deadlines())) * kPeriod);
  EXPECT_GE(monotonic_now_ns() - start, 49 * kPeriod);
}

TEST(PeriodicWakeup, AnOverrunCountsOnceAndSkipsEveryPassedDeadline) {
  // Synthetic clock: start 0, period 1 ms, first deadline 1 ms.
  PeriodicWakeup w(1 * kMs, 0);
  w.step_done(500 * kUs);  // ahead of the 1 ms deadline
  EXPECT_EQ(w.overruns(), 0u);
  EXPECT_EQ(w.next_deadline_ns(), 1 * kMs);
  w.step_done(1 * kMs);  // exactly on it: an overrun, skips 1 ms
  EXPECT_EQ(w.overruns(), 1u);
  EXPECT_EQ(w.skipped_deadlines(), 1u);
  EXPECT_EQ(w.next_deadline_ns(), 2 * kMs);
  w.step_done(5 * kMs + 500 * kUs);  // passes 2, 3, 4, 5 ms
  EXPECT_EQ(w.overruns(), 2u);
  EXPECT_EQ(w.skipped_deadlines(), 5u);
  EXPECT_EQ(w.next_deadline_ns(), 6 * kMs);
  w.step_done(5 * kMs + 999 * kUs);
  EXPECT_EQ(w.overruns(), 2u);
  EXPECT_EQ(w.next_deadline_ns(), 6 * kMs);
}

TEST(PeriodicWakeup, ALongStepSkipsToTheNextDeadlineAfterIt) {
  constexpr std::int64_t kPeriod = 5 * kMs;
  const std::int64_t start = monotonic_now_ns();
  PeriodicWakeup w(kPeriod, start);
  w.wait();
  w.step_done(monotonic_now_ns());
  const auto overruns_before = w.overruns();  // the machine may have made one
  const auto skipped_before = w.skipped_deadlines();
  const std::int64_t deadline = w.next_deadline_ns();
  w.wait();
  const std::int64_t next = w.next_deadline_ns();
  sleep_until(deadline + 3 * kPeriod + kPeriod / 2);  // a step of 3.5 periods
  const std::int64_t now = monotonic_now_ns();
  w.step_done(now);
  EXPECT_EQ(w.overruns(), overruns_before + 1);
  // At least the 3 deadlines within the step; more if the machine held it up.
  const auto skipped = static_cast<std::int64_t>(w.skipped_deadlines() - skipped_before);
  EXPECT_GE(skipped, 3);
  EXPECT_EQ(skipped, (now - next) / kPeriod + 1);
  EXPECT_GT(w.next_deadline_ns(), now);
  EXPECT_LE(w.next_deadline_ns() - now, kPeriod);
  EXPECT_EQ((w.next_deadline_ns() - start) % kPeriod, 0);
  // The next wake-up is that deadline, not the missed ones back to back.
  const std::int64_t resumed = w.next_deadline_ns();
  w.wait();
  EXPECT_GE(monotonic_now_ns(), resumed);
}

// ------------------------------------------------------------- no heap

TEST(LoopTiming, RecordQuantileWaitAndStepDoneMakeNoHeapOperation) {
  LatencyHistogram h;
  PeriodicWakeup w(200 * kUs, monotonic_now_ns());
  std::int64_t sink = 0;
  const long before = swarm::testing::heap_operations();
  for (int i = 0; i < 20; ++i) {
    h.record(w.wait());
    w.step_done(monotonic_now_ns());
    sink += h.quantile_ns(0.99) + h.quantile_ns(0.5);
  }
  w.step_done(monotonic_now_ns() + 3 * kMs);  // an overrun on the same path
  h.record(-3);
  h.record(500 * kMs);
  sink += h.quantile_ns(1.0) + static_cast<std::int64_t>(h.mean_ns());
  const long after = swarm::testing::heap_operations();
  EXPECT_EQ(after - before, 0);
  EXPECT_GT(sink, 0);
  EXPECT_EQ(h.count(), 22u);
}

// ------------------------------------------------------------- real time

TEST(RealtimeDecisions, FifoRefusedFallsBackToSchedOtherAndSaysHowToGrantIt) {
  RealtimeOutcome o;
  note_fifo(EPERM, 80, o);
  EXPECT_FALSE(o.fifo);
  EXPECT_EQ(o.fifo_priority, 0);
  EXPECT_THAT(o.warnings, HasSubstr("SCHED_OTHER"));
  EXPECT_THAT(o.warnings, HasSubstr("RLIMIT_RTPRIO"));
  EXPECT_THAT(o.warnings, HasSubstr("CAP_SYS_NICE"));
  EXPECT_THAT(o.warnings, HasSubstr("ulimit -r 80"));
  EXPECT_THAT(o.warnings, HasSubstr("EPERM"));
  EXPECT_EQ(o.warnings.back(), '\n');

  RealtimeOutcome granted;
  note_fifo(0, 80, granted);
  EXPECT_TRUE(granted.fifo);
  EXPECT_EQ(granted.fifo_priority, 80);
  EXPECT_EQ(granted.warnings, "");

  RealtimeOutcome other;
  note_fifo(EINVAL, 80, other);
  EXPECT_FALSE(other.fifo);
  EXPECT_THAT(other.warnings, HasSubstr("SCHED_OTHER"));
  EXPECT_THAT(other.warnings, Not(HasSubstr("RLIMIT_RTPRIO")));
}

TEST(RealtimeDecisions, MemoryLockRefusedNamesTheLimitAndTheCapability) {
  for (int error : {EPERM, ENOMEM}) {
    RealtimeOutcome o;
    note_memory_lock(error, o);
    EXPECT_FALSE(o.memory_locked);
    EXPECT_THAT(o.warnings, HasSubstr("RLIMIT_MEMLOCK"));
    EXPECT_THAT(o.warnings, HasSubstr("CAP_IPC_LOCK"));
    EXPECT_THAT(o.warnings, HasSubstr("ulimit -l"));
  }
  RealtimeOutcome o;
  note_memory_lock(0, o);
  EXPECT_TRUE(o.memory_locked);
  EXPECT_EQ(o.warnings, "");
}

TEST(RealtimeDecisions, AffinityRefusedNamesTheCpuAndTheAllowedOnes) {
  RealtimeOutcome o;
  note_affinity(EINVAL, 4095, "0-1", o);
  EXPECT_FALSE(o.pinned);
  EXPECT_EQ(o.cpu, -1);
  EXPECT_THAT(o.warnings, HasSubstr("CPU 4095 does not exist or is not allowed (allowed: 0-1)"));
  RealtimeOutcome pinned;
  note_affinity(0, 1, "", pinned);
  EXPECT_TRUE(pinned.pinned);
  EXPECT_EQ(pinned.cpu, 1);
  EXPECT_EQ(pinned.warnings, "");
}

TEST(RealtimeDecisions, PriorityIsClampedToTheRangeWithAWarning) {
  RealtimeOutcome o;
  EXPECT_EQ(clamp_fifo_priority(80, 1, 99, o), 80);
  EXPECT_EQ(o.warnings, "");
  EXPECT_EQ(clamp_fifo_priority(1, 1, 99, o), 1);
  EXPECT_EQ(clamp_fifo_priority(99, 1, 99, o), 99);
  EXPECT_EQ(o.warnings, "");
  EXPECT_EQ(clamp_fifo_priority(120, 1, 99, o), 99);
  EXPECT_THAT(o.warnings, HasSubstr("120 is outside 1..99: using 99"));
  RealtimeOutcome low;
  EXPECT_EQ(clamp_fifo_priority(-3, 1, 99, low), 1);
  EXPECT_THAT(low.warnings, HasSubstr("using 1"));
}

// Runs f on a fresh thread (so that the test's own thread keeps its policy
// and affinity).
template <typename F>
void on_new_thread(F f) {
  std::thread t(f);
  t.join();
}

TEST(ApplyThreadRealtime, AnImpossibleCpuGivesTheAffinityWarningAndDoesNotFail) {
  on_new_thread([] {
    RealtimeRequest request;
    request.cpu = 4095;
    RealtimeOutcome o;
    apply_thread_realtime(request, o);
    EXPECT_FALSE(o.pinned);
    EXPECT_EQ(o.cpu, -1);
    EXPECT_THAT(o.warnings, HasSubstr("CPU 4095 does not exist or is not allowed"));
    EXPECT_FALSE(o.fifo);  // not asked for
  });
}

TEST(ApplyThreadRealtime, PinsToAnAllowedCpu) {
  on_new_thread([] {
    cpu_set_t allowed;
    CPU_ZERO(&allowed);
    ASSERT_EQ(sched_getaffinity(0, sizeof(allowed), &allowed), 0);
    constexpr auto kCpus = static_cast<std::size_t>(CPU_SETSIZE);
    std::size_t cpu = 0;
    while (cpu < kCpus && !CPU_ISSET(cpu, &allowed))
      ++cpu;
    ASSERT_LT(cpu, kCpus);
    RealtimeRequest request;
    request.cpu = static_cast<int>(cpu);
    RealtimeOutcome o;
    apply_thread_realtime(request, o);
    EXPECT_TRUE(o.pinned) << o.warnings;
    EXPECT_EQ(o.cpu, request.cpu);
    cpu_set_t now;
    CPU_ZERO(&now);
    ASSERT_EQ(sched_getaffinity(0, sizeof(now), &now), 0);
    EXPECT_EQ(CPU_COUNT(&now), 1);
    EXPECT_TRUE(CPU_ISSET(cpu, &now));
  });
}

TEST(ApplyThreadRealtime, FifoIsGrantedOrRefusedWithAWarningAndTheKernelAgrees) {
  // As root (CI) SCHED_FIFO is usually granted; in a container without
  // CAP_SYS_NICE or real-time runtime it is refused: both are fine, but the
  // outcome must match what the kernel says of the thread.
  on_new_thread([] {
    RealtimeRequest request;
    request.fifo_priority = 80;
    RealtimeOutcome o;
    apply_thread_realtime(request, o);
    int policy = -1;
    sched_param param{};
    ASSERT_EQ(pthread_getschedparam(pthread_self(), &policy, &param), 0);
    if (o.fifo) {
      EXPECT_EQ(o.fifo_priority, 80);
      EXPECT_EQ(o.warnings, "");
      EXPECT_EQ(policy, SCHED_FIFO);
      EXPECT_EQ(param.sched_priority, 80);
    } else {
      EXPECT_THAT(o.warnings, HasSubstr("SCHED_OTHER"));
      EXPECT_NE(policy, SCHED_FIFO);
    }
  });
}

// In a child process without privileges (as root: RLIMIT_RTPRIO and
// RLIMIT_MEMLOCK 0, then user nobody), mlockall and SCHED_FIFO are refused
// for real: the child reports the outcome through a pipe.
TEST(ApplyThreadRealtime, WithoutPrivilegesBothFallBackWithWarnings) {
  int pipe_fds[2];
  ASSERT_EQ(pipe(pipe_fds), 0);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    close(pipe_fds[0]);
    const auto report = [&](const std::string& text) {
      const ssize_t written = write(pipe_fds[1], text.data(), text.size());
      _exit(written == static_cast<ssize_t>(text.size()) ? 0 : 1);
    };
    const rlimit none{0, 0};
    if (setrlimit(RLIMIT_RTPRIO, &none) != 0 || setrlimit(RLIMIT_MEMLOCK, &none) != 0)
      report("skip: setrlimit failed");
    if (geteuid() == 0) {
      constexpr uid_t kNobody = 65534;
      if (setgroups(0, nullptr) != 0 || setgid(kNobody) != 0 || setuid(kNobody) != 0)
        report("skip: cannot drop root (no CAP_SETUID/CAP_SETGID, or no uid 65534 here)");
    }
    RealtimeOutcome o;
    lock_process_memory(true, o);
    RealtimeRequest request;
    request.fifo_priority = 80;
    request.cpu = 4095;
    apply_thread_realtime(request, o);
    report(std::string(o.memory_locked ? "1" : "0") + (o.fifo ? "1" : "0") +
           (o.pinned ? "1" : "0") + o.warnings);
  }
  close(pipe_fds[1]);
  std::string text;
  char buffer[512];
  ssize_t n = 0;
  while ((n = read(pipe_fds[0], buffer, sizeof(buffer))) > 0)
    text.append(buffer, static_cast<std::size_t>(n));
  close(pipe_fds[0]);
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << text;
  if (text.rfind("skip:", 0) == 0)
    GTEST_SKIP() << text;
  ASSERT_GE(text.size(), 3u);
  const std::string warnings = text.substr(3);
#if SWARM_TEST_UNDER_ASAN
  // AddressSanitizer replaces mlockall with a no-op that reports success:
  // the memory-lock refusal cannot be seen in a sanitizer build.
  constexpr bool kMlockReal = false;
  EXPECT_EQ(text.substr(1, 2), "00") << text;
#else
  constexpr bool kMlockReal = true;
  EXPECT_EQ(text.substr(0, 3), "000") << text;
  EXPECT_THAT(warnings, HasSubstr("RLIMIT_MEMLOCK"));
  EXPECT_THAT(warnings, HasSubstr("CAP_IPC_LOCK"));
#endif
  EXPECT_THAT(warnings, HasSubstr("RLIMIT_RTPRIO"));
  EXPECT_THAT(warnings, HasSubstr("CAP_SYS_NICE"));
  EXPECT_THAT(warnings, HasSubstr("falls back to SCHED_OTHER"));
  EXPECT_THAT(warnings, HasSubstr("CPU 4095"));
  // One line per thing asked for and not granted.
  EXPECT_EQ(std::count(warnings.begin(), warnings.end(), '\n'), kMlockReal ? 3 : 2) << warnings;
}

}  // namespace
}  // namespace swarm::firmware_app
