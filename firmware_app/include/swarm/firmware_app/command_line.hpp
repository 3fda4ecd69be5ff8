// Command line of the onboard program. Parsing is a pure function so that
// every rejection path is testable; main() only prints and exits.
#pragma once

#include <span>
#include <string>
#include <string_view>

namespace swarm::firmware_app {

struct CommandLine {
  enum class Request { kRun, kHelp, kVersion };
  Request request = Request::kRun;
  std::string config_path;
  bool check_only = false;  // --check: validate the configuration and exit
  std::string stats_path;   // --stats FILE: loop statistics as JSON at exit
  double duration_s = 0.0;  // --duration SECONDS: stop by itself; 0 = until a signal
  // --lifeline FD: an inherited descriptor (a pipe's read end) whose other
  // end the starting process holds; when that end closes (the process
  // exited or was killed) the firmware stops as at SIGTERM. -1: none.
  int lifeline_fd = -1;
};

struct CommandLineResult {
  CommandLine command_line;
  std::string error;  // empty when parsing succeeded
  explicit operator bool() const noexcept { return error.empty(); }
};

// Parses argv[1..]: --config FILE (required to run), --check, --stats FILE,
// --duration SECONDS, --lifeline FD, --help, --version.
CommandLineResult parse_command_line(std::span<const std::string_view> arguments);

std::string usage();
std::string version_text();

}  // namespace swarm::firmware_app
