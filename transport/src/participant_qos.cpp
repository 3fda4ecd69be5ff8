#include "swarm/transport/participant_qos.hpp"

#include <fastdds/rtps/attributes/ServerAttributes.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include <charconv>
#include <memory>
#include <optional>

namespace swarm::transport {

namespace dds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastdds::rtps;

dds::DomainParticipantQos make_participant_qos(const ParticipantOptions& options) {
  dds::DomainParticipantQos qos = dds::PARTICIPANT_QOS_DEFAULT;
  qos.name(options.name);
  if (!options.loopback_only)
    return qos;

  auto& transports = qos.transport();
  transports.use_builtin_transports = false;
  if (options.shared_memory) {
    transports.user_transports.push_back(std::make_shared<rtps::SharedMemTransportDescriptor>());
  }
  auto udp = std::make_shared<rtps::UDPv4TransportDescriptor>();
  udp->interfaceWhiteList.emplace_back("127.0.0.1");
  // Discovery announcements go to the ports of participant ids
  // 0..maxInitialPeersRange-1 on 127.0.0.1: room for a swarm's robots and
  // tools on one host (the default, 4, is too few for 16 robot processes).
  udp->maxInitialPeersRange = kLoopbackParticipantsPerHost;
  transports.user_transports.push_back(udp);

  // Discovery by unicast to 127.0.0.1: no multicast needs to leave the host.
  eprosima::fastrtps::rtps::Locator_t peer;
  eprosima::fastrtps::rtps::IPLocator::setIPv4(peer, 127, 0, 0, 1);
  peer.kind = LOCATOR_KIND_UDPv4;
  qos.wire_protocol().builtin.initialPeersList.push_back(peer);
  return qos;
}

namespace {

// The GUID prefix of Fast DDS discovery server id 0 (fast-discovery-server -i 0).
constexpr const char* kDiscoveryServerZeroPrefix = "44.53.00.5f.45.50.52.4f.53.49.4d.41";

std::optional<eprosima::fastrtps::rtps::Locator_t> parse_server(const std::string& text) {
  const auto colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0)
    return std::nullopt;
  unsigned port = 0;
  const char* first = text.data() + colon + 1;
  const char* last = text.data() + text.size();
  const auto [end, error] = std::from_chars(first, last, port);
  if (error != std::errc{} || end != last || port == 0 || port > 65535)
    return std::nullopt;
  eprosima::fastrtps::rtps::Locator_t locator;
  locator.kind = LOCATOR_KIND_UDPv4;
  if (!eprosima::fastrtps::rtps::IPLocator::setIPv4(locator, text.substr(0, colon)))
    return std::nullopt;
  locator.port = port;
  return locator;
}

}  // namespace

bool is_discovery_server_address(const std::string& address) {
  return parse_server(address).has_value();
}

bool use_discovery_server(dds::DomainParticipantQos& qos, const std::string& address) {
  const auto locator = parse_server(address);
  if (!locator)
    return false;
  rtps::RemoteServerAttributes server;
  server.ReadguidPrefix(kDiscoveryServerZeroPrefix);
  server.metatrafficUnicastLocatorList.push_back(*locator);
  auto& discovery = qos.wire_protocol().builtin.discovery_config;
  discovery.discoveryProtocol = eprosima::fastrtps::rtps::DiscoveryProtocol_t::CLIENT;
  discovery.m_DiscoveryServers.push_back(server);
  qos.wire_protocol().builtin.initialPeersList.clear();
  return true;
}

}  // namespace swarm::transport
