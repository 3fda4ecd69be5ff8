// The onboard controller program. Today it parses its command line; the
// control loop, drivers and transport wiring arrive with the firmware_app
// issue, and until then running with --config reports that plainly.
#include <cstdio>
#include <string_view>
#include <vector>

#include "swarm/firmware_app/command_line.hpp"

int main(int argc, char** argv) {
  const std::vector<std::string_view> arguments(argv + 1, argv + argc);
  const auto parsed = swarm::firmware_app::parse_command_line(arguments);
  if (!parsed) {
    std::fprintf(stderr, "firmware_app: %s\n%s", parsed.error.c_str(),
                 swarm::firmware_app::usage().c_str());
    return 2;
  }
  using Request = swarm::firmware_app::CommandLine::Request;
  switch (parsed.command_line.request) {
    case Request::kHelp:
      std::fputs(swarm::firmware_app::usage().c_str(), stdout);
      return 0;
    case Request::kVersion:
      std::fputs(swarm::firmware_app::version_text().c_str(), stdout);
      return 0;
    case Request::kRun:
      break;
  }
  std::fprintf(stderr,
               "firmware_app: the control loop is not built yet (see the firmware_app issue); "
               "config '%s' was not read\n",
               parsed.command_line.config_path.c_str());
  return 3;
}
