// Fuzzes the firmware's config loader: any text gives a config or a
// "FILE:LINE: " error, never a crash or an exception; an accepted config
// holds only values the drivers and the navigator accept.
//
// The text is parsed as if read from firmware_app/config/, so that, run from
// the repository root (scripts/run-fuzzers.sh), the corpus copies of the
// examples find their profiles file and are accepted whole.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numbers>
#include <string>
#include <string_view>

#include "swarm/firmware_app/firmware_config.hpp"

namespace {

constexpr const char* kPath = "firmware_app/config/fuzz.yaml";

bool located(const std::string& error) {
  const std::string prefix = std::string(kPath) + ":";
  if (error.rfind(prefix, 0) != 0)
    return false;
  std::size_t i = prefix.size();
  const std::size_t digits = i;
  while (i < error.size() && error[i] >= '0' && error[i] <= '9')
    ++i;
  return i > digits && error.compare(i, 2, ": ") == 0 && error.size() > i + 2;
}

bool usable(const swarm::firmware_app::FirmwareConfig& c) {
  using namespace swarm::firmware_app;
  if (c.robot.id == 0 || !std::isfinite(c.robot.goal[0]) || !std::isfinite(c.robot.goal[1]))
    return false;
  if (!(c.robot.radius_m > 0.0) || !(c.robot.goal_radius_m > 0.0))
    return false;
  if (c.can.port.rfind("socketcan:", 0) != 0 && c.can.port.rfind("sim:", 0) != 0)
    return false;
  if (c.can.heartbeat_node < 1 || c.can.heartbeat_node > 127 || !(c.can.heartbeat_period_s > 0.0))
    return false;
  if (c.sensors.array.validate().has_value())
    return false;
  for (std::size_t k = 0; k < c.sensors.angles_rad.size(); ++k) {
    const double a = c.sensors.angles_rad[k];
    if (k < c.sensors.array.sensor_count ? !(std::abs(a) <= std::numbers::pi) : a != 0.0)
      return false;
  }
  if (c.dds.domain > 232 || c.dds.partition.empty() || c.dds.participant_profile.empty())
    return false;
  if (c.dds.enabled && c.dds.profiles_file.empty())
    return false;
  if (!(c.control.rate_hz >= 1.0 && c.control.rate_hz <= 10000.0))
    return false;
  if (c.safety.motor.validate().has_value())
    return false;
  const auto& nav = c.learner.navigator;
  if (FirmwareNavigator::validate(nav).has_value())
    return false;
  if (nav.xcs.population_size < 1 || nav.xcs.population_size > kMaxPopulationSize)
    return false;
  if (nav.max_speed != c.safety.motor.max_speed_mps ||
      nav.max_turn_rate != c.safety.motor.max_omega_radps)
    return false;
  if (nav.xcs.gradient_descent != (c.learner.method == LearnerMethod::kXcsGd))
    return false;
  if (!(nav.decision_period >= 1.0 / c.control.rate_hz))
    return false;
  if (!(c.persistence.save_interval_s >= 1.0))
    return false;
  if (c.realtime.fifo_priority < 0 || c.realtime.fifo_priority > 99 || c.realtime.cpu < -1)
    return false;
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > 64 * 1024)
    return 0;  // yaml-cpp guards its depth, but huge inputs only slow the search
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  swarm::firmware_app::ConfigResult result;
  try {
    result = swarm::firmware_app::parse_firmware_config(text, kPath);
  } catch (...) {
    __builtin_trap();  // the loader must not throw
  }
  if (!result) {
    if (!located(result.error))
      __builtin_trap();
    return 0;
  }
  if (!usable(result.config))
    __builtin_trap();
  return 0;
}
