#include "swarm/transport/participant_qos.hpp"

#include <fastdds/rtps/attributes/ServerAttributes.h>
#include <fastdds/rtps/transport/UDPTransportDescriptor.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <charconv>
#include <fastdds/dds/log/Log.hpp>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <optional>
#include <string_view>
#include <vector>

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

std::uint32_t requested_udp_receive_buffer(const dds::DomainParticipantQos& qos) {
  const auto& transports = qos.transport();
  std::uint32_t largest =
      transports.use_builtin_transports ? transports.listen_socket_buffer_size : 0;
  for (const auto& descriptor : transports.user_transports) {
    if (const auto* udp = dynamic_cast<const rtps::UDPTransportDescriptor*>(descriptor.get()))
      largest = std::max(largest, udp->receiveBufferSize);
  }
  return largest;
}

std::optional<std::uint64_t> kernel_receive_buffer_limit(const std::string& proc_file) {
  std::ifstream in(proc_file);
  std::uint64_t limit = 0;
  if (!(in >> limit))
    return std::nullopt;
  return limit;
}

std::string receive_buffer_warning(std::uint32_t requested, std::uint64_t limit) {
  if (requested == 0 || requested <= limit)
    return {};
  return "the DDS profile asks for UDP receive buffers of " + std::to_string(requested) +
         " bytes, but net.core.rmem_max caps them at " + std::to_string(limit) +
         ": datagrams may be dropped under load (raise it: sysctl -w net.core.rmem_max=" +
         std::to_string(requested) + ")";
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

// ---- DDS Security ----------------------------------------------------------

SecurityFiles security_files_in(const std::string& directory) {
  const std::filesystem::path folder(directory);
  SecurityFiles files;
  files.identity_ca = (folder / "identity_ca.pem").string();
  files.certificate = (folder / "cert.pem").string();
  files.private_key = (folder / "key.pem").string();
  files.permissions_ca = (folder / "permissions_ca.pem").string();
  files.governance = (folder / "governance.p7s").string();
  files.permissions = (folder / "permissions.p7s").string();
  std::error_code error;
  if (const auto crl = folder / "identity_crl.pem"; std::filesystem::is_regular_file(crl, error))
    files.identity_crl = crl.string();
  return files;
}

namespace {

struct SecurityFileField {
  const char* name;
  const std::string SecurityFiles::*path;
};

constexpr std::array<SecurityFileField, 6> kSecurityFileFields{{
    {"identity_ca", &SecurityFiles::identity_ca},
    {"certificate", &SecurityFiles::certificate},
    {"private_key", &SecurityFiles::private_key},
    {"permissions_ca", &SecurityFiles::permissions_ca},
    {"governance", &SecurityFiles::governance},
    {"permissions", &SecurityFiles::permissions},
}};

std::string file_uri(const std::string& path) {
  std::error_code error;
  const auto absolute = std::filesystem::absolute(path, error);
  std::string uri = "file://";
  uri.append(error ? path : absolute.string());
  return uri;
}

}  // namespace

std::string validate(const SecurityFiles& files) {
  if (!files.enabled())
    return {};
  for (const auto& field : kSecurityFileFields) {
    const std::string& path = files.*field.path;
    std::string where = "security.";
    where.append(field.name);
    if (path.empty())
      return where + ": required when security is on (scripts/make-swarm-security.sh makes it)";
    std::error_code error;
    if (!std::filesystem::is_regular_file(path, error))
      return where.append(": no such file: ").append(path);
    if (!std::ifstream(path))
      return where.append(": cannot read ").append(path);
  }
  if (!files.identity_crl.empty()) {
    std::error_code error;
    if (!std::filesystem::is_regular_file(files.identity_crl, error))
      return "security.identity_crl: no such file: " + files.identity_crl;
    if (!std::ifstream(files.identity_crl))
      return "security.identity_crl: cannot read " + files.identity_crl;
  }
  return {};
}

void enable_security(dds::DomainParticipantQos& qos, const SecurityFiles& files) {
  auto& properties = qos.properties().properties();
  const auto set = [&properties](const std::string& name, const std::string& value) {
    for (auto& property : properties) {
      if (property.name() == name) {
        property.value(value);
        return;
      }
    }
    properties.emplace_back(name, value);
  };
  const std::string auth = "dds.sec.auth.builtin.PKI-DH.";
  const std::string access = "dds.sec.access.builtin.Access-Permissions.";
  set("dds.sec.auth.plugin", "builtin.PKI-DH");
  set(auth + "identity_ca", file_uri(files.identity_ca));
  set(auth + "identity_certificate", file_uri(files.certificate));
  set(auth + "private_key", file_uri(files.private_key));
  if (!files.identity_crl.empty())
    set(auth + "identity_crl", file_uri(files.identity_crl));
  set("dds.sec.access.plugin", "builtin.Access-Permissions");
  set(access + "permissions_ca", file_uri(files.permissions_ca));
  set(access + "governance", file_uri(files.governance));
  set(access + "permissions", file_uri(files.permissions));
  set("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
}

bool has_security(const dds::DomainParticipantQos& qos) {
  for (const auto& property : qos.properties().properties()) {
    if (property.name() == "dds.sec.auth.plugin")
      return true;
  }
  return false;
}

namespace {

// What DdsLogCapture collects, shared by the capture objects and the
// consumer that Fast DDS's log owns (should something clear the log's
// consumers later, captures see nothing instead of a deleted consumer).
struct SecurityLogState {
  std::atomic<int> active{0};
  std::mutex mutex;
  std::vector<std::string> messages;
};

class SecurityLogConsumer final : public dds::LogConsumer {
 public:
  explicit SecurityLogConsumer(std::shared_ptr<SecurityLogState> state)
      : state_(std::move(state)) {}
  void Consume(const dds::Log::Entry& entry) override {
    if (state_->active.load() == 0)
      return;
    const std::string_view category(entry.context.category != nullptr ? entry.context.category
                                                                      : "");
    if (category.find("SECURITY") == std::string_view::npos)
      return;
    const std::lock_guard<std::mutex> lock(state_->mutex);
    if (state_->messages.size() < 64)
      state_->messages.push_back(entry.message);
  }

 private:
  std::shared_ptr<SecurityLogState> state_;
};

SecurityLogState& security_log_state() {
  static const std::shared_ptr<SecurityLogState> state = [] {
    auto shared = std::make_shared<SecurityLogState>();
    dds::Log::RegisterConsumer(std::make_unique<SecurityLogConsumer>(shared));
    return shared;
  }();
  return *state;
}

}  // namespace

DdsLogCapture::DdsLogCapture() {
  SecurityLogState& state = security_log_state();
  const std::lock_guard<std::mutex> lock(state.mutex);
  if (state.active.fetch_add(1) == 0)
    state.messages.clear();
}

DdsLogCapture::~DdsLogCapture() {
  security_log_state().active.fetch_sub(1);
}

std::string DdsLogCapture::security_messages(std::size_t limit) const {
  dds::Log::Flush();
  SecurityLogState& state = security_log_state();
  std::string text;
  const std::lock_guard<std::mutex> lock(state.mutex);
  std::vector<std::string_view> seen;
  for (const auto& message : state.messages) {
    std::string_view line(message);
    while (!line.empty() && (line.back() == '\n' || line.back() == ' '))
      line.remove_suffix(1);
    if (line.empty() || std::find(seen.begin(), seen.end(), line) != seen.end())
      continue;
    seen.push_back(line);
    if (!text.empty())
      text.append("; ");
    text.append(line);
    if (text.size() >= limit) {
      text.resize(limit);
      text.append("...");
      break;
    }
  }
  return text;
}

std::string security_refusal(const SecurityFiles& files, const DdsLogCapture& log) {
  std::string reason = check_security_files(files);
  const std::string logged = log.security_messages();
  if (!logged.empty()) {
    if (!reason.empty())
      reason.append("; ");
    reason.append(logged);
  }
  return reason;
}

}  // namespace swarm::transport
