// Fuzzes firmware_app's command-line parser: the input is split at NUL bytes
// into arguments. Any argument list gives a parsed command line or an error
// message, never a crash; a run request always names a config file.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>
#include <vector>

#include "swarm/firmware_app/command_line.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  std::vector<std::string_view> arguments;
  std::size_t start = 0;
  for (std::size_t i = 0; i <= text.size(); ++i) {
    if (i == text.size() || text[i] == '\0') {
      arguments.push_back(text.substr(start, i - start));
      start = i + 1;
    }
  }
  const auto parsed = swarm::firmware_app::parse_command_line(arguments);
  if (parsed) {
    const auto& c = parsed.command_line;
    if (c.request == swarm::firmware_app::CommandLine::Request::kRun &&
        (c.config_path.empty() || c.duration_s < 0.0))
      std::abort();
  } else if (parsed.error.empty()) {
    std::abort();
  }
  return 0;
}
