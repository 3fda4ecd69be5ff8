// Domain participant QoS for a robot or a tool. `loopback_only` keeps every
// byte on this machine (shared memory plus UDPv4 restricted to 127.0.0.1,
// with 127.0.0.1 as the discovery peer): the setting for runs outside a
// private network namespace (ENGINEERING.md, "Network safety").
#pragma once

#include <cstdint>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <string>

namespace swarm::transport {

// Participants of one domain on one host that loopback-only discovery finds.
inline constexpr std::uint32_t kLoopbackParticipantsPerHost = 64;

struct ParticipantOptions {
  std::string name = "swarm";
  bool loopback_only = true;
  // Shared memory between processes of one host. Off when samples must
  // cross a real interface (multi-namespace tests) or under qemu-user, which
  // does not emulate the robust futexes Fast DDS's shared memory relies on.
  bool shared_memory = true;
};

eprosima::fastdds::dds::DomainParticipantQos make_participant_qos(
    const ParticipantOptions& options);

// True if `address` is "ADDRESS:PORT" (IPv4, port 1..65535).
bool is_discovery_server_address(const std::string& address);

// Makes `qos` a client of the Fast DDS discovery server id 0
// (fast-discovery-server -i 0 -l ADDRESS -p PORT) at `address`, with no
// other discovery peers; false (and `qos` unchanged) if it is malformed.
bool use_discovery_server(eprosima::fastdds::dds::DomainParticipantQos& qos,
                          const std::string& address);

}  // namespace swarm::transport
