// Fuzzes the parser of swarm_sim hil --fault SPEC (a user's flag): it must
// never crash, whatever it accepts must be within the documented bounds, and
// its description must parse again to the same kind and robot.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "swarm/sim/hil/fault_plan.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0)
    return 0;
  const std::size_t robots = 1 + data[0] % 16;
  const std::string_view spec(reinterpret_cast<const char*>(data + 1), size - 1);
  const swarm::sim::hil::FaultParseResult parsed = swarm::sim::hil::parse_fault(spec, robots);
  if (!parsed) {
    if (parsed.error.empty())
      std::abort();
    return 0;
  }
  const swarm::sim::hil::Fault& f = parsed.fault;
  if (f.robot < 1 || f.robot > robots)
    std::abort();
  if (!(f.probability >= 0.0 && f.probability <= 1.0))
    std::abort();
  if (!(f.at_s >= 0.0 && f.at_s <= 86400.0))
    std::abort();
  const bool has_duration = f.kind == swarm::sim::hil::FaultKind::kBusOff ||
                            f.kind == swarm::sim::hil::FaultKind::kLinkDown;
  if (has_duration && !(f.duration_s > 0.0 && f.duration_s <= 86400.0))
    std::abort();
  const swarm::sim::hil::FaultParseResult again =
      swarm::sim::hil::parse_fault(swarm::sim::hil::describe_fault(f), robots);
  if (!again || again.fault.kind != f.kind || again.fault.robot != f.robot)
    std::abort();
  return 0;
}
