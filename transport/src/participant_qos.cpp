#include "swarm/transport/participant_qos.hpp"

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include <memory>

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

}  // namespace swarm::transport
