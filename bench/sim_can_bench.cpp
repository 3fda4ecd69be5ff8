// Simulated CAN bus benchmark: latency from write() in one process to read()
// in another, and the highest frame rate every reader keeps up with, for 2
// and 8 nodes. Each node is its own process (fork), as in HIL. Readers sleep
// in poll() on the port's descriptor, so the latency includes the wake-up.
//
// Baseline in the same run: the same pings through plain pipes to as many
// reader processes blocked in poll() (the writer writes each ping to every
// pipe), which is the kernel's own wake-up cost on this machine for that
// fan-out; the bus is reported as a ratio to it.
//
//   sim_can_bench [--frames N] [--rate HZ] [--nodes LIST] [--json]
//     defaults: 20000 latency frames at 5000 Hz, nodes 2,8
#include <poll.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <string>
#include <vector>

#include "swarm/drivers/sim_can_bus.hpp"

namespace {

using swarm::drivers::CanPortOptions;
using swarm::drivers::ReadStatus;
using swarm::drivers::ReceivedFrame;
using swarm::drivers::SimCanPort;
using swarm::drivers::SimCanPortSettings;
using swarm::drivers::WriteStatus;

constexpr std::size_t kMaxSamples = 200'000;
constexpr canid_t kPingId = 0x100;
constexpr canid_t kStopId = 0x7ff;

std::int64_t clock_ns(clockid_t clock) {
  timespec now{};
  clock_gettime(clock, &now);
  return static_cast<std::int64_t>(now.tv_sec) * 1'000'000'000 + now.tv_nsec;
}

// Sleeps until the deadline; returns at once (no system call) when it passed.
void sleep_until(std::int64_t monotonic_deadline_ns) {
  if (clock_ns(CLOCK_MONOTONIC) >= monotonic_deadline_ns)
    return;
  timespec when{};
  when.tv_sec = static_cast<time_t>(monotonic_deadline_ns / 1'000'000'000);
  when.tv_nsec = static_cast<long>(monotonic_deadline_ns % 1'000'000'000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &when, nullptr) != 0) {
  }
}

struct Percentiles {
  double p50_us = 0;
  double p99_us = 0;
  double max_us = 0;
  std::size_t samples = 0;
};

Percentiles percentiles(std::vector<std::int64_t> samples) {
  Percentiles result;
  result.samples = samples.size();
  if (samples.empty())
    return result;
  std::sort(samples.begin(), samples.end());
  const auto at = [&](double q) {
    const auto index = static_cast<std::size_t>(q * static_cast<double>(samples.size() - 1));
    return static_cast<double>(samples[index]) / 1000.0;
  };
  result.p50_us = at(0.50);
  result.p99_us = at(0.99);
  result.max_us = static_cast<double>(samples.back()) / 1000.0;
  return result;
}

// A child process that sends its results back through a pipe.
struct Child {
  pid_t pid = -1;
  int results = -1;
};

template <typename Body>
Child spawn(Body body) {
  std::array<int, 2> fds{};
  if (::pipe(fds.data()) != 0)
    std::abort();
  Child child;
  child.pid = ::fork();
  if (child.pid == 0) {
    ::close(fds[0]);
    body(fds[1]);
    ::_exit(0);
  }
  ::close(fds[1]);
  child.results = fds[0];
  return child;
}

bool read_all(int fd, void* data, std::size_t size) {
  auto* bytes = static_cast<char*>(data);
  while (size > 0) {
    const ssize_t got = ::read(fd, bytes, size);
    if (got <= 0)
      return false;
    bytes += got;
    size -= static_cast<std::size_t>(got);
  }
  return true;
}

void write_all(int fd, const void* data, std::size_t size) {
  const auto* bytes = static_cast<const char*>(data);
  while (size > 0) {
    const ssize_t put = ::write(fd, bytes, size);
    if (put <= 0)
      return;
    bytes += put;
    size -= static_cast<std::size_t>(put);
  }
}

struct ReaderReport {
  std::uint64_t received = 0;
  std::uint64_t lost = 0;
  std::uint64_t sample_count = 0;
};

std::unique_ptr<SimCanPort> join(const std::string& directory, const std::string& bus) {
  SimCanPortSettings settings;
  settings.directory = directory;
  auto opened = SimCanPort::open(bus, CanPortOptions{}, settings);
  if (!opened) {
    std::fprintf(stderr, "sim_can_bench: %s\n", opened.error.c_str());
    std::exit(1);
  }
  return std::move(opened.port);
}

// A reader node: reads until the stop frame, recording write-to-read latency
// (CLOCK_REALTIME at read minus the frame's bus timestamp) of ping frames.
void reader_node(const std::string& directory, const std::string& bus, int results, int ready) {
  auto port = join(directory, bus);
  std::vector<std::int64_t> samples;
  samples.reserve(kMaxSamples);
  const char byte = 1;
  write_all(ready, &byte, 1);
  ReaderReport report;
  for (;;) {
    ReceivedFrame received;
    const ReadStatus status = port->read(received);
    if (status == ReadStatus::kFrame) {
      if (received.frame.can_id == kStopId)
        break;
      ++report.received;
      if (samples.size() < kMaxSamples)
        samples.push_back(clock_ns(CLOCK_REALTIME) - received.timestamp_ns);
    } else if (status == ReadStatus::kEmpty) {
      pollfd descriptor{port->poll_fd(), POLLIN, 0};
      ::poll(&descriptor, 1, 1000);
    }
  }
  report.lost = port->counters().rx_lost;
  report.sample_count = samples.size();
  write_all(results, &report, sizeof report);
  write_all(results, samples.data(), samples.size() * sizeof(std::int64_t));
}

struct RunResult {
  Percentiles latency;
  std::uint64_t sent = 0;
  std::uint64_t received_min = 0;  // by the reader that got the fewest
  std::uint64_t lost_total = 0;
  double seconds = 0;
};

// One writer (this process) and `nodes - 1` reader processes. The writer
// sends `frames` frames at `rate_hz` (0: as fast as it can).
RunResult run_bus(const std::string& directory, std::size_t nodes, std::size_t frames,
                  double rate_hz) {
  const std::string bus = "bench" + std::to_string(::getpid()) + "n" + std::to_string(nodes);
  auto writer = join(directory, bus);
  std::array<int, 2> ready{};
  if (::pipe(ready.data()) != 0)
    std::abort();
  std::vector<Child> readers;
  for (std::size_t i = 1; i < nodes; ++i) {
    readers.push_back(spawn([&](int results) { reader_node(directory, bus, results, ready[1]); }));
  }
  for (std::size_t i = 1; i < nodes; ++i) {
    char byte = 0;
    read_all(ready[0], &byte, 1);
  }
  ::close(ready[0]);
  ::close(ready[1]);
  RunResult result;
  can_frame frame{};
  frame.can_id = kPingId;
  frame.can_dlc = 8;
  const std::int64_t period = rate_hz > 0 ? static_cast<std::int64_t>(1e9 / rate_hz) : 0;
  const std::int64_t start = clock_ns(CLOCK_MONOTONIC);
  for (std::size_t i = 0; i < frames; ++i) {
    if (period > 0)
      sleep_until(start + static_cast<std::int64_t>(i) * period);
    std::memcpy(frame.data, &i, sizeof i);
    if (writer->write(frame) == WriteStatus::kSent)
      ++result.sent;
  }
  result.seconds = static_cast<double>(clock_ns(CLOCK_MONOTONIC) - start) / 1e9;
  // Stop frames, repeated until every reader is gone (a lapped reader may miss one).
  can_frame stop{};
  stop.can_id = kStopId;
  std::vector<std::int64_t> all_samples;
  result.received_min = frames;
  for (Child& child : readers) {
    for (;;) {
      (void)writer->write(stop);
      pollfd descriptor{child.results, POLLIN, 0};
      if (::poll(&descriptor, 1, 50) == 1)
        break;
    }
    ReaderReport report;
    if (!read_all(child.results, &report, sizeof report))
      std::abort();
    std::vector<std::int64_t> samples(static_cast<std::size_t>(report.sample_count));
    if (!read_all(child.results, samples.data(), samples.size() * sizeof(std::int64_t)))
      std::abort();
    all_samples.insert(all_samples.end(), samples.begin(), samples.end());
    result.received_min = std::min(result.received_min, report.received);
    result.lost_total += report.lost;
    ::close(child.results);
    ::waitpid(child.pid, nullptr, 0);
  }
  result.latency = percentiles(std::move(all_samples));
  return result;
}

// Baseline: the same pings through pipes, one per reader process blocked in
// poll(): the writer stamps the time once and writes it to every pipe, as
// the bus's writer wakes every sleeping node. With 7 readers on 2 cores this
// measures what the kernel's own wake-ups cost for that fan-out.
Percentiles run_pipe_baseline(std::size_t readers, std::size_t frames, double rate_hz) {
  std::vector<int> write_ends;
  std::vector<Child> children;
  for (std::size_t r = 0; r < readers; ++r) {
    std::array<int, 2> data{};
    if (::pipe(data.data()) != 0)
      std::abort();
    children.push_back(spawn([&](int results) {
      ::close(data[1]);
      for (const int other : write_ends)
        ::close(other);
      std::vector<std::int64_t> samples;
      samples.reserve(kMaxSamples);
      std::int64_t stamp = 0;
      for (;;) {
        pollfd descriptor{data[0], POLLIN, 0};
        ::poll(&descriptor, 1, 1000);
        if (!read_all(data[0], &stamp, sizeof stamp) || stamp == 0)
          break;
        if (samples.size() < kMaxSamples)
          samples.push_back(clock_ns(CLOCK_REALTIME) - stamp);
      }
      const std::uint64_t count = samples.size();
      write_all(results, &count, sizeof count);
      write_all(results, samples.data(), samples.size() * sizeof(std::int64_t));
    }));
    ::close(data[0]);
    write_ends.push_back(data[1]);
  }
  const auto period = static_cast<std::int64_t>(1e9 / rate_hz);
  const std::int64_t start = clock_ns(CLOCK_MONOTONIC);
  for (std::size_t i = 0; i < frames; ++i) {
    sleep_until(start + static_cast<std::int64_t>(i) * period);
    const std::int64_t stamp = clock_ns(CLOCK_REALTIME);
    for (const int fd : write_ends)
      write_all(fd, &stamp, sizeof stamp);
  }
  const std::int64_t stop = 0;
  for (const int fd : write_ends)
    write_all(fd, &stop, sizeof stop);
  std::vector<std::int64_t> all_samples;
  for (Child& child : children) {
    std::uint64_t count = 0;
    read_all(child.results, &count, sizeof count);
    std::vector<std::int64_t> samples(static_cast<std::size_t>(count));
    read_all(child.results, samples.data(), samples.size() * sizeof(std::int64_t));
    all_samples.insert(all_samples.end(), samples.begin(), samples.end());
    ::close(child.results);
    ::waitpid(child.pid, nullptr, 0);
  }
  for (const int fd : write_ends)
    ::close(fd);
  return percentiles(std::move(all_samples));
}

}  // namespace

int main(int argc, char** argv) {
  std::size_t frames = 20'000;
  double rate_hz = 5'000;
  std::vector<std::size_t> node_counts = {2, 8};
  bool json = false;
  bool verbose = false;
  for (int i = 1; i < argc; ++i) {
    const std::string argument = argv[i];
    const bool has_value = i + 1 < argc;
    if (argument == "--frames" && has_value) {
      frames = static_cast<std::size_t>(std::strtoull(argv[++i], nullptr, 10));
    } else if (argument == "--rate" && has_value) {
      rate_hz = std::strtod(argv[++i], nullptr);
    } else if (argument == "--nodes" && has_value) {
      node_counts.clear();
      for (std::string list = argv[++i]; !list.empty();) {
        const auto comma = list.find(',');
        node_counts.push_back(
            static_cast<std::size_t>(std::strtoull(list.substr(0, comma).c_str(), nullptr, 10)));
        list = comma == std::string::npos ? "" : list.substr(comma + 1);
      }
    } else if (argument == "--json") {
      json = true;
    } else if (argument == "--verbose") {
      verbose = true;
    } else {
      std::fprintf(
          stderr,
          "usage: sim_can_bench [--frames N] [--rate HZ] [--nodes 2,8] [--json] [--verbose]\n"
          "unknown or incomplete argument: %s\n",
          argument.c_str());
      return 2;
    }
  }
  if (frames == 0 || frames > kMaxSamples || !(rate_hz > 0) ||
      std::any_of(node_counts.begin(), node_counts.end(),
                  [](std::size_t n) { return n < 2 || n > swarm::drivers::kSimBusNodes; })) {
    std::fprintf(stderr, "sim_can_bench: --frames 1..%zu, --rate > 0, --nodes 2..%zu\n",
                 kMaxSamples, swarm::drivers::kSimBusNodes);
    return 2;
  }
  // Wake-ups to the microsecond, not the default 50 us timer slack.
  ::prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
  const std::filesystem::path directory =
      std::filesystem::temp_directory_path() / ("swarm-can-bench-" + std::to_string(::getpid()));
  std::filesystem::create_directories(directory);

  for (const std::size_t nodes : node_counts) {
    const Percentiles pipe = run_pipe_baseline(nodes - 1, frames, rate_hz);
    if (!json) {
      std::printf(
          "baseline: pipes to %zu reader processes, %zu pings at %.0f Hz: p50 %.1f us  p99 %.1f us "
          " "
          "max %.1f us\n",
          nodes - 1, frames, rate_hz, pipe.p50_us, pipe.p99_us, pipe.max_us);
    } else {
      std::printf(
          "{\"bench\":\"pipe_baseline\",\"readers\":%zu,\"frames\":%zu,\"rate_hz\":%.0f,"
          "\"p50_us\":%.2f,\"p99_us\":%.2f,\"max_us\":%.2f}\n",
          nodes - 1, frames, rate_hz, pipe.p50_us, pipe.p99_us, pipe.max_us);
    }
    const RunResult latency = run_bus(directory.string(), nodes, frames, rate_hz);
    // Throughput: offered rates doubling until a reader falls behind; the
    // highest rate every reader took without losing a frame, and the rate
    // of an unpaced writer.
    double lossless_rate = 0;
    for (double offered = 10'000; offered <= 1'280'000; offered *= 2) {
      const auto count = static_cast<std::size_t>(offered * 0.25);  // a quarter second each
      const RunResult step =
          run_bus(directory.string(), nodes, std::min(count, kMaxSamples), offered);
      const double achieved = static_cast<double>(step.sent) / step.seconds;
      if (verbose) {
        std::fprintf(stderr,
                     "  %zu nodes, offered %.0f/s: sent %" PRIu64
                     " at %.0f/s, slowest reader %" PRIu64 ", lost %" PRIu64 "\n",
                     nodes, offered, step.sent, achieved, step.received_min, step.lost_total);
      }
      if (step.lost_total != 0 || step.received_min != step.sent || achieved < 0.95 * offered)
        break;
      lossless_rate = achieved;
    }
    const RunResult flat_out = run_bus(directory.string(), nodes, kMaxSamples, 0);
    const double flat_out_rate = static_cast<double>(flat_out.sent) / flat_out.seconds;
    const double delivered_share =
        static_cast<double>(flat_out.received_min) / static_cast<double>(flat_out.sent);
    if (!json) {
      std::printf(
          "sim bus, %zu nodes (1 writer, %zu readers): latency p50 %.1f us  p99 %.1f us  max %.1f "
          "us "
          "(%.2fx / %.2fx the pipe baseline's p50 / p99; %zu samples, %" PRIu64
          " lost)\n"
          "  throughput: lossless up to %.0f frames/s offered (tested doubling from 10k); "
          "unpaced writer %.0f frames/s, slowest reader got %.1f%%\n",
          nodes, nodes - 1, latency.latency.p50_us, latency.latency.p99_us, latency.latency.max_us,
          latency.latency.p50_us / pipe.p50_us, latency.latency.p99_us / pipe.p99_us,
          latency.latency.samples, latency.lost_total, lossless_rate, flat_out_rate,
          100.0 * delivered_share);
    } else {
      std::printf(
          "{\"bench\":\"sim_can_bus\",\"nodes\":%zu,\"frames\":%zu,\"rate_hz\":%.0f,\"p50_us\":%."
          "2f,\"p99_us\":%.2f,"
          "\"max_us\":%.2f,\"p50_ratio_to_pipe\":%.3f,\"p99_ratio_to_pipe\":%.3f,\"lost\":%" PRIu64
          ",\"lossless_frames_per_s\":%.0f,\"unpaced_frames_per_s\":%.0f,\"unpaced_slowest_reader_"
          "share\":%.4f}\n",
          nodes, frames, rate_hz, latency.latency.p50_us, latency.latency.p99_us,
          latency.latency.max_us, latency.latency.p50_us / pipe.p50_us,
          latency.latency.p99_us / pipe.p99_us, latency.lost_total, lossless_rate, flat_out_rate,
          delivered_share);
    }
    std::fflush(stdout);
  }
  std::filesystem::remove_all(directory);
  return 0;
}
