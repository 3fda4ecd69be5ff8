// swarm_can: what can-utils (candump, cansend, canplayer) is for a SocketCAN
// interface, for any CanPort URI, the simulated bus included.
//   swarm_can dump   --port URI [--count N] [--timeout SECONDS] [--no-error-frames]
//   swarm_can send   --port URI ID#DATA
//   swarm_can record --port URI --out FILE [--count N] [--timeout SECONDS] [--no-error-frames]
//   swarm_can replay --port URI FILE [--fast] [--interface NAME] [--skip-bad-lines]
// dump prints candump -L lines on stdout, one per frame, flushed per line;
// record writes the same lines to FILE; replay plays such a log onto the port
// with its original timing (canplayer) or as fast as possible. Exit codes: 0
// success; 2 bad usage or bad input (bad URI or a port that cannot be opened,
// bad frame, an output file that cannot be created, an unreadable or malformed
// log: "swarm_can: FILE:LINE: what is wrong"); 1 a failure while running (the
// port or a file failed, frames were dropped, or dump/record --count ended by
// the timeout or a signal before N frames: "timeout: received K of N frames").
#include <poll.h>

#include <CLI/CLI.hpp>
#include <array>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <functional>
#include <optional>
#include <string>

#include "swarm/drivers/can_port.hpp"
#include "swarm/drivers/candump_log.hpp"

namespace {

using swarm::drivers::CandumpReader;
using swarm::drivers::CandumpReadStatus;
using swarm::drivers::CandumpWriter;
using swarm::drivers::CandumpWriteStatus;
using swarm::drivers::CanPort;
using swarm::drivers::CanPortOptions;
using swarm::drivers::ReadStatus;
using swarm::drivers::ReceivedFrame;
using swarm::drivers::WriteStatus;

constexpr int kExitSuccess = 0;
constexpr int kExitFailure = 1;
constexpr int kExitBadInput = 2;

constexpr std::int64_t kNanosecondsPerSecond = 1'000'000'000;
// Frames dump and record read between two looks at the clock and the signals.
constexpr std::size_t kReadBatch = 64;

// Set by SIGINT/SIGTERM; a signal handler can touch nothing else.
volatile std::sig_atomic_t stop_signal = 0;

extern "C" void request_stop(int) {
  stop_signal = 1;
}

// Installs request_stop for SIGINT and SIGTERM (no SA_RESTART: sleeps and
// polls return EINTR). With `block`, the signals stay blocked except inside
// ppoll(), so that one arriving between a check and the wait is not missed;
// `unblocked` receives the mask ppoll() waits with.
void handle_stop_signals(bool block, sigset_t* unblocked) {
  struct sigaction action {};
  action.sa_handler = request_stop;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  if (block) {
    sigset_t stop_signals;
    sigemptyset(&stop_signals);
    sigaddset(&stop_signals, SIGINT);
    sigaddset(&stop_signals, SIGTERM);
    sigprocmask(SIG_BLOCK, &stop_signals, unblocked);
    sigdelset(unblocked, SIGINT);
    sigdelset(unblocked, SIGTERM);
  }
}

std::int64_t clock_ns(clockid_t clock) {
  timespec now{};
  clock_gettime(clock, &now);
  return static_cast<std::int64_t>(now.tv_sec) * kNanosecondsPerSecond + now.tv_nsec;
}

struct PortOpening {
  std::unique_ptr<CanPort> port;
  int exit_code = kExitSuccess;
};

PortOpening open_port(const std::string& uri, const CanPortOptions& options) {
  auto opened = swarm::drivers::open_can_port(uri, options);
  if (!opened) {
    std::fprintf(stderr, "swarm_can: cannot open port '%s': %s\n", uri.c_str(),
                 opened.error.c_str());
    return {nullptr, kExitBadInput};
  }
  return {std::move(opened.port), kExitSuccess};
}

// --- dump and record: receive until --count frames, --timeout or a signal ---

struct ReceiveOptions {
  std::string port_uri;
  std::optional<std::uint64_t> count;
  std::optional<double> timeout_seconds;
  bool no_error_frames = false;
};

// Called for each frame; returns false to stop with a failure (it said why).
using FrameSink = std::function<bool(const ReceivedFrame&)>;

// Called before the loop waits for frames (nothing is waiting to be read).
using IdleHook = std::function<bool()>;

int receive_frames(CanPort& port, const ReceiveOptions& options, const sigset_t& unblocked,
                   const FrameSink& sink, const IdleHook& idle) {
  // A flag and a value rather than std::optional: GCC 12 at -O3 for armhf
  // warns (maybe-uninitialized) on the optional's payload.
  const bool has_deadline = options.timeout_seconds.has_value();
  const std::int64_t deadline =
      has_deadline ? clock_ns(CLOCK_MONOTONIC) +
                         static_cast<std::int64_t>(std::ceil(*options.timeout_seconds * 1e9))
                   : 0;
  const auto wanted = options.count.value_or(0);
  std::uint64_t received = 0;
  const auto done = [&] { return options.count && received >= wanted; };

  const auto report_short = [&](const char* why) {
    std::fprintf(stderr, "swarm_can: %s: received %llu of %llu frames\n", why,
                 static_cast<unsigned long long>(received),
                 static_cast<unsigned long long>(wanted));
    return kExitFailure;
  };

  for (;;) {
    // What is waiting, in batches, so that a flooded bus still lets the
    // timeout and a stop signal in.
    ReceivedFrame frame;
    ReadStatus status = ReadStatus::kEmpty;
    for (std::size_t batch = 0; !done() && batch < kReadBatch; ++batch) {
      status = port.read(frame);
      if (status != ReadStatus::kFrame && status != ReadStatus::kErrorFrame)
        break;
      if (frame.timestamp_ns <= 0)
        frame.timestamp_ns = clock_ns(CLOCK_REALTIME);
      if (!sink(frame))
        return kExitFailure;
      ++received;
    }
    if (done())
      return kExitSuccess;
    if (status == ReadStatus::kFailed) {
      std::fprintf(stderr, "swarm_can: reading the port failed: %s\n",
                   std::strerror(port.last_errno()));
      return kExitFailure;
    }
    const bool quiet = status == ReadStatus::kEmpty;
    if (quiet && !idle())
      return kExitFailure;
    if (stop_signal != 0)
      return options.count ? report_short("interrupted") : kExitSuccess;
    timespec wait{};  // zero: only let a pending signal in
    timespec* wait_limit = &wait;
    if (has_deadline) {
      const std::int64_t remaining = deadline - clock_ns(CLOCK_MONOTONIC);
      if (remaining <= 0)
        return options.count ? report_short("timeout") : kExitSuccess;
      if (quiet) {
        wait.tv_sec = static_cast<time_t>(remaining / kNanosecondsPerSecond);
        wait.tv_nsec = static_cast<long>(remaining % kNanosecondsPerSecond);
      }
    } else if (quiet) {
      wait_limit = nullptr;  // until a frame or a signal
    }
    // SIGINT and SIGTERM are blocked everywhere but here: one that came
    // since the last check is handled now, not slept through.
    pollfd readable{port.poll_fd(), POLLIN, 0};
    if (ppoll(&readable, 1, wait_limit, &unblocked) < 0 && errno != EINTR) {
      std::fprintf(stderr, "swarm_can: waiting for frames failed: %s\n", std::strerror(errno));
      return kExitFailure;
    }
  }
}

// The port knows it missed frames (it was read too slowly): say so.
void warn_about_lost_frames(const CanPort& port) {
  if (const std::uint64_t lost = port.counters().rx_lost; lost != 0) {
    std::fprintf(stderr, "swarm_can: the port lost %llu frames (read too slowly)\n",
                 static_cast<unsigned long long>(lost));
  }
}

CanPortOptions receive_port_options(const ReceiveOptions& options) {
  CanPortOptions port_options;
  port_options.error_frames = !options.no_error_frames;
  return port_options;
}

int dump_command(const ReceiveOptions& options) {
  sigset_t unblocked;
  handle_stop_signals(true, &unblocked);
  PortOpening opening = open_port(options.port_uri, receive_port_options(options));
  if (!opening.port)
    return opening.exit_code;
  CanPort& port = *opening.port;
  const std::string_view interface = port.interface_name();
  std::fprintf(stderr, "swarm_can: dumping %s\n", options.port_uri.c_str());

  const auto print = [&](const ReceivedFrame& received) {
    std::array<char, swarm::drivers::kCandumpLineCapacity + 1> line{};
    const std::size_t length = swarm::drivers::format_candump_line(
        received.frame, received.timestamp_ns, interface, std::span(line).first(line.size() - 1));
    if (length == 0) {
      std::fprintf(
          stderr, "swarm_can: cannot print a frame as a candump line: %s\n",
          swarm::drivers::candump_format_problem(received.frame, received.timestamp_ns, interface));
      return false;
    }
    line[length] = '\n';
    if (std::fwrite(line.data(), 1, length + 1, stdout) != length + 1 || std::fflush(stdout) != 0) {
      std::fprintf(stderr, "swarm_can: writing to stdout failed: %s\n", std::strerror(errno));
      return false;
    }
    return true;
  };
  const int code = receive_frames(port, options, unblocked, print, [] { return true; });
  warn_about_lost_frames(port);
  return code;
}

int record_command(const ReceiveOptions& options, const std::string& out_path) {
  sigset_t unblocked;
  handle_stop_signals(true, &unblocked);
  // The port first: a bad URI leaves no (truncated) file behind.
  PortOpening opening = open_port(options.port_uri, receive_port_options(options));
  if (!opening.port)
    return opening.exit_code;
  CanPort& port = *opening.port;
  CandumpWriter log;
  if (!log.open(out_path)) {
    std::fprintf(stderr, "swarm_can: %.*s\n", static_cast<int>(log.error().size()),
                 log.error().data());
    return kExitBadInput;
  }
  const std::string_view interface = port.interface_name();
  std::fprintf(stderr, "swarm_can: recording %s to %s\n", options.port_uri.c_str(),
               out_path.c_str());

  bool reported = false;  // the writer's error stays the same once it failed
  const auto report = [&] {
    std::fprintf(stderr, "swarm_can: %.*s\n", static_cast<int>(log.error().size()),
                 log.error().data());
    reported = true;
  };
  const auto write = [&](const ReceivedFrame& received) {
    const CandumpWriteStatus status = log.write(received, interface);
    if (status != CandumpWriteStatus::kWritten)
      report();
    return status == CandumpWriteStatus::kWritten;
  };
  // Hand what is buffered to the kernel whenever the bus is quiet, so that a
  // killed recorder loses little.
  const auto flush = [&] {
    if (log.flush())
      return true;
    report();
    return false;
  };
  const int code = receive_frames(port, options, unblocked, write, flush);
  warn_about_lost_frames(port);
  if (!log.close()) {
    if (!reported)
      report();
    return kExitFailure;
  }
  std::fprintf(stderr, "swarm_can: recorded %llu frames to %s\n",
               static_cast<unsigned long long>(log.frames_written()), out_path.c_str());
  return code;
}

// --- send -------------------------------------------------------------------

int send_command(const std::string& port_uri, const std::string& token) {
  const auto parsed = swarm::drivers::parse_can_frame_token(token);
  if (!parsed) {
    std::fprintf(stderr, "swarm_can: bad frame '%s': %s (column %zu)\n", token.c_str(),
                 parsed.message, parsed.column);
    return kExitBadInput;
  }
  if (swarm::drivers::is_error_frame(parsed.frame)) {
    std::fprintf(stderr, "swarm_can: bad frame '%s': error frames cannot be sent\n", token.c_str());
    return kExitBadInput;
  }
  CanPortOptions options;
  options.error_frames = false;
  PortOpening opening = open_port(port_uri, options);
  if (!opening.port)
    return opening.exit_code;
  CanPort& port = *opening.port;

  WriteStatus status = port.write(parsed.frame);
  for (int retry = 0; status == WriteStatus::kBusy && retry < swarm::drivers::kReplayBusyRetryLimit;
       ++retry) {
    const timespec pause{0, static_cast<long>(swarm::drivers::kReplayBusyRetryPauseNs)};
    clock_nanosleep(CLOCK_MONOTONIC, 0, &pause, nullptr);
    status = port.write(parsed.frame);
  }
  switch (status) {
    case WriteStatus::kSent:
      return kExitSuccess;
    case WriteStatus::kBusy:
      std::fprintf(stderr, "swarm_can: %s: transmit queue full, frame dropped\n", port_uri.c_str());
      return kExitFailure;
    case WriteStatus::kBusOff:
      std::fprintf(stderr, "swarm_can: %s: bus-off or interface down, frame dropped\n",
                   port_uri.c_str());
      return kExitFailure;
    case WriteStatus::kInvalid:
      std::fprintf(stderr, "swarm_can: bad frame '%s': the port cannot send it\n", token.c_str());
      return kExitBadInput;
    case WriteStatus::kFailed:
      break;
  }
  std::fprintf(stderr, "swarm_can: %s: write failed: %s\n", port_uri.c_str(),
               std::strerror(port.last_errno()));
  return kExitFailure;
}

// --- replay -----------------------------------------------------------------

struct ReplayCommandOptions {
  std::string port_uri;
  std::string log_path;
  bool fast = false;
  std::string interface;
  bool skip_bad_lines = false;
};

void print_error(std::string_view message) {
  std::fprintf(stderr, "swarm_can: %.*s\n", static_cast<int>(message.size()), message.data());
}

int replay_command(const ReplayCommandOptions& options) {
  // Check the whole log before the first frame goes out: a malformed log
  // changes nothing on the bus.
  CandumpReader check;
  if (!check.open(options.log_path)) {
    print_error(check.error());
    return kExitBadInput;
  }
  CandumpReader::Record record;
  for (CandumpReadStatus status = check.next(record); status != CandumpReadStatus::kEnd;
       status = check.next(record)) {
    if (status == CandumpReadStatus::kFailed) {
      print_error(check.error());
      return kExitBadInput;
    }
    if (status == CandumpReadStatus::kBadLine && !options.skip_bad_lines) {
      print_error(check.error());
      return kExitBadInput;
    }
  }

  handle_stop_signals(false, nullptr);
  CanPortOptions port_options;
  port_options.error_frames = false;
  PortOpening opening = open_port(options.port_uri, port_options);
  if (!opening.port)
    return opening.exit_code;

  CandumpReader reader;
  if (!reader.open(options.log_path)) {
    print_error(reader.error());
    return kExitFailure;
  }
  swarm::drivers::ReplayOptions replay;
  replay.timing = options.fast ? swarm::drivers::ReplayTiming::kAsFastAsPossible
                               : swarm::drivers::ReplayTiming::kOriginal;
  replay.interface_filter = options.interface;
  replay.stop_requested = &stop_signal;
  if (options.skip_bad_lines) {
    replay.bad_lines = swarm::drivers::BadLinePolicy::kSkipAndCount;
    replay.on_bad_line = [](std::string_view message) {
      std::fprintf(stderr, "swarm_can: skipped %.*s\n", static_cast<int>(message.size()),
                   message.data());
    };
  }
  const swarm::drivers::ReplayResult result =
      swarm::drivers::replay_candump(reader, *opening.port, replay);
  if (!result) {
    print_error(result.error);
    return kExitFailure;
  }
  const std::uint64_t dropped = result.frames_dropped_busy + result.frames_dropped_bus_off;
  if (dropped + result.frames_refused + result.frames_filtered + result.bad_lines != 0) {
    std::fprintf(stderr,
                 "swarm_can: replayed %llu frames; dropped %llu (busy %llu, bus-off %llu), "
                 "refused by the port %llu, other interfaces %llu, bad lines skipped %llu\n",
                 static_cast<unsigned long long>(result.frames_written),
                 static_cast<unsigned long long>(dropped),
                 static_cast<unsigned long long>(result.frames_dropped_busy),
                 static_cast<unsigned long long>(result.frames_dropped_bus_off),
                 static_cast<unsigned long long>(result.frames_refused),
                 static_cast<unsigned long long>(result.frames_filtered),
                 static_cast<unsigned long long>(result.bad_lines));
  }
  if (result.stopped) {
    std::fprintf(stderr, "swarm_can: interrupted after %llu frames\n",
                 static_cast<unsigned long long>(result.frames_written));
    return kExitFailure;
  }
  return dropped == 0 ? kExitSuccess : kExitFailure;
}

constexpr const char* kFooter = R"(
Ports: socketcan:IFACE (can0, vcan0) or sim:NAME[?key=value&...] (the simulated
bus; its files live in $SWARM_CAN_SIM_DIR, default /dev/shm/swarm-can).
Log lines are candump -L's: (SECONDS.MICROSECONDS) INTERFACE ID#DATA, which
canplayer and log2asc read. Frames are classic CAN: 123#11223344 (standard id),
12345678#11 (extended), 123#R or 123#R4 (remote), 20000040#... (error frame),
'.' may separate bytes; CAN FD (ID##...) is not supported.
There is no --loopback: each command only reads or only writes, so receiving
its own frames never applies (other ports on the bus always receive them).

Exit codes: 0 success; 2 bad usage or bad input (a bad URI or a port that
cannot be opened, a bad frame, an output file that cannot be created, an
unreadable or malformed log: "swarm_can: FILE:LINE: what is wrong"); 1 a
failure while running (the port or a file failed, replayed frames were
dropped, dump/record --count ended by the timeout or a signal before N frames:
"swarm_can: timeout: received K of N frames").)";

void add_receive_options(CLI::App* command, ReceiveOptions& options) {
  command->add_option("--port", options.port_uri, "CAN port URI (socketcan:IFACE, sim:NAME)")
      ->required();
  command
      ->add_option("--count", options.count,
                   "stop after N frames (exit 1 if the timeout or a signal comes first)")
      ->check(CLI::Range(std::uint64_t{1}, std::uint64_t{1'000'000'000}));
  command
      ->add_option("--timeout", options.timeout_seconds,
                   "stop after SECONDS (default: run until N frames or SIGINT/SIGTERM)")
      ->check(CLI::Range(0.0, 1e6));
  command->add_flag("--no-error-frames", options.no_error_frames,
                    "leave out error frames (bus-off, restarted, ...)");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"swarm_can: candump, cansend, record and canplayer for any CAN port URI"};
  app.footer(kFooter);
  app.require_subcommand(1);

  ReceiveOptions dump;
  auto* dump_cmd = app.add_subcommand(
      "dump", "print received frames as candump -L lines on stdout, flushed per line");
  add_receive_options(dump_cmd, dump);

  std::string send_port;
  std::string send_frame;
  auto* send_cmd = app.add_subcommand("send", "write one frame (cansend syntax ID#DATA)");
  send_cmd->add_option("--port", send_port, "CAN port URI (socketcan:IFACE, sim:NAME)")->required();
  send_cmd->add_option("frame", send_frame, "ID#DATA, e.g. 123#DEADBEEF, 12345678#R")->required();

  ReceiveOptions record;
  std::string record_out;
  auto* record_cmd = app.add_subcommand(
      "record", "write received frames to a candump log (SIGINT/SIGTERM stop it cleanly)");
  add_receive_options(record_cmd, record);
  record_cmd->add_option("--out", record_out, "log file to create (truncated if it exists)")
      ->required();

  ReplayCommandOptions replay;
  auto* replay_cmd = app.add_subcommand(
      "replay",
      "play a candump log onto the port with its timing (the whole log is checked first)");
  replay_cmd->add_option("--port", replay.port_uri, "CAN port URI (socketcan:IFACE, sim:NAME)")
      ->required();
  replay_cmd->add_option("log", replay.log_path, "candump log file")->required();
  replay_cmd->add_flag("--fast", replay.fast, "ignore the log's timing: as fast as possible");
  replay_cmd->add_option("--interface", replay.interface,
                         "replay only the lines of this interface");
  replay_cmd->add_flag("--skip-bad-lines", replay.skip_bad_lines,
                       "warn about malformed lines and replay the rest");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitSuccess : kExitBadInput;
  }
  if (*dump_cmd)
    return dump_command(dump);
  if (*send_cmd)
    return send_command(send_port, send_frame);
  if (*record_cmd)
    return record_command(record, record_out);
  return replay_command(replay);
}
