#include "swarm/firmware_app/command_line.hpp"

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
    result.error = "unknown argument '" + std::string(argument) + "'";
    return result;
  }
  if (result.command_line.config_path.empty())
    result.error = "missing --config FILE";
  return result;
}

std::string usage() {
  return "usage: firmware_app --config FILE\n"
         "       firmware_app --help | --version\n";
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
