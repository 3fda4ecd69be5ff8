// The network of a multi-host hardware-in-the-loop run: one Linux network
// namespace per robot, joined to a bridge in the plant's namespace by a veth
// pair each, so that DDS traffic between firmware_app processes crosses real
// (virtual) interfaces, multicast discovery included.
//
//     namespace PREFIX-plant (the bridge)     namespace PREFIX-rk, k = 1..N
//   +-------------------------------+        +------------------------------+
//   | lo up                         |        | lo up                        |
//   | br0 198.51.100.1/24           |        | eth0 198.51.100.(10+k)/24    |
//   |   route 224.0.0.0/4 dev br0   |        |   route 224.0.0.0/4 dev eth0 |
//   |   ports veth1 .. vethN        |  veth  |                              |
//   |         vethk ================= pair ===== eth0                       |
//   +-------------------------------+        +------------------------------+
//
// Nothing is connected to the namespace of the caller or to a physical
// interface: traffic stays between these namespaces, on TEST-NET-2
// addresses (DESIGN.md, "Tests and the network"). Needs root (CAP_SYS_ADMIN
// and CAP_NET_ADMIN) and iproute2's `ip`; works inside an `unshare --net`
// namespace too (scripts/in-private-netns.sh), since `ip netns` keeps its
// names in /run/netns, which that namespace shares with the host.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

namespace swarm::sim::hil {

// Robot namespaces per topology: addresses 198.51.100.11 .. .210.
inline constexpr std::size_t kMaxTopologyHosts = 200;
// Longest name prefix: namespace names are PREFIX-plant and PREFIX-rk.
inline constexpr std::size_t kMaxTopologyPrefixLength = 64;

struct NetworkTopologySettings {
  std::size_t hosts = 4;  // robot namespaces, 1..kMaxTopologyHosts
  // Letters, digits, '_' and '-'; empty: "swhil" followed by this process's
  // pid, the form remove_stale_namespaces() recognises after a SIGKILL.
  std::string name_prefix;
};

class NetworkTopology {
 public:
  struct CreateResult {
    std::unique_ptr<NetworkTopology> topology;
    std::string error;
    explicit operator bool() const noexcept { return topology != nullptr; }
  };

  // Builds the namespaces, bridge and veth pairs sketched above. On failure
  // every namespace already made is removed again, and the error names the
  // command that failed and what it wrote to stderr.
  static CreateResult create(const NetworkTopologySettings& settings);

  // "" when this process can build a topology, else why not ("multi-host
  // mode needs root ..."): tests skip on it, the HIL plant reports it.
  static std::string prerequisites_error();

  // Removes namespaces that earlier runs killed before their destructor ran:
  // those named swhil<PID>-* whose PID is not alive. Returns how many.
  // (A PID is judged in this process's PID namespace.)
  static std::size_t remove_stale_namespaces();

  NetworkTopology(const NetworkTopology&) = delete;
  NetworkTopology& operator=(const NetworkTopology&) = delete;
  ~NetworkTopology();  // remove(); errors go to stderr, nothing is thrown

  // Deletes every namespace this object made (which deletes their veth
  // ends); "" or the failures. Idempotent: a namespace that could not be
  // deleted is tried again by the next call. Processes still running inside
  // a namespace keep it (and its links) alive, unnamed, until they exit:
  // stop them first.
  std::string remove() noexcept;

  std::size_t hosts() const noexcept { return hosts_; }
  const std::string& name_prefix() const noexcept { return prefix_; }
  const std::string& plant_namespace() const noexcept { return plant_namespace_; }
  static const char* plant_address() noexcept { return "198.51.100.1"; }
  // Robot k, 1-based; "" when k is not in 1..hosts().
  std::string host_namespace(std::size_t k) const;
  std::string host_address(std::size_t k) const;  // "198.51.100.(10+k)"

  // Takes robot k off the network (up = false) or puts it back, by setting
  // its veth end in the plant namespace down or up: the robot's own eth0
  // keeps its address and routes and just loses carrier, as when a cable is
  // pulled. "" or the error.
  std::string set_host_link(std::size_t k, bool up);

  // argv that runs argv inside robot k's namespace (empty when k is out of
  // range): {"ip", "netns", "exec", NAMESPACE, argv...}. `ip netns exec`
  // gives the program a mount namespace of its own only to remount /sys;
  // /dev/shm stays the host's, so the simulated CAN bus there is shared.
  std::vector<std::string> command_in_host(std::size_t k,
                                           const std::vector<std::string>& argv) const;
  // The same for the plant's namespace (a process there sees every robot).
  std::vector<std::string> command_in_plant(const std::vector<std::string>& argv) const;

 private:
  NetworkTopology(std::string prefix, std::size_t hosts);

  std::string prefix_;
  std::size_t hosts_ = 0;
  std::string plant_namespace_;
  // Namespaces this object made, in creation order; the only ones it deletes.
  std::vector<std::string> made_namespaces_;
};

}  // namespace swarm::sim::hil
