// The firmware's config file: YAML (yaml-cpp) to a checked FirmwareConfig.
// Every rejection is "FILE:LINE: KEY: what is wrong", the line being that of
// the offending key (or list element); unknown keys, duplicate keys and keys
// without a value are rejections too. Nothing here throws out: yaml-cpp's
// exceptions become messages like every other error.
#include "swarm/firmware_app/firmware_config.hpp"

#include <arpa/inet.h>
#include <net/if.h>
#include <sched.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <initializer_list>
#include <numbers>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "swarm/core/leader_estimate.hpp"
#include "swarm/drivers/sim_can_bus.hpp"

namespace swarm::firmware_app {

std::array<double, drivers::kMaxRangeSensors> evenly_spaced_angles_rad(std::size_t count) {
  std::array<double, drivers::kMaxRangeSensors> angles{};
  const std::size_t n = std::min(count, angles.size());
  for (std::size_t k = 0; k < n; ++k) {
    double a = 2.0 * std::numbers::pi * static_cast<double>(k) / static_cast<double>(n);
    if (a > std::numbers::pi)
      a -= 2.0 * std::numbers::pi;
    angles[k] = a;
  }
  return angles;
}

namespace {

constexpr double kDegree = std::numbers::pi / 180.0;
constexpr double kNanosecondsPerSecond = 1e9;

// A rejection at a line, turned into "FILE:LINE: message" at the top.
struct ConfigError {
  int line;
  std::string message;
};

[[noreturn]] void fail(int line, std::string message) {
  throw ConfigError{line, std::move(message)};
}

int line_of(const YAML::Node& node) {
  if (!node.IsDefined())
    return 1;
  const YAML::Mark mark = node.Mark();
  return mark.line >= 0 ? mark.line + 1 : 1;
}

// Shortest text that reads back as `value` (0.5, 1e-06, 10000).
std::string format_number(double value) {
  std::array<char, 32> buffer{};
  const auto [end, error] = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  if (error != std::errc{})
    return "?";
  return {buffer.data(), end};
}

// `text` as a message shows it: control characters as \xNN, at most 64
// bytes (then "...").
std::string escaped(std::string_view text) {
  constexpr std::size_t kMaxShown = 64;
  std::string out;
  for (std::size_t i = 0; i < text.size() && i < kMaxShown; ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c < 0x20 || c == 0x7f) {
      constexpr std::string_view kHex = "0123456789abcdef";
      out += "\\x";
      out += kHex[c >> 4U];
      out += kHex[c & 0xfU];
    } else {
      out += static_cast<char>(c);
    }
  }
  if (text.size() > kMaxShown)
    out += "...";
  return out;
}

// A value as the message quotes it: 'text', escaped.
std::string shown_text(std::string_view text) {
  // Appended, not "'" + ...: GCC 12 at -O3 warns (-Wrestrict, a false
  // positive) on a literal plus a temporary string.
  std::string out(1, '\'');
  out += escaped(text);
  out += '\'';
  return out;
}

// A number as the file writes it (checked to be one), at most 64 bytes.
std::string as_written(std::string_view number) {
  return number.size() <= 64 ? std::string(number) : std::string(number.substr(0, 64)) + "...";
}

std::string join(std::initializer_list<std::string_view> names) {
  std::string text;
  for (std::string_view name : names) {
    if (!text.empty())
      text += ", ";
    text += name;
  }
  return text;
}

// One key of a section and its value.
struct Entry {
  std::string name;  // dotted: "robot.id"
  int line = 1;      // the key's line
  YAML::Node value;
};

// A mapping of known keys (the root or a section), checked when it is made:
// a map, plain and distinct keys, each one allowed and with a value.
class Section {
 public:
  // `name` is "" for the root, else the dotted name ("learner.sharing").
  Section(const YAML::Node& node, std::string name, int line,
          std::initializer_list<std::string_view> allowed)
      : name_(std::move(name)), line_(line) {
    const std::string allowed_text = join(allowed);
    if (!node.IsMap()) {
      if (name_.empty())
        fail(line_, "the config must be a map of sections (" + allowed_text + ")");
      fail(line_, name_ + ": must be a map of " + allowed_text);
    }
    for (auto it = node.begin(); it != node.end(); ++it) {
      const int key_line = line_of(it->first);
      if (!it->first.IsScalar())
        fail(key_line, where() + "keys must be plain names");
      const std::string& key = it->first.Scalar();
      const std::string full = dotted(key);
      const std::string shown = name_.empty() ? escaped(key) : name_ + "." + escaped(key);
      // yaml-cpp keeps both entries of a repeated key; one would be ignored.
      for (const Entry& earlier : entries_) {
        if (earlier.name == full)
          fail(key_line,
               shown + ": duplicate key (first on line " + std::to_string(earlier.line) + ")");
      }
      if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
        std::string message = shown;
        message += ": unknown key (allowed ";
        if (name_.empty()) {
          message += "at the top level";
        } else {
          message += "in ";
          message += name_;
        }
        message += ": ";
        message += allowed_text;
        message += ")";
        fail(key_line, message);
      }
      // An empty value's mark is that of the next token, often a later line.
      if (it->second.IsNull())
        fail(key_line, full + ": has no value");
      entries_.push_back({full, key_line, it->second});
    }
  }

  // The entry of `key`, or nullptr when the file does not give it.
  [[nodiscard]] const Entry* find(std::string_view key) const {
    const std::string full = dotted(key);
    for (const Entry& entry : entries_) {
      if (entry.name == full)
        return &entry;
    }
    return nullptr;
  }

  [[nodiscard]] const Entry& required(std::string_view key, std::string_view what) const {
    const Entry* entry = find(key);
    if (entry == nullptr)
      fail(line_, dotted(key) + ": missing; required (" + std::string(what) + ")");
    return *entry;
  }

  [[nodiscard]] std::string dotted(std::string_view key) const {
    return name_.empty() ? std::string(key) : name_ + "." + std::string(key);
  }
  [[nodiscard]] int line() const noexcept { return line_; }

 private:
  [[nodiscard]] std::string where() const { return name_.empty() ? "" : name_ + ": "; }

  std::string name_;
  int line_;
  std::vector<Entry> entries_;
};

// A section of the root: empty when absent (every key at its default).
std::optional<Section> section(const Section& root, std::string_view key,
                               std::initializer_list<std::string_view> allowed) {
  const Entry* entry = root.find(key);
  if (entry == nullptr)
    return std::nullopt;
  return Section(entry->value, entry->name, entry->line, allowed);
}

// --- scalars -------------------------------------------------------------

// An interval of allowed values, as it is printed: "[1, 10000] Hz", "(0, 60] s".
struct Range {
  double low;
  double high;
  bool open_low = false;
  std::string_view unit = {};
};

std::string describe(const Range& range) {
  std::string text(1, range.open_low ? '(' : '[');
  text += format_number(range.low);
  text += ", ";
  text += format_number(range.high);
  text += ']';
  if (!range.unit.empty()) {
    text += ' ';
    text += range.unit;
  }
  return text;
}

const char* kind_of(const YAML::Node& node) {
  if (node.IsSequence())
    return "a list";
  if (node.IsMap())
    return "a map";
  if (node.IsNull())
    return "nothing";
  return "a scalar";
}

const std::string& scalar(const YAML::Node& node, int line, const std::string& name,
                          std::string_view what) {
  if (!node.IsScalar())
    fail(line, name + ": must be " + std::string(what) + ", got " + kind_of(node));
  return node.Scalar();
}

// A finite number (a plain decimal or exponent form; '+' allowed).
double finite_number(const YAML::Node& node, int line, const std::string& name) {
  const std::string& text = scalar(node, line, name, "a number");
  const char* first = text.data();
  const char* last = text.data() + text.size();
  if (first != last && *first == '+')
    ++first;
  double value = 0.0;
  const auto [end, error] = std::from_chars(first, last, value);
  if (first == last || (*first == '-' && first != text.data()) || error != std::errc{} ||
      end != last || !std::isfinite(value))
    fail(line, name + ": must be a finite number, got " + shown_text(text));
  return value;
}

double number_in(const YAML::Node& node, int line, const std::string& name, const Range& range) {
  const double value = finite_number(node, line, name);
  const bool above_low = range.open_low ? value > range.low : value >= range.low;
  if (!above_low || value > range.high)
    fail(line, name + ": must be in " + describe(range) + ", got " + as_written(node.Scalar()));
  return value;
}

double number_in(const Entry& entry, const Range& range) {
  return number_in(entry.value, entry.line, entry.name, range);
}

double finite_number(const Entry& entry) {
  return finite_number(entry.value, entry.line, entry.name);
}

// A whole number in [low, high] (decimal digits, '-' allowed for negatives).
std::int64_t whole_number(const Entry& entry, std::int64_t low, std::int64_t high) {
  std::string range(1, '[');  // appended: see shown_text
  range += std::to_string(low);
  range += ", ";
  range += std::to_string(high);
  range += ']';
  const std::string& text = scalar(entry.value, entry.line, entry.name, "a whole number");
  std::int64_t value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || end != text.data() + text.size() ||
      (error != std::errc{} && error != std::errc::result_out_of_range))
    fail(entry.line,
         entry.name + ": must be a whole number in " + range + ", got " + shown_text(text));
  if (error == std::errc::result_out_of_range || value < low || value > high)
    fail(entry.line, entry.name + ": must be in " + range + ", got " + as_written(text));
  return value;
}

std::uint64_t unsigned_whole_number(const Entry& entry) {
  const std::string& text = scalar(entry.value, entry.line, entry.name, "a whole number");
  std::uint64_t value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || error != std::errc{} || end != text.data() + text.size())
    fail(entry.line, entry.name + ": must be a whole number in [0, 18446744073709551615], got " +
                         shown_text(text));
  return value;
}

bool boolean(const Entry& entry) {
  const std::string& text = scalar(entry.value, entry.line, entry.name, "true or false");
  if (text == "true" || text == "True" || text == "TRUE")
    return true;
  if (text == "false" || text == "False" || text == "FALSE")
    return false;
  fail(entry.line, entry.name + ": must be true or false, got " + shown_text(text));
}

std::string text(const Entry& entry) {
  const std::string& value = scalar(entry.value, entry.line, entry.name, "text");
  for (const char c : value) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f)
      fail(entry.line, entry.name + ": must not contain control characters");
  }
  return value;
}

std::string non_empty_text(const Entry& entry) {
  std::string value = text(entry);
  if (value.empty())
    fail(entry.line, entry.name + ": must not be empty");
  return value;
}

// One of `choices` (printed in the message when it is none of them).
std::string choice(const Entry& entry, std::initializer_list<std::string_view> choices) {
  std::string value = text(entry);
  if (std::find(choices.begin(), choices.end(), value) == choices.end()) {
    std::string allowed;
    for (std::string_view c : choices) {
      if (!allowed.empty())
        allowed += " | ";
      allowed += c;
    }
    fail(entry.line, entry.name + ": must be " + allowed + ", got " + shown_text(value));
  }
  return value;
}

// A path from the file, taken relative to the file's folder unless absolute.
std::string resolve_path(const std::string& path, const std::string& config_path) {
  if (path.empty())
    return path;
  const std::filesystem::path p(path);
  if (p.is_absolute())
    return p.lexically_normal().string();
  return (std::filesystem::path(config_path).parent_path() / p).lexically_normal().string();
}

// --- validators of other folders ------------------------------------------

// Maps a validator's message ("FIELD must be ..., got X") onto the entry of
// FIELD: "KEY: must be ..., got VALUE-AS-WRITTEN", at the key's line (the
// section's line when the file leaves the key at its default).
struct FieldKey {
  std::string_view field;  // the name the validator uses
  std::string_view key;    // the key of the section
};

[[noreturn]] void fail_validator(const std::string& message, const Section* at, int fallback_line,
                                 std::string_view section_name,
                                 std::initializer_list<FieldKey> fields) {
  std::string_view field(message);
  field = field.substr(0, std::min(field.find(' '), field.size()));
  for (const FieldKey& f : fields) {
    if (f.field != field)
      continue;
    std::string rule = message.substr(field.size());
    if (!rule.empty() && rule.front() == ' ')
      rule.erase(0, 1);
    const Entry* entry = at != nullptr ? at->find(f.key) : nullptr;
    std::string name(section_name);
    name += '.';
    name += f.key;
    if (entry == nullptr)
      fail(at != nullptr ? at->line() : fallback_line, name + ": " + rule.append(" (the default)"));
    if (const auto got = rule.find(", got "); got != std::string::npos)
      rule.erase(got);
    if (entry->value.IsScalar()) {
      rule += ", got ";
      rule += as_written(entry->value.Scalar());
    }
    name += ": ";
    name += rule;
    fail(entry->line, name);
  }
  fail(at != nullptr ? at->line() : fallback_line, std::string(section_name) + ": " + message);
}

// --- sections --------------------------------------------------------------

void read_robot(const Section& root, RobotSection& robot) {
  const Entry* entry = root.find("robot");
  if (entry == nullptr)
    fail(root.line(), "robot: missing; required (robot.id and robot.goal)");
  const Section s(entry->value, entry->name, entry->line,
                  {"id", "radius_m", "goal", "goal_radius_m"});
  robot.id = static_cast<std::uint16_t>(
      whole_number(s.required("id", "the swarm's robot id, 1..256"), 1,
                   static_cast<std::int64_t>(core::SwarmFeasibility::kMaxRobots)));
  if (const Entry* e = s.find("radius_m"))
    robot.radius_m = number_in(*e, {0.0, 10.0, true, "m"});
  const Entry& goal = s.required("goal", "[x, y] in metres");
  if (!goal.value.IsSequence() || goal.value.size() != 2) {
    const std::string got = goal.value.IsSequence()
                                ? "a list of " + std::to_string(goal.value.size())
                            : goal.value.IsScalar() ? shown_text(goal.value.Scalar())
                                                    : std::string(kind_of(goal.value));
    fail(goal.line, goal.name + ": must be a point [x, y] in metres, got " + got);
  }
  for (std::size_t i = 0; i < 2; ++i) {
    const YAML::Node element = goal.value[i];
    robot.goal[i] =
        number_in(element, line_of(element),
                  goal.name + "[" + std::to_string(i) + "]" + (i == 0 ? " (x)" : " (y)"),
                  {-1e6, 1e6, false, "m"});
  }
  if (const Entry* e = s.find("goal_radius_m"))
    robot.goal_radius_m = number_in(*e, {0.0, 100.0, true, "m"});
}

void check_can_port(const Entry& entry, const std::string& port) {
  constexpr std::string_view kSocketCan = "socketcan:";
  constexpr std::string_view kSim = "sim:";
  if (port.starts_with(kSocketCan)) {
    // The kernel's rule for interface names (dev_valid_name).
    const std::string_view iface = std::string_view(port).substr(kSocketCan.size());
    const bool valid = !iface.empty() && iface.size() < IFNAMSIZ && iface != "." && iface != ".." &&
                       std::none_of(iface.begin(), iface.end(), [](char c) {
                         return c == '/' || c == ':' || c == ' ' || c == '\t';
                       });
    if (!valid)
      fail(entry.line, entry.name + ": " + shown_text(port) +
                           ": the interface name must have 1 to " + std::to_string(IFNAMSIZ - 1) +
                           " characters, none of / : or blanks");
    return;
  }
  if (port.starts_with(kSim)) {
    std::string name;
    drivers::SimCanPortSettings settings;
    const std::string error =
        drivers::SimCanPort::parse_uri(std::string_view(port).substr(kSim.size()), name, settings);
    if (!error.empty())
      fail(entry.line, entry.name + ": " + shown_text(port) + ": " + error);
    return;
  }
  fail(entry.line,
       entry.name + ": must start with socketcan: or sim: (socketcan:IFACE, sim:NAME[?...]), got " +
           shown_text(port));
}

void read_can(const Section& root, CanSection& can) {
  const auto s = section(root, "can", {"port", "heartbeat_node", "heartbeat_period_s"});
  if (!s)
    return;
  if (const Entry* e = s->find("port")) {
    can.port = text(*e);
    check_can_port(*e, can.port);
  }
  if (const Entry* e = s->find("heartbeat_node"))
    can.heartbeat_node = static_cast<std::uint8_t>(whole_number(*e, 1, 127));
  if (const Entry* e = s->find("heartbeat_period_s"))
    can.heartbeat_period_s = number_in(*e, {0.0, 60.0, true, "s"});
}

std::int64_t seconds_to_ns(double seconds) {
  return static_cast<std::int64_t>(std::llround(seconds * kNanosecondsPerSecond));
}

void read_sensors(const Section& root, SensorSection& sensors) {
  const auto s =
      section(root, "sensors",
              {"count", "max_range_m", "stale_timeout_s", "pose_stale_timeout_s", "angles_deg"});
  if (!s)
    return;
  drivers::RangeSensorArrayConfig& array = sensors.array;
  if (const Entry* e = s->find("count"))
    array.sensor_count = static_cast<std::uint8_t>(whole_number(*e, 1, drivers::kMaxRangeSensors));
  if (const Entry* e = s->find("max_range_m"))
    array.max_range_m = finite_number(*e);
  if (const Entry* e = s->find("stale_timeout_s"))
    array.range_stale_timeout_ns = seconds_to_ns(number_in(*e, {0.001, 60.0, false, "s"}));
  if (const Entry* e = s->find("pose_stale_timeout_s"))
    array.pose_stale_timeout_ns = seconds_to_ns(number_in(*e, {0.001, 60.0, false, "s"}));
  if (const auto error = array.validate()) {
    fail_validator(*error, &*s, s->line(), "sensors",
                   {{"sensor_count", "count"},
                    {"max_range_m", "max_range_m"},
                    {"range_stale_timeout_ns", "stale_timeout_s"},
                    {"pose_stale_timeout_ns", "pose_stale_timeout_s"}});
  }
  const std::size_t count = array.sensor_count;
  sensors.angles_rad = evenly_spaced_angles_rad(count);
  if (const Entry* e = s->find("angles_deg")) {
    if (!e->value.IsSequence())
      fail(e->line, e->name + ": must be a list of " + std::to_string(count) +
                        " angles in degrees (one per sensor)");
    if (e->value.size() != count)
      fail(e->line,
           e->name + ": has " + std::to_string(e->value.size()) +
               " angles, must have one per sensor (sensors.count = " + std::to_string(count) + ")");
    for (std::size_t k = 0; k < count; ++k) {
      const YAML::Node element = e->value[k];
      sensors.angles_rad[k] =
          number_in(element, line_of(element), e->name + "[" + std::to_string(k) + "]",
                    {-180.0, 180.0, false, "degrees"}) *
          kDegree;
    }
  }
}

// "ADDRESS:PORT": an IPv4 address and a port 1..65535.
bool is_server_address(const std::string& address) {
  const auto colon = address.rfind(':');
  if (colon == std::string::npos || colon == 0)
    return false;
  unsigned port = 0;
  const char* first = address.data() + colon + 1;
  const char* last = address.data() + address.size();
  const auto [end, error] = std::from_chars(first, last, port);
  if (first == last || error != std::errc{} || end != last || port == 0 || port > 65535)
    return false;
  in_addr parsed{};
  return inet_pton(AF_INET, address.substr(0, colon).c_str(), &parsed) == 1;
}

// Files are checked only while `check_files` (dds.enabled).
void read_dds_security(const Section& dds_section, DdsSecuritySection& security,
                       const std::string& config_path, bool check_files) {
  const Entry* entry = dds_section.find("security");
  if (entry == nullptr)
    return;
  const Section s(
      entry->value, entry->name, entry->line,
      {"enabled", "directory", "identity_ca", "certificate", "private_key", "permissions_ca",
       "governance", "permissions", "identity_crl", "revocation_list_check_s"});
  security.enabled = true;
  if (const Entry* e = s.find("enabled"))
    security.enabled = boolean(*e);
  struct File {
    const char* key;
    const char* standard_name;  // in `directory`
    std::string DdsSecuritySection::*path;
  };
  constexpr std::array<File, 6> files{{
      {"identity_ca", "identity_ca.pem", &DdsSecuritySection::identity_ca},
      {"certificate", "cert.pem", &DdsSecuritySection::certificate},
      {"private_key", "key.pem", &DdsSecuritySection::private_key},
      {"permissions_ca", "permissions_ca.pem", &DdsSecuritySection::permissions_ca},
      {"governance", "governance.p7s", &DdsSecuritySection::governance},
      {"permissions", "permissions.p7s", &DdsSecuritySection::permissions},
  }};
  const Entry* directory = s.find("directory");
  std::string folder;
  if (directory != nullptr)
    folder = resolve_path(non_empty_text(*directory), config_path);
  for (const File& file : files) {
    const Entry* e = s.find(file.key);
    std::string& path = security.*file.path;
    if (e != nullptr)
      path = resolve_path(non_empty_text(*e), config_path);
    else if (directory != nullptr)
      path = (std::filesystem::path(folder) / file.standard_name).string();
    if (!security.enabled || !check_files)
      continue;
    const int line = e != nullptr ? e->line : directory != nullptr ? directory->line : s.line();
    const std::string name = s.dotted(file.key);
    if (path.empty())
      fail(line, name +
                     ": required while dds.security.enabled is true (or give "
                     "dds.security.directory, an identity folder from "
                     "scripts/make-swarm-security.sh)");
    std::error_code error;
    if (!std::filesystem::is_regular_file(path, error))
      fail(line, std::string(name).append(": no such file: ").append(path));
  }
  if (const Entry* e = s.find("revocation_list_check_s")) {
    security.revocation_list_check_s = number_in(*e, {0.0, 3600.0, false, "s"});
    if (security.revocation_list_check_s > 0.0 && security.revocation_list_check_s < 0.1)
      fail(e->line, s.dotted("revocation_list_check_s") +
                        ": must be 0 (the list is read at start only) or at least 0.1 s, got " +
                        as_written(e->value.Scalar()));
  }
  // The revocation list: optional; from the folder when it holds one.
  if (const Entry* e = s.find("identity_crl")) {
    security.identity_crl = resolve_path(non_empty_text(*e), config_path);
    std::error_code error;
    if (security.enabled && check_files &&
        !std::filesystem::is_regular_file(security.identity_crl, error))
      fail(e->line, s.dotted("identity_crl") + ": no such file: " + security.identity_crl);
  } else if (directory != nullptr) {
    const auto in_folder = std::filesystem::path(folder) / "identity_crl.pem";
    std::error_code error;
    if (std::filesystem::is_regular_file(in_folder, error))
      security.identity_crl = in_folder.string();
  }
}

void read_dds(const Section& root, DdsSection& dds, const std::string& config_path) {
  const auto s = section(root, "dds",
                         {"enabled", "domain", "partition", "profiles_file", "participant_profile",
                          "discovery_server", "security"});
  const Entry* profiles = nullptr;
  std::string profiles_as_written;
  if (s) {
    if (const Entry* e = s->find("enabled"))
      dds.enabled = boolean(*e);
    if (const Entry* e = s->find("domain"))
      dds.domain = static_cast<std::uint32_t>(whole_number(*e, 0, 232));
    if (const Entry* e = s->find("partition")) {
      dds.partition = non_empty_text(*e);
      if (dds.partition.size() > 64)
        fail(e->line, e->name + ": the swarm's name must have 1 to 64 characters, got " +
                          std::to_string(dds.partition.size()));
    }
    if (const Entry* e = s->find("participant_profile"))
      dds.participant_profile = non_empty_text(*e);
    if (const Entry* e = s->find("discovery_server")) {
      dds.discovery_server = text(*e);
      if (!dds.discovery_server.empty() && !is_server_address(dds.discovery_server))
        fail(e->line, e->name + ": must be \"\" or IPV4-ADDRESS:PORT (port 1..65535), got " +
                          shown_text(dds.discovery_server));
    }
    profiles = s->find("profiles_file");
    if (profiles != nullptr) {
      profiles_as_written = text(*profiles);
      dds.profiles_file = resolve_path(profiles_as_written, config_path);
    }
    read_dds_security(*s, dds.security, config_path, dds.enabled);
  }
  if (!dds.enabled)
    return;
  if (dds.profiles_file.empty()) {
    const int line = profiles != nullptr ? profiles->line : s ? s->line() : root.line();
    fail(line,
         "dds.profiles_file: required while dds.enabled is true (the Fast DDS XML profiles, "
         "e.g. transport/profiles/swarm_profiles.xml; or set dds.enabled: false)");
  }
  std::error_code error;
  if (!std::filesystem::is_regular_file(dds.profiles_file, error))
    fail(profiles != nullptr ? profiles->line : root.line(),
         "dds.profiles_file: no such file: " + dds.profiles_file +
             (profiles_as_written == dds.profiles_file
                  ? std::string()
                  : " ('" + profiles_as_written + "' from the config's folder)"));
}

// Returns the line of control.rate_hz (0 when the file leaves it out).
int read_control(const Section& root, ControlSection& control) {
  const auto s = section(root, "control", {"rate_hz", "clock", "sync_timeout_s", "state_period_s"});
  if (!s)
    return 0;
  int rate_line = 0;
  if (const Entry* e = s->find("rate_hz")) {
    control.rate_hz = number_in(*e, {1.0, 10000.0, false, "Hz"});
    rate_line = e->line;
  }
  if (const Entry* e = s->find("clock"))
    control.clock =
        choice(*e, {"monotonic", "sync"}) == "sync" ? ClockSource::kSync : ClockSource::kMonotonic;
  if (const Entry* e = s->find("sync_timeout_s"))
    control.sync_timeout_s = number_in(*e, {0.0, 60.0, true, "s"});
  if (const Entry* e = s->find("state_period_s"))
    control.state_period_s = number_in(*e, {0.0, 60.0, true, "s"});
  return rate_line;
}

void read_safety(const Section& root, SafetySection& safety, const SensorSection& sensors) {
  const auto s = section(root, "safety",
                         {"max_speed_mps", "max_omega_radps", "max_acceleration_mps2",
                          "max_angular_acceleration_radps2", "max_command_interval_s",
                          "resume_after_s", "min_range_m", "boot_grace_s"});
  if (!s)
    return;
  drivers::MotorLimits& motor = safety.motor;
  if (const Entry* e = s->find("max_speed_mps"))
    motor.max_speed_mps = finite_number(*e);
  if (const Entry* e = s->find("max_omega_radps"))
    motor.max_omega_radps = finite_number(*e);
  if (const Entry* e = s->find("max_acceleration_mps2"))
    motor.max_acceleration_mps2 = finite_number(*e);
  if (const Entry* e = s->find("max_angular_acceleration_radps2"))
    motor.max_angular_acceleration_radps2 = finite_number(*e);
  if (const Entry* e = s->find("max_command_interval_s"))
    motor.max_command_interval_s = finite_number(*e);
  if (const auto error = motor.validate()) {
    fail_validator(*error, &*s, s->line(), "safety",
                   {{"max_speed_mps", "max_speed_mps"},
                    {"max_omega_radps", "max_omega_radps"},
                    {"max_acceleration_mps2", "max_acceleration_mps2"},
                    {"max_angular_acceleration_radps2", "max_angular_acceleration_radps2"},
                    {"max_command_interval_s", "max_command_interval_s"}});
  }
  if (const Entry* e = s->find("resume_after_s"))
    safety.resume_after_s = number_in(*e, {0.0, 60.0, false, "s"});
  if (const Entry* e = s->find("boot_grace_s"))
    safety.boot_grace_s = number_in(*e, {0.0, 600.0, false, "s"});
  if (const Entry* e = s->find("min_range_m")) {
    const double max_range = sensors.array.max_range_m;
    safety.min_range_m = number_in(*e, {0.0, 10.0, false, "m"});
    if (!(safety.min_range_m < max_range))
      fail(e->line, e->name + ": must be below sensors.max_range_m (" + format_number(max_range) +
                        " m), got " + as_written(e->value.Scalar()));
  }
}

void read_sharing(const Section& learner, core::RuleSharingSettings& sharing) {
  const Entry* entry = learner.find("sharing");
  if (entry == nullptr)
    return;
  const Section s(entry->value, entry->name, entry->line,
                  {"publish_period_s", "rules_per_publication", "min_experience", "max_error",
                   "max_taken_per_decision", "fitness_scale"});
  if (const Entry* e = s.find("publish_period_s"))
    sharing.publish_period = number_in(*e, {0.0, 3600.0, true, "s"});
  if (const Entry* e = s.find("rules_per_publication"))
    sharing.rules_per_publication = static_cast<std::size_t>(
        whole_number(*e, 1, static_cast<std::int64_t>(core::kMaxRulesPerPublication)));
  if (const Entry* e = s.find("min_experience"))
    sharing.min_experience = static_cast<std::uint32_t>(whole_number(*e, 0, 1'000'000'000));
  if (const Entry* e = s.find("max_error"))
    sharing.max_error = number_in(*e, {0.0, 1e9, false, "payoff units"});
  if (const Entry* e = s.find("max_taken_per_decision"))
    sharing.max_taken_per_decision = static_cast<std::size_t>(whole_number(*e, 1, 1024));
  if (const Entry* e = s.find("fitness_scale"))
    sharing.fitness_scale = number_in(*e, {0.0, 1.0, true});
}

void read_learner(const Section& root, LearnerSection& learner, const ControlSection& control,
                  int rate_line, const SafetySection& safety) {
  const auto s = section(root, "learner",
                         {"method",
                          "population_size",
                          "seed",
                          "beta",
                          "gamma",
                          "alpha",
                          "epsilon0",
                          "nu",
                          "theta_ga",
                          "p_hash",
                          "mu",
                          "p_initial",
                          "decision_period_s",
                          "explore_start",
                          "explore_min",
                          "explore_decay",
                          "swarm_fitness",
                          "shield",
                          "evade",
                          "guidance",
                          "commit_motion",
                          "stall_recovery",
                          "movers",
                          "crossing_gate",
                          "evaluation",
                          "share_rules",
                          "sharing"});
  core::NavigatorSettings& nav = learner.navigator;
  core::XcsParameters& xcs = nav.xcs;
  if (s) {
    if (const Entry* e = s->find("method"))
      learner.method =
          choice(*e, {"xcsgd", "xcs"}) == "xcs" ? LearnerMethod::kXcs : LearnerMethod::kXcsGd;
    if (const Entry* e = s->find("population_size"))
      xcs.population_size = static_cast<std::size_t>(
          whole_number(*e, 1, static_cast<std::int64_t>(kMaxPopulationSize)));
    if (const Entry* e = s->find("seed"))
      xcs.seed = unsigned_whole_number(*e);
    // The learner's own parameters: finite here, their ranges from the
    // navigator's check below.
    const std::array<std::pair<std::string_view, double*>, 9> parameters{
        {{"beta", &xcs.beta},
         {"gamma", &xcs.gamma},
         {"alpha", &xcs.alpha},
         {"epsilon0", &xcs.epsilon0},
         {"nu", &xcs.nu},
         {"theta_ga", &xcs.theta_ga},
         {"p_hash", &xcs.p_hash},
         {"mu", &xcs.mu},
         {"p_initial", &xcs.p_initial}}};
    for (const auto& [key, field] : parameters) {
      if (const Entry* e = s->find(key))
        *field = finite_number(*e);
    }
    if (const Entry* e = s->find("decision_period_s"))
      nav.decision_period = number_in(*e, {0.0, 60.0, true, "s"});
    if (const Entry* e = s->find("explore_start"))
      nav.explore_start = number_in(*e, {0.0, 1.0});
    if (const Entry* e = s->find("explore_min"))
      nav.explore_min = number_in(*e, {0.0, 1.0});
    if (const Entry* e = s->find("explore_decay"))
      nav.explore_decay = number_in(*e, {0.0, 1.0, true});
    if (const Entry* e = s->find("swarm_fitness"))
      nav.swarm_fitness = boolean(*e);
    if (const Entry* e = s->find("shield"))
      nav.shield = boolean(*e);
    if (const Entry* e = s->find("evade"))
      nav.evade = boolean(*e);
    if (const Entry* e = s->find("guidance"))
      nav.guidance.enabled = choice(*e, {"map", "goal"}) == "map";
    if (const Entry* e = s->find("commit_motion"))
      nav.commit_motion = boolean(*e);
    if (const Entry* e = s->find("stall_recovery"))
      nav.stall_recovery = boolean(*e);
    if (const Entry* e = s->find("movers"))
      nav.movers.enabled = boolean(*e);
    if (const Entry* e = s->find("crossing_gate"); e != nullptr && boolean(*e)) {
      if (!nav.movers.enabled || !nav.guidance.enabled)
        fail(e->line, e->name +
                          ": needs learner.movers: true and learner.guidance: map (the gate "
                          "acts on the tracked movers' lanes across the map's way)");
      core::enable_crossing_gate(nav);
    }
    if (const Entry* e = s->find("evaluation"))
      learner.evaluation = boolean(*e);
    if (const Entry* e = s->find("share_rules"))
      learner.share_rules = boolean(*e);
    read_sharing(*s, learner.sharing);
  }
  // A decision takes at least one control step.
  const double control_period = 1.0 / control.rate_hz;
  if (nav.decision_period < control_period) {
    if (const Entry* e = s ? s->find("decision_period_s") : nullptr) {
      fail(e->line, e->name + ": must be at least one control period (1 / control.rate_hz = " +
                        format_number(control_period) + " s), got " +
                        as_written(e->value.Scalar()));
    }
    fail(rate_line, "control.rate_hz: must be at least 1 / learner.decision_period_s = " +
                        format_number(1.0 / nav.decision_period) +
                        " Hz (one control step per decision; the default decision period is " +
                        format_number(nav.decision_period) + " s), got " +
                        format_number(control.rate_hz));
  }
  // Motor commands closer together than the motor driver's ramp interval:
  // at a slower rate every command would start again from standstill.
  if (!(control_period < safety.motor.max_command_interval_s)) {
    fail(rate_line != 0 ? rate_line : root.line(),
         "control.rate_hz: one control period (" + format_number(control_period) +
             " s) must be shorter than safety.max_command_interval_s (" +
             format_number(safety.motor.max_command_interval_s) +
             " s), or every motor command ramps from standstill");
  }
  xcs.gradient_descent = learner.method == LearnerMethod::kXcsGd;
  xcs.p_explr = nav.explore_start;
  nav.max_speed = safety.motor.max_speed_mps;
  nav.max_turn_rate = safety.motor.max_omega_radps;
  if (const auto error = FirmwareNavigator::validate(nav)) {
    fail_validator(*error, s ? &*s : nullptr, root.line(), "learner",
                   {{"population_size", "population_size"},
                    {"beta", "beta"},
                    {"gamma", "gamma"},
                    {"alpha", "alpha"},
                    {"epsilon0", "epsilon0"},
                    {"nu", "nu"},
                    {"theta_ga", "theta_ga"},
                    {"p_hash", "p_hash"},
                    {"mu", "mu"},
                    {"p_initial", "p_initial"},
                    {"p_explr", "explore_start"}});
  }
}

void read_persistence(const Section& root, PersistenceSection& persistence,
                      const std::string& config_path) {
  const auto s = section(root, "persistence", {"population_file", "map_file", "save_interval_s"});
  if (!s)
    return;
  if (const Entry* e = s->find("population_file"))
    persistence.population_file = resolve_path(text(*e), config_path);
  if (const Entry* e = s->find("map_file")) {
    persistence.map_file = resolve_path(text(*e), config_path);
    if (!persistence.map_file.empty() && persistence.map_file == persistence.population_file)
      fail(e->line, "persistence.map_file: the same file as persistence.population_file");
  }
  if (const Entry* e = s->find("save_interval_s"))
    persistence.save_interval_s = number_in(*e, {1.0, 86400.0, false, "s"});
}

void read_realtime(const Section& root, RealtimeSection& realtime) {
  const auto s = section(root, "realtime", {"lock_memory", "fifo_priority", "cpu", "require"});
  if (!s)
    return;
  if (const Entry* e = s->find("lock_memory"))
    realtime.lock_memory = boolean(*e);
  if (const Entry* e = s->find("fifo_priority"))
    realtime.fifo_priority = static_cast<int>(whole_number(*e, 0, 99));
  if (const Entry* e = s->find("cpu"))
    realtime.cpu = static_cast<int>(whole_number(*e, -1, CPU_SETSIZE - 1));
  if (const Entry* e = s->find("require"))
    realtime.require = boolean(*e);
}

FirmwareConfig config_from(const YAML::Node& root_node, const std::string& path) {
  const Section root(root_node, "", line_of(root_node),
                     {"robot", "can", "sensors", "dds", "control", "learner", "persistence",
                      "safety", "realtime"});
  FirmwareConfig config;
  config.source_path = path;
  // In dependency order: safety reads sensors, the learner control and safety.
  read_robot(root, config.robot);
  read_can(root, config.can);
  read_sensors(root, config.sensors);
  read_dds(root, config.dds, path);
  const int rate_line = read_control(root, config.control);
  read_safety(root, config.safety, config.sensors);
  read_learner(root, config.learner, config.control, rate_line, config.safety);
  read_persistence(root, config.persistence, path);
  read_realtime(root, config.realtime);
  return config;
}

}  // namespace

ConfigResult parse_firmware_config(std::string_view text, const std::string& path) {
  ConfigResult result;
  const auto located = [&path](int line, const std::string& message) {
    return path + ":" + std::to_string(line) + ": " + message;
  };
  try {
    const YAML::Node root = YAML::Load(std::string(text));
    if (!root.IsDefined() || root.IsNull()) {
      result.error = located(1, "empty config (robot.id and robot.goal are required)");
      return result;
    }
    result.config = config_from(root, path);
  } catch (const ConfigError& e) {
    result.error = located(e.line, e.message);
  } catch (const YAML::Exception& e) {
    // Syntax errors carry a mark; yaml-cpp's message says what is wrong.
    result.error = located(e.mark.line >= 0 ? e.mark.line + 1 : 1, "YAML syntax: " + e.msg);
  } catch (const std::exception& e) {
    result.error = located(1, std::string("cannot read the config: ") + e.what());
  }
  if (!result.error.empty())
    result.config = FirmwareConfig{};
  return result;
}

ConfigResult load_firmware_config(const std::string& path) {
  ConfigResult result;
  std::FILE* file = std::fopen(path.c_str(), "rb");
  if (file == nullptr) {
    result.error = path + ": cannot read: " + std::strerror(errno);
    return result;
  }
  std::string text;
  std::array<char, 4096> buffer{};
  std::size_t got = 0;
  while ((got = std::fread(buffer.data(), 1, buffer.size(), file)) > 0)
    text.append(buffer.data(), got);
  const bool failed = std::ferror(file) != 0;
  const int read_errno = errno;
  std::fclose(file);
  if (failed) {
    result.error = path + ": cannot read: " + std::strerror(read_errno);
    return result;
  }
  return parse_firmware_config(text, path);
}

}  // namespace swarm::firmware_app
