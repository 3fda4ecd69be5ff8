#include "swarm/firmware_app/command_line.hpp"

#include <cerrno>
#include <cstdlib>

namespace swarm::firmware_app {

CommandLineResult parse_command_line(std::span<const std::string_view> arguments) {
  CommandLineResult result;
  for (std::size_t i = 0; i < arguments.size(); ++i) {
    const std::string_view argument = arguments[i];
    if (argument == "--help" || argument == "-h") {
      result.command_line.request = CommandLine::Request::kHelp;
      return result;
    }
    if (argument == "--version") {
      result.command_line.request = CommandLine::Request::kVersion;
      return result;
    }
    if (argument == "--config") {
      if (i + 1 >= arguments.size() || arguments[i + 1].empty()) {
        result.error = "--config needs a file name";
        return result;
      }
      result.command_line.config_path = std::string(arguments[++i]);
      continue;
    }
    if (argument.starts_with("--config=")) {
      result.command_line.config_path = std::string(argument.substr(9));
      if (result.command_line.config_path.empty()) {
        result.error = "--config needs a file name";
        return result;
      }
      continue;
    }
    if (argument == "--check") {
      result.command_line.check_only = true;
      continue;
    }
    // --stats FILE and --duration SECONDS take a value, also as --key=value.
    const auto value_of = [&](std::string_view key, std::string& value) {
      if (argument == key) {
        if (i + 1 >= arguments.size() || arguments[i + 1].empty()) {
          result.error = std::string(key) + " needs a value";
          return true;
        }
        value = std::string(arguments[++i]);
        return true;
      }
      if (argument.starts_with(std::string(key) + "=")) {
        value = std::string(argument.substr(key.size() + 1));
        if (value.empty())
          result.error = std::string(key) + " needs a value";
        return true;
      }
      return false;
    };
    std::string duration;
    if (value_of("--stats", result.command_line.stats_path)) {
      if (!result.error.empty())
        return result;
      continue;
    }
    if (value_of("--duration", duration)) {
      if (!result.error.empty())
        return result;
      char* end = nullptr;
      const double seconds = std::strtod(duration.c_str(), &end);
      if (end == duration.c_str() || *end != '\0' || !(seconds > 0.0) || seconds > 1e9) {
        result.error = "--duration: '" + duration + "' is not a number of seconds > 0";
        return result;
      }
      result.command_line.duration_s = seconds;
      continue;
    }
    std::string lifeline;
    if (value_of("--lifeline", lifeline)) {
      if (!result.error.empty())
        return result;
      char* end = nullptr;
      errno = 0;
      const long fd = std::strtol(lifeline.c_str(), &end, 10);
      // 0-2 are the standard streams, never a lifeline.
      if (end == lifeline.c_str() || *end != '\0' || errno != 0 || fd < 3 || fd > 1'000'000) {
        result.error = "--lifeline: '" + lifeline + "' is not a file descriptor number >= 3";
        return result;
      }
      result.command_line.lifeline_fd = static_cast<int>(fd);
      continue;
    }
    result.error = "unknown argument '" + std::string(argument) + "'";
    return result;
  }
  if (result.command_line.config_path.empty())
    result.error = "missing --config FILE";
  return result;
}

std::string usage() {
  return "usage: firmware_app --config FILE [--check] [--stats FILE] [--duration SECONDS]\n"
         "                    [--lifeline FD]\n"
         "       firmware_app --help | --version\n"
         "  --config FILE       the robot's YAML configuration (firmware_app/config/robot.yaml)\n"
         "  --check             validate the configuration and exit (0: usable, 2: not)\n"
         "  --stats FILE        write the loop statistics as JSON at exit\n"
         "  --duration SECONDS  stop by itself after this long (as at SIGTERM)\n"
         "  --lifeline FD       an inherited pipe's read end: stop (as at SIGTERM) when its\n"
         "                      write end closes (the starting process ended or was killed)\n"
         "Runs until SIGTERM or SIGINT; saves the population every save interval and at exit.\n"
         "Exit codes: 0 stopped cleanly, 1 failed at start-up or while running, 2 bad\n"
         "command line or configuration.\n";
}

std::string version_text() {
#if defined(__aarch64__)
  constexpr std::string_view arch = "aarch64";
#elif defined(__arm__)
  constexpr std::string_view arch = "armhf";
#elif defined(__x86_64__)
  constexpr std::string_view arch = "x86_64";
#else
  constexpr std::string_view arch = "unknown";
#endif
  return "firmware_app " SWARM_VERSION " (" + std::string(arch) + ")\n";
}

}  // namespace swarm::firmware_app
