// Domain participant QoS for a robot or a tool. `loopback_only` keeps every
// byte on this machine (shared memory plus UDPv4 restricted to 127.0.0.1,
// with 127.0.0.1 as the discovery peer): the setting for runs outside a
// private network namespace (ENGINEERING.md, "Network safety").
#pragma once

#include <cstddef>
#include <cstdint>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <optional>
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

// ---- Socket buffers --------------------------------------------------------
// The largest UDP receive buffer (bytes) that `qos` asks for: its UDP
// transports' receiveBufferSize, or listen_socket_buffer_size where it uses
// Fast DDS's builtin transports. 0 when it leaves them to the kernel.
std::uint32_t requested_udp_receive_buffer(const eprosima::fastdds::dds::DomainParticipantQos& qos);

// The kernel's cap on what a socket may ask for its receive buffer
// (net.core.rmem_max, bytes), from `proc_file`; nullopt where it cannot be
// read.
std::optional<std::uint64_t> kernel_receive_buffer_limit(
    const std::string& proc_file = "/proc/sys/net/core/rmem_max");

// Empty when `requested` bytes fit under `limit` (or nothing is requested);
// otherwise a warning naming both and the sysctl that raises the limit: the
// kernel gives the smaller size without an error, and a process that falls
// behind for a moment then drops datagrams (README, "Rule sharing over
// DDS").
std::string receive_buffer_warning(std::uint32_t requested, std::uint64_t limit);

// ---- DDS Security (issue #10) ---------------------------------------------
// The files of one participant's identity for the Fast DDS security plugins:
// authentication builtin.PKI-DH, access control builtin.Access-Permissions
// and cryptography builtin.AES-GCM-GMAC. scripts/make-swarm-security.sh
// makes them, one folder per robot. All empty: security off.
struct SecurityFiles {
  std::string identity_ca;     // PEM certificate of the authority that signs identities
  std::string certificate;     // this participant's PEM identity certificate
  std::string private_key;     // its PEM private key (unencrypted: keep the file 0600)
  std::string permissions_ca;  // PEM certificate of the authority that signs the documents
  std::string governance;      // the swarm's signed (S/MIME) governance document
  std::string permissions;     // this participant's signed permissions document
  // Optional: identity_ca's PEM certificate revocation list. With it the
  // plugins refuse every identity it revokes (a peer's, and this
  // participant's own), and every identity at all once it has expired.
  std::string identity_crl;

  [[nodiscard]] bool enabled() const noexcept {
    return !identity_ca.empty() || !certificate.empty() || !private_key.empty() ||
           !permissions_ca.empty() || !governance.empty() || !permissions.empty();
  }
};

// The standard file names in one identity folder: identity_ca.pem,
// cert.pem, key.pem, permissions_ca.pem, governance.p7s, permissions.p7s,
// and identity_crl.pem if the folder has one
// (make-swarm-security.sh revoke|crl).
SecurityFiles security_files_in(const std::string& directory);

// Empty if `files` is off (all empty) or every file is named and is a
// readable regular file (identity_crl: if named); else what is wrong,
// naming the field and path.
std::string validate(const SecurityFiles& files);

// Empty if OpenSSL finds nothing wrong with `files` (or they are off); else
// why the security plugins refuse them, naming the field: the certificate
// is expired, not yet valid or not issued by identity_ca's authority, the
// key is not the certificate's, a document is not signed by
// permissions_ca's, or the revocation list is not identity_ca's, has
// expired or revokes the certificate. (What is inside the documents is Fast DDS's to judge:
// its refusal reasons are in its log, see DdsLogCapture.)
std::string check_security_files(const SecurityFiles& files);

// Empty unless something of `files` that is valid now stops being valid
// within `days`: the certificate's end of validity, or the revocation
// list's next update (past it the plugins refuse every identity). Else one
// line per file, naming the field, the date and what to do. Files that
// cannot be read are check_security_files' to name.
std::string security_expiry_warnings(const SecurityFiles& files, int days);

// Sets the participant properties that enable the three plugins with
// `files` (absolute file:// URIs). `files` must be valid and enabled.
void enable_security(eprosima::fastdds::dds::DomainParticipantQos& qos, const SecurityFiles& files);

// True if `qos` has the security plugins enabled.
bool has_security(const eprosima::fastdds::dds::DomainParticipantQos& qos);

// Collects the Fast DDS log's entries of the security plugins while it lives:
// creating a secure participant reports why an identity or a document is
// refused only there. The first capture adds a consumer to Fast DDS's log
// for the rest of the process (the other consumers stay); captures may
// overlap (each sees every entry of its lifetime). Not for the control loop.
class DdsLogCapture {
 public:
  DdsLogCapture();
  ~DdsLogCapture();
  DdsLogCapture(const DdsLogCapture&) = delete;
  DdsLogCapture& operator=(const DdsLogCapture&) = delete;
  // The captured security entries ("; "-separated, at most `limit` characters).
  [[nodiscard]] std::string security_messages(std::size_t limit = 600) const;
};

// Why the security plugins refused `files`' participant or its endpoints:
// OpenSSL's verdict (check_security_files) first, since Fast DDS logs some
// refusals (an expired certificate among them) with no reason, then the
// SECURITY entries `log` captured; "" if neither says anything.
std::string security_refusal(const SecurityFiles& files, const DdsLogCapture& log);

}  // namespace swarm::transport
