// Fuzzes the sim: URI parser (a user's flag or config value): it must never
// crash, and whatever it accepts must be a valid bus name and a valid model.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "swarm/drivers/sim_can_bus.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  std::string name;
  swarm::drivers::SimCanPortSettings settings;
  const std::string error = swarm::drivers::SimCanPort::parse_uri(text, name, settings);
  if (!error.empty())
    return 0;
  if (name.empty() || name.size() > swarm::drivers::kSimBusNameLength)
    std::abort();
  if (name.find('/') != std::string::npos || name.front() == '.')
    std::abort();
  if (settings.apply_model && !swarm::drivers::validate(settings.model).empty())
    std::abort();
  return 0;
}
