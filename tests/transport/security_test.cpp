// DDS Security in transport (issue #10): SecurityFiles (the standard names
// of an identity folder, validation naming the field, the Fast DDS
// properties it sets), check_security_files' verdicts on identities made
// by scripts/make-swarm-security.sh (valid, expired, not yet valid, another
// authority's, a key that is not the certificate's, documents signed by
// another authority), and SwarmNode with security: two robots exchange a
// rule in one process, an expired identity or another swarm's permissions
// are refused with the reason, and the control-loop side still allocates
// nothing.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <thread>

#include "allocation_counter.hpp"
#include "navigation_rule.hpp"
#include "swarm/transport/participant_qos.hpp"
#include "swarm/transport/swarm_node.hpp"

// Under AddressSanitizer: the revoked robot's refused handshakes leak in
// Fast DDS 2.9.1's authentication plugin (PKIDH), as refused handshakes of
// another authority's participants do in swarm_security
// (tests/support/lsan_fastdds_security.supp, the same suppression). The
// full unwinder is needed to see the plugin's frames under libcrypto's.
// gtest_discover_tests carries one ENVIRONMENT entry only, so the test
// binary says it itself. Without a sanitizer nothing calls these.
extern "C" const char* __asan_default_options() {  // NOLINT(bugprone-reserved-identifier)
  return "fast_unwind_on_malloc=0";
}
extern "C" const char* __lsan_default_suppressions() {  // NOLINT(bugprone-reserved-identifier)
  return "leak:eprosima::fastrtps::rtps::security::PKIDH::\n";
}

namespace swarm::transport {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

constexpr std::uint32_t kSecureDomain = 58;
const std::string kSwarm = "secure-test";

// The material, made once for the suite by the project's script.
class SecurityMaterial : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = fs::temp_directory_path() / ("transport-security-" + std::to_string(::getpid()));
    fs::remove_all(root_);
    fs::create_directories(root_);
    const std::string swarm = (root_ / "swarm").string();
    const std::string init = " --swarm " + kSwarm + " --domain " + std::to_string(kSecureDomain);
    made_ = run_script("init --out " + swarm + init + " --robots 2") &&
            run_script("robot --out " + swarm +
                       " --robot 3 --not-before 2020-01-01 --not-after 2020-01-02") &&
            run_script("robot --out " + swarm +
                       " --robot 4 --not-before '2100-01-01' --not-after '2100-01-02'") &&
            run_script("robot --out " + swarm + " --robot 5 --swarm other-swarm") &&
            run_script("init --out " + (root_ / "foreign").string() + init + " --robots 1") &&
            // A third swarm whose authority revoked robot-3 (its list is in
            // every folder of that swarm as identity_crl.pem).
            run_script("init --out " + (root_ / "revoking").string() + init + " --robots 3") &&
            run_script("revoke --out " + (root_ / "revoking").string() + " --name robot-3") &&
            // A fourth whose authority has issued a list that revokes nobody yet.
            run_script("init --out " + (root_ / "live").string() + init + " --robots 3") &&
            run_script("crl --out " + (root_ / "live").string());
  }
  static void TearDownTestSuite() {
    std::error_code error;
    fs::remove_all(root_, error);
  }
  void SetUp() override { ASSERT_TRUE(made_) << "make-swarm-security.sh failed: see its log"; }

  static std::string identity(const std::string& authority, const std::string& name) {
    return (root_ / authority / name).string();
  }
  // A copy of `name`'s folder with `file` replaced by `replacement`.
  static std::string altered(const std::string& name, const std::string& file,
                             const std::string& replacement) {
    const fs::path copy = root_ / ("altered-" + name + "-" + file);
    fs::remove_all(copy);
    fs::copy(root_ / "swarm" / name, copy);
    fs::copy_file(replacement, copy / file, fs::copy_options::overwrite_existing);
    return copy.string();
  }

  static SwarmNodeConfig node_config(std::uint16_t robot, const std::string& folder) {
    SwarmNodeConfig config;
    config.robot_id = robot;
    config.domain_id = kSecureDomain;
    config.partition = kSwarm;
    config.profiles_file = SWARM_PROFILES_FILE;
    config.rule_limits.condition_length = 22;
    config.rule_limits.actions = 7;
    config.security = security_files_in(folder);
    return config;
  }

  // Runs the project's script with `arguments` (its output in the log).
  static bool run_script(const std::string& arguments) {
    return std::system((std::string(SWARM_MAKE_SWARM_SECURITY) + " " + arguments + " >> " +
                        (root_ / "script.log").string() + " 2>&1")
                           .c_str()) == 0;
  }

  static inline fs::path root_;
  static inline bool made_ = false;
};

TEST(SecurityFiles, StandardNamesOfAnIdentityFolder) {
  const SecurityFiles files = security_files_in("/etc/swarm/robot-3");
  EXPECT_EQ(files.identity_ca, "/etc/swarm/robot-3/identity_ca.pem");
  EXPECT_EQ(files.certificate, "/etc/swarm/robot-3/cert.pem");
  EXPECT_EQ(files.private_key, "/etc/swarm/robot-3/key.pem");
  EXPECT_EQ(files.permissions_ca, "/etc/swarm/robot-3/permissions_ca.pem");
  EXPECT_EQ(files.governance, "/etc/swarm/robot-3/governance.p7s");
  EXPECT_EQ(files.permissions, "/etc/swarm/robot-3/permissions.p7s");
  EXPECT_TRUE(files.enabled());
  EXPECT_FALSE(SecurityFiles{}.enabled());
}

// identity_crl.pem is picked up only as a file (as firmware_app's
// dds.security.directory does): a directory of that name is not a list.
TEST(SecurityFiles, TheRevocationListIsTakenOnlyWhenItIsAFile) {
  const fs::path folder =
      fs::temp_directory_path() / ("swarm-crl-pickup-" + std::to_string(::getpid()));
  fs::remove_all(folder);
  fs::create_directories(folder / "identity_crl.pem");
  EXPECT_EQ(security_files_in(folder.string()).identity_crl, "");
  fs::remove(folder / "identity_crl.pem");
  std::ofstream(folder / "identity_crl.pem") << "x";
  EXPECT_EQ(security_files_in(folder.string()).identity_crl,
            (folder / "identity_crl.pem").string());
  fs::remove_all(folder);
}

TEST(SecurityFiles, ValidationNamesTheFieldAndPath) {
  EXPECT_EQ(validate(SecurityFiles{}), "");  // off
  SecurityFiles partial;
  partial.certificate = "/no/such/cert.pem";
  EXPECT_EQ(validate(partial),
            "security.identity_ca: required when security is on (scripts/make-swarm-security.sh "
            "makes it)");
  const SecurityFiles missing = security_files_in("/no/such/folder");
  EXPECT_EQ(validate(missing),
            "security.identity_ca: no such file: /no/such/folder/identity_ca.pem");
  SwarmNodeConfig config;
  config.profiles_file = SWARM_PROFILES_FILE;
  config.security = missing;
  EXPECT_EQ(validate(config), validate(missing));
  EXPECT_FALSE(SwarmNode::create(config));
}

TEST_F(SecurityMaterial, EnablingSetsThePluginsWithAbsoluteFileUris) {
  eprosima::fastdds::dds::DomainParticipantQos qos;
  EXPECT_FALSE(has_security(qos));
  const std::string folder = identity("swarm", "robot-1");
  enable_security(qos, security_files_in(folder));
  EXPECT_TRUE(has_security(qos));
  const auto value = [&](const std::string& name) -> std::string {
    for (const auto& property : qos.properties().properties()) {
      if (property.name() == name)
        return property.value();
    }
    return "<absent>";
  };
  EXPECT_EQ(value("dds.sec.auth.plugin"), "builtin.PKI-DH");
  EXPECT_EQ(value("dds.sec.access.plugin"), "builtin.Access-Permissions");
  EXPECT_EQ(value("dds.sec.crypto.plugin"), "builtin.AES-GCM-GMAC");
  EXPECT_EQ(value("dds.sec.auth.builtin.PKI-DH.identity_certificate"),
            "file://" + folder + "/cert.pem");
  EXPECT_EQ(value("dds.sec.auth.builtin.PKI-DH.private_key"), "file://" + folder + "/key.pem");
  EXPECT_EQ(value("dds.sec.access.builtin.Access-Permissions.governance"),
            "file://" + folder + "/governance.p7s");
  // Enabling twice replaces, never duplicates.
  const auto count = qos.properties().properties().size();
  enable_security(qos, security_files_in(folder));
  EXPECT_EQ(qos.properties().properties().size(), count);
}

TEST_F(SecurityMaterial, CheckFindsNothingWrongWithAValidIdentity) {
  EXPECT_EQ(check_security_files(security_files_in(identity("swarm", "robot-1"))), "");
  EXPECT_EQ(check_security_files(security_files_in(identity("swarm", "monitor"))), "");
  EXPECT_EQ(check_security_files(SecurityFiles{}), "");
}

TEST_F(SecurityMaterial, CheckNamesWhatIsWrong) {
  const auto verdict = [](const std::string& folder) {
    return check_security_files(security_files_in(folder));
  };
  EXPECT_NE(verdict(identity("swarm", "robot-3"))
                .find("certificate has expired (not after "
                      "2020-01-02 00:00:00 UTC)"),
            std::string::npos);
  EXPECT_NE(verdict(identity("swarm", "robot-4")).find("certificate is not yet valid"),
            std::string::npos);
  const std::string foreign_cert =
      altered("robot-1", "cert.pem", identity("foreign", "robot-1") + "/cert.pem");
  EXPECT_NE(verdict(foreign_cert).find("not issued by security.identity_ca's authority"),
            std::string::npos)
      << verdict(foreign_cert);
  const std::string wrong_key =
      altered("robot-1", "key.pem", identity("swarm", "robot-2") + "/key.pem");
  EXPECT_NE(verdict(wrong_key).find("security.private_key: "), std::string::npos);
  EXPECT_NE(verdict(wrong_key).find("is not the key of"), std::string::npos);
  const std::string foreign_governance =
      altered("robot-1", "governance.p7s", identity("foreign", "robot-1") + "/governance.p7s");
  EXPECT_NE(verdict(foreign_governance)
                .find("security.governance: " + foreign_governance +
                      "/governance.p7s is not signed by security.permissions_ca's authority"),
            std::string::npos)
      << verdict(foreign_governance);
  const std::string not_a_certificate =
      altered("robot-1", "identity_ca.pem", identity("swarm", "robot-1") + "/permissions.xml");
  EXPECT_NE(verdict(not_a_certificate).find("security.identity_ca: "), std::string::npos);
  EXPECT_NE(verdict(not_a_certificate).find("is not a PEM certificate"), std::string::npos);
}

TEST_F(SecurityMaterial, TwoRobotsExchangeARuleOverDdsSecurity) {
  auto first = SwarmNode::create(node_config(1, identity("swarm", "robot-1")));
  ASSERT_TRUE(first) << first.error;
  auto second = SwarmNode::create(node_config(2, identity("swarm", "robot-2")));
  ASSERT_TRUE(second) << second.error;
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (!first.node->members().contains(2) || !second.node->members().contains(1)) {
    ASSERT_LT(std::chrono::steady_clock::now(), deadline) << "the robots never met";
    std::this_thread::sleep_for(10ms);
  }
  const core::SharedRule rule = testing::navigation_rule(4, 321.0);
  core::SharedRule received;
  bool taken = false;
  {
    // The control-loop side allocates nothing with security on either.
    const long before = swarm::testing::heap_operations_on_this_thread();
    ASSERT_TRUE(first.node->publish_rule(rule));
    for (int i = 0; i < 3000 && !taken; ++i) {
      taken = second.node->take_rule(received);
      if (!taken)
        std::this_thread::sleep_for(1ms);
    }
    EXPECT_EQ(swarm::testing::heap_operations_on_this_thread() - before, 0);
  }
  ASSERT_TRUE(taken) << "the rule never arrived";
  EXPECT_EQ(received.origin_robot, 1);
  EXPECT_EQ(received.prediction, 321.0);
  EXPECT_EQ(received.action, 4);
}

TEST_F(SecurityMaterial, RefusedIdentitiesSayWhy) {
  const auto expired = SwarmNode::create(node_config(3, identity("swarm", "robot-3")));
  ASSERT_FALSE(expired);
  EXPECT_NE(expired.error.find("cannot create the DDS participant"), std::string::npos);
  EXPECT_NE(expired.error.find("certificate has expired"), std::string::npos) << expired.error;
  // Permissions for another swarm: the writers of this one are refused.
  const auto other_swarm = SwarmNode::create(node_config(5, identity("swarm", "robot-5")));
  ASSERT_FALSE(other_swarm);
  EXPECT_NE(other_swarm.error.find("cannot create the writers"), std::string::npos)
      << other_swarm.error;
  EXPECT_NE(other_swarm.error.find("partition"), std::string::npos) << other_swarm.error;
  // As a listener it may not even read.
  SwarmNodeConfig listener = node_config(5, identity("swarm", "robot-5"));
  listener.listen_only = true;
  const auto reader = SwarmNode::create(listener);
  ASSERT_FALSE(reader);
  EXPECT_NE(reader.error.find("cannot create the readers"), std::string::npos) << reader.error;
  // The monitor identity listens; it may not write, and as a listener it has no writers.
  SwarmNodeConfig monitor = node_config(200, identity("swarm", "monitor"));
  monitor.listen_only = true;
  EXPECT_TRUE(SwarmNode::create(monitor));
  monitor.listen_only = false;
  const auto writing_monitor = SwarmNode::create(monitor);
  ASSERT_FALSE(writing_monitor);
  EXPECT_NE(writing_monitor.error.find("cannot create the writers"), std::string::npos);
}

TEST_F(SecurityMaterial, ARevocationListIsCheckedAndNamesWhatIsWrong) {
  const auto verdict = [](const SecurityFiles& files) { return check_security_files(files); };
  const SecurityFiles kept = security_files_in(identity("revoking", "robot-1"));
  EXPECT_EQ(kept.identity_crl, identity("revoking", "robot-1") + "/identity_crl.pem");
  EXPECT_EQ(security_files_in(identity("swarm", "robot-1")).identity_crl, "")
      << "a folder without a list names none";
  EXPECT_EQ(verdict(kept), "");
  const SecurityFiles revoked = security_files_in(identity("revoking", "robot-3"));
  EXPECT_NE(verdict(revoked).find("security.certificate: " + revoked.certificate +
                                  " is revoked by " + revoked.identity_crl + " (since "),
            std::string::npos)
      << verdict(revoked);
  // Another authority's list, something that is not a list, a missing one.
  SecurityFiles foreign_list = security_files_in(identity("swarm", "robot-1"));
  foreign_list.identity_crl = kept.identity_crl;
  EXPECT_NE(verdict(foreign_list).find("is not signed by security.identity_ca's authority"),
            std::string::npos)
      << verdict(foreign_list);
  SecurityFiles not_a_list = kept;
  not_a_list.identity_crl = kept.permissions_ca;
  EXPECT_NE(verdict(not_a_list).find("is not a PEM revocation list"), std::string::npos)
      << verdict(not_a_list);
  SecurityFiles missing = kept;
  missing.identity_crl = "/no/such/crl.pem";
  EXPECT_EQ(validate(missing), "security.identity_crl: no such file: /no/such/crl.pem");
  // An expired list refuses every identity: said at start.
  const std::string expired_list = (root_ / "expired_crl.pem").string();
  ASSERT_EQ(
      std::system(("openssl ca -config " + identity("revoking", "ca") +
                   "/openssl.cnf -gencrl -crlsec 1 -out " + expired_list + " > /dev/null 2>&1")
                      .c_str()),
      0);
  std::this_thread::sleep_for(2100ms);
  SecurityFiles expired = kept;
  expired.identity_crl = expired_list;
  EXPECT_NE(verdict(expired).find("has expired (next update "), std::string::npos)
      << verdict(expired);
  SwarmNodeConfig with_expired_list = node_config(1, identity("revoking", "robot-1"));
  with_expired_list.security.identity_crl = expired_list;
  const auto refused = SwarmNode::create(with_expired_list);
  ASSERT_FALSE(refused) << "an expired list must stop the robot at start";
  EXPECT_NE(refused.error.find("has expired"), std::string::npos) << refused.error;
  // The plugin property, only with a list.
  const auto crl_property = [](const SecurityFiles& files) -> std::string {
    eprosima::fastdds::dds::DomainParticipantQos qos;
    enable_security(qos, files);
    for (const auto& property : qos.properties().properties()) {
      if (property.name() == "dds.sec.auth.builtin.PKI-DH.identity_crl")
        return property.value();
    }
    return "<absent>";
  };
  EXPECT_EQ(crl_property(kept), "file://" + kept.identity_crl);
  EXPECT_EQ(crl_property(security_files_in(identity("swarm", "robot-1"))), "<absent>");
}

// Robot 3 of the revoking swarm, its certificate revoked, keeps its own
// files without the list (as a stolen robot would): it starts, but the
// robots with the list never authenticate it, so it never joins, hears or
// is heard; with the list it cannot start at all.
TEST_F(SecurityMaterial, ARevokedRobotIsShutOutOfTheSwarm) {
  const auto with_list = SwarmNode::create(node_config(3, identity("revoking", "robot-3")));
  ASSERT_FALSE(with_list);
  EXPECT_NE(with_list.error.find("is revoked by"), std::string::npos) << with_list.error;
  const fs::path stolen = root_ / "stolen-robot-3";
  fs::remove_all(stolen);
  fs::copy(identity("revoking", "robot-3"), stolen);
  fs::remove(stolen / "identity_crl.pem");
  auto thief = SwarmNode::create(node_config(3, stolen.string()));
  ASSERT_TRUE(thief) << thief.error;
  auto first = SwarmNode::create(node_config(1, identity("revoking", "robot-1")));
  ASSERT_TRUE(first) << first.error;
  auto second = SwarmNode::create(node_config(2, identity("revoking", "robot-2")));
  ASSERT_TRUE(second) << second.error;
  const auto started = std::chrono::steady_clock::now();
  while (!first.node->members().contains(2) || !second.node->members().contains(1)) {
    ASSERT_LT(std::chrono::steady_clock::now(), started + 30s) << "the valid robots never met";
    std::this_thread::sleep_for(10ms);
  }
  const auto met_after = std::chrono::steady_clock::now() - started;
  const core::SharedRule rule = testing::navigation_rule(2, 123.0);
  // As long again as the valid robots took to meet, and at least 3 s.
  const auto listen_until = std::chrono::steady_clock::now() +
                            std::max<std::chrono::steady_clock::duration>(3s, met_after);
  core::SharedRule received;
  int taken_from_thief = 0;
  int taken_by_thief = 0;
  while (std::chrono::steady_clock::now() < listen_until) {
    (void)thief.node->publish_rule(rule);
    (void)first.node->publish_rule(rule);
    while (first.node->take_rule(received))
      taken_from_thief += received.origin_robot == 3 ? 1 : 0;
    while (second.node->take_rule(received))
      taken_from_thief += received.origin_robot == 3 ? 1 : 0;
    while (thief.node->take_rule(received))
      ++taken_by_thief;
    std::this_thread::sleep_for(50ms);
  }
  EXPECT_EQ(taken_from_thief, 0);
  EXPECT_EQ(taken_by_thief, 0);
  EXPECT_FALSE(first.node->members().contains(3));
  EXPECT_FALSE(second.node->members().contains(3));
  EXPECT_EQ(thief.node->members().count, 0U);
}

// The authority revokes a robot while the swarm runs: the robots that get
// the new list (make-swarm-security.sh copies it into their folders) make
// their participants again with it within seconds and shut the robot out,
// while it keeps running with its own copy of the old files. A broken list
// that arrives later is refused and changes nothing.
TEST_F(SecurityMaterial, ARobotRevokedWhileTheSwarmRunsIsShutOutWithinSeconds) {
  const fs::path stolen = root_ / "stolen-live-robot-3";
  fs::remove_all(stolen);
  fs::copy(identity("live", "robot-3"), stolen);
  auto thief = SwarmNode::create(node_config(3, stolen.string()));
  ASSERT_TRUE(thief) << thief.error;
  SwarmNodeConfig config = node_config(1, identity("live", "robot-1"));
  config.revocation_list_check_period_s = 0.2;
  auto first = SwarmNode::create(config);
  ASSERT_TRUE(first) << first.error;
  config = node_config(2, identity("live", "robot-2"));
  config.revocation_list_check_period_s = 0.2;
  auto second = SwarmNode::create(config);
  ASSERT_TRUE(second) << second.error;
  // Publishes a rule from robots 2 and 3 every 50 ms and counts, for `span`
  // (or until `done`), the rules robot 1 takes from each.
  int from_second = 0;
  int from_thief = 0;
  const auto exchange = [&](std::chrono::steady_clock::duration span, auto done) {
    const auto until = std::chrono::steady_clock::now() + span;
    core::SharedRule received;
    while (std::chrono::steady_clock::now() < until && !done()) {
      (void)thief.node->publish_rule(testing::navigation_rule(3, 7.0));
      (void)second.node->publish_rule(testing::navigation_rule(2, 5.0));
      while (first.node->take_rule(received)) {
        from_second += received.origin_robot == 2 ? 1 : 0;
        from_thief += received.origin_robot == 3 ? 1 : 0;
      }
      while (second.node->take_rule(received)) {
      }
      std::this_thread::sleep_for(50ms);
    }
  };
  exchange(30s, [&] { return from_thief > 0 && from_second > 0; });
  ASSERT_GT(from_thief, 0) << "robot 1 never took a rule of robot 3 before the revocation";
  EXPECT_TRUE(first.node->members().contains(3));
  EXPECT_EQ(first.node->counters().revocation_list_reloads, 0U);

  ASSERT_TRUE(run_script("revoke --out " + (root_ / "live").string() + " --name robot-3"));
  const auto revoked = std::chrono::steady_clock::now();
  const auto reloaded = [&] {
    return first.node->counters().revocation_list_reloads == 1 &&
           second.node->counters().revocation_list_reloads == 1;
  };
  exchange(10s, reloaded);
  ASSERT_TRUE(reloaded()) << "the robots did not take the new list into use within 10 s: "
                          << first.node->revocation_list_problem();
  const auto reload_took = std::chrono::steady_clock::now() - revoked;
  EXPECT_LT(reload_took, 5s);
  // Robots 1 and 2 meet again through their new participants.
  from_second = 0;
  exchange(30s, [&] { return from_second > 0 && first.node->members().contains(2); });
  EXPECT_GT(from_second, 0) << "robot 1 heard nothing of robot 2 after the reload";
  std::cout << "[ measured ] new list in use on robots 1 and 2 "
            << std::chrono::duration<double>(reload_took).count()
            << " s after the script returned; robot 1 took a rule of robot 2 again "
            << std::chrono::duration<double>(std::chrono::steady_clock::now() - revoked).count()
            << " s after it\n";
  from_thief = 0;
  exchange(3s, [] { return false; });
  EXPECT_EQ(from_thief, 0) << "rules of the revoked robot taken after the reload";
  EXPECT_FALSE(first.node->members().contains(3));
  EXPECT_FALSE(second.node->members().contains(3));

  // A broken list is refused, named, and robot 1 keeps its participant.
  std::ofstream(identity("live", "robot-1") + "/identity_crl.pem") << "not a list\n";
  exchange(10s, [&] { return first.node->counters().revocation_list_refusals > 0; });
  EXPECT_EQ(first.node->counters().revocation_list_refusals, 1U);
  EXPECT_EQ(first.node->counters().revocation_list_reloads, 1U);
  EXPECT_NE(first.node->revocation_list_problem().find("is not a PEM revocation list"),
            std::string::npos)
      << first.node->revocation_list_problem();
  from_second = 0;
  exchange(5s, [&] { return from_second > 0; });
  EXPECT_GT(from_second, 0) << "robot 1 lost robot 2 over a refused list";
}

// What stops an identity working soon is named ahead: a certificate that
// ends within the days asked, a revocation list due to be issued again.
TEST_F(SecurityMaterial, ExpiryWithinDaysIsNamedAhead) {
  EXPECT_EQ(security_expiry_warnings(security_files_in(identity("swarm", "robot-1")), 30), "");
  EXPECT_EQ(security_expiry_warnings(SecurityFiles{}, 30), "");
  // A robot whose certificate ends in 10 days, and a list due in 5.
  const std::time_t in_ten_days = std::time(nullptr) + std::time_t{10} * 86'400;
  std::array<char, 16> date{};
  std::tm parts{};
  gmtime_r(&in_ten_days, &parts);
  std::strftime(date.data(), date.size(), "%Y-%m-%d", &parts);
  const std::string soon = (root_ / "soon").string();
  ASSERT_TRUE(run_script("init --out " + soon + " --swarm " + kSwarm + " --robots 1 --domain " +
                         std::to_string(kSecureDomain)));
  ASSERT_TRUE(run_script("robot --out " + soon + " --robot 2 --not-after " + date.data()));
  ASSERT_TRUE(run_script("crl --out " + soon + " --days 5"));
  const SecurityFiles files = security_files_in(identity("soon", "robot-2"));
  EXPECT_EQ(check_security_files(files), "") << "valid today";
  const std::string warnings = security_expiry_warnings(files, 30);
  EXPECT_NE(warnings.find("security.certificate: " + files.certificate + " expires on "),
            std::string::npos)
      << warnings;
  EXPECT_NE(warnings.find("days): make this robot a new identity"), std::string::npos) << warnings;
  EXPECT_NE(warnings.find("security.identity_crl: " + files.identity_crl +
                          " must be issued again before "),
            std::string::npos)
      << warnings;
  // 5 days, or 4 and some hours once a second has passed.
  EXPECT_TRUE(warnings.find("(in 5 days;") != std::string::npos ||
              warnings.find("(in 4 days;") != std::string::npos)
      << warnings;
  // Within 3 days neither is due; robot 1 has only the list.
  EXPECT_EQ(security_expiry_warnings(files, 3), "");
  const std::string first =
      security_expiry_warnings(security_files_in(identity("soon", "robot-1")), 30);
  EXPECT_EQ(first.find("security.certificate"), std::string::npos) << first;
  EXPECT_NE(first.find("security.identity_crl"), std::string::npos) << first;
}

}  // namespace
}  // namespace swarm::transport
