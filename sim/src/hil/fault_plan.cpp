#include "swarm/sim/hil/fault_plan.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>

namespace swarm::sim::hil {
namespace {

bool parse_double(std::string_view text, double& out) {
  if (text.empty())
    return false;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, out);
  return ec == std::errc() && ptr == end && std::isfinite(out);
}

bool parse_robot(std::string_view text, std::size_t robots, std::size_t& out) {
  if (text.empty())
    return false;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, out);
  return ec == std::errc() && ptr == end && out >= 1 && out <= robots;
}

std::string number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", value);
  return text;
}

}  // namespace

std::string_view fault_kind_name(FaultKind kind) noexcept {
  switch (kind) {
    case FaultKind::kDrop:
      return "drop";
    case FaultKind::kCorrupt:
      return "corrupt";
    case FaultKind::kBusOff:
      return "bus-off";
    case FaultKind::kKill:
      return "kill";
    case FaultKind::kLinkDown:
      return "link-down";
  }
  return "?";
}

FaultParseResult parse_fault(std::string_view spec, std::size_t robots) {
  FaultParseResult result;
  // Appended piece by piece: GCC 12's -Wrestrict misfires on
  // "literal" + std::string&& at -O3.
  const auto fail = [&](const std::string& what) {
    result.error = "--fault ";
    result.error.append(spec).append(": ").append(what);
    return result;
  };
  const auto joined = [](std::string_view a, std::string_view b, std::string_view c = {}) {
    std::string text(a);
    text.append(b).append(c);
    return text;
  };
  const std::size_t colon = spec.find(':');
  if (colon == std::string_view::npos)
    return fail("expected KIND:..., KIND one of drop, corrupt, bus-off, kill, link-down");
  const std::string_view kind = spec.substr(0, colon);
  const std::string_view rest = spec.substr(colon + 1);
  Fault& f = result.fault;
  const std::string robot_range = joined("a robot number 1..", std::to_string(robots));
  if (kind == "drop" || kind == "corrupt") {
    f.kind = kind == "drop" ? FaultKind::kDrop : FaultKind::kCorrupt;
    const std::size_t equals = rest.find('=');
    if (equals == std::string_view::npos)
      return fail(joined("expected ", kind, ":K=P"));
    if (!parse_robot(rest.substr(0, equals), robots, f.robot))
      return fail(joined("K must be ", robot_range));
    if (!parse_double(rest.substr(equals + 1), f.probability) || f.probability < 0.0 ||
        f.probability > 1.0)
      return fail("P must be a probability in [0, 1]");
    return result;
  }
  const bool timed_with_duration = kind == "bus-off" || kind == "link-down";
  if (!timed_with_duration && kind != "kill")
    return fail(
        joined("unknown fault kind '", kind, "' (drop, corrupt, bus-off, kill, link-down)"));
  f.kind = kind == "bus-off" ? FaultKind::kBusOff
           : kind == "kill"  ? FaultKind::kKill
                             : FaultKind::kLinkDown;
  const std::size_t at = rest.find('@');
  if (at == std::string_view::npos)
    return fail(timed_with_duration ? joined("expected ", kind, ":K@T+D")
                                    : std::string("expected kill:K@T"));
  if (!parse_robot(rest.substr(0, at), robots, f.robot))
    return fail(joined("K must be ", robot_range));
  std::string_view when = rest.substr(at + 1);
  if (timed_with_duration) {
    const std::size_t plus = when.find('+');
    if (plus == std::string_view::npos)
      return fail(joined("expected ", kind, ":K@T+D (D: how long, s)"));
    if (!parse_double(when.substr(plus + 1), f.duration_s) || !(f.duration_s > 0.0) ||
        f.duration_s > 86400.0)
      return fail("D must be seconds in (0, 86400]");
    when = when.substr(0, plus);
  }
  if (!parse_double(when, f.at_s) || f.at_s < 0.0 || f.at_s > 86400.0)
    return fail("T must be seconds in [0, 86400] after the first step");
  return result;
}

std::string describe_fault(const Fault& f) {
  std::string text(fault_kind_name(f.kind));
  text.append(":").append(std::to_string(f.robot));
  switch (f.kind) {
    case FaultKind::kDrop:
    case FaultKind::kCorrupt:
      text.append("=").append(number(f.probability));
      break;
    case FaultKind::kKill:
      text.append("@").append(number(f.at_s));
      break;
    case FaultKind::kBusOff:
    case FaultKind::kLinkDown:
      text.append("@").append(number(f.at_s)).append("+").append(number(f.duration_s));
      break;
  }
  return text;
}

}  // namespace swarm::sim::hil
