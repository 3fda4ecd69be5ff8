#include "swarm/drivers/can_port.hpp"

#include "swarm/drivers/sim_can_bus.hpp"
#include "swarm/drivers/socketcan_port.hpp"

namespace swarm::drivers {

CanPortOpenResult open_can_port(std::string_view uri, const CanPortOptions& options) {
  CanPortOpenResult result;
  const auto colon = uri.find(':');
  if (colon == std::string_view::npos) {
    result.error = "CAN port URI '" + std::string(uri) +
                   "' has no scheme; expected socketcan:IFACE or sim:NAME";
    return result;
  }
  const std::string_view scheme = uri.substr(0, colon);
  const std::string_view rest = uri.substr(colon + 1);
  if (scheme == "socketcan") {
    auto opened = SocketCanPort::open(rest, options);
    result.port = std::move(opened.port);
    result.error = std::move(opened.error);
    return result;
  }
  if (scheme == "sim") {
    std::string name;
    SimCanPortSettings settings;
    if (std::string error = SimCanPort::parse_uri(rest, name, settings); !error.empty()) {
      result.error = "CAN port URI '" + std::string(uri) + "': " + error;
      return result;
    }
    auto opened = SimCanPort::open(name, options, settings);
    result.port = std::move(opened.port);
    result.error = std::move(opened.error);
    return result;
  }
  result.error = "CAN port URI '" + std::string(uri) + "' has unknown scheme '" +
                 std::string(scheme) + "'; expected socketcan or sim";
  return result;
}

}  // namespace swarm::drivers
