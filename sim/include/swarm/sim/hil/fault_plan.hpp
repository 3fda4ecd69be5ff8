// Faults a HIL run injects, from `swarm_sim hil --fault SPEC` (repeatable):
//
//   drop:K=P          robot K's bus loses each frame with probability P (both
//                     directions; from the start)
//   corrupt:K=P       robot K's bus flips one data bit of a frame with
//                     probability P
//   bus-off:K@T+D     robot K's CAN node goes bus-off T s after the first step
//                     for D s (its writes are refused, it hears nothing, then
//                     a restarted error frame)
//   kill:K@T          SIGKILL to robot K's firmware T s after the first step
//                     (the plant starts it again: a crash and reboot)
//   link-down:K@T+D   robot K's network link goes down at T for D s
//                     (multi-host mode: its namespace's veth)
//
// K is a robot number (1..robots), P in [0, 1], T and D seconds of wall
// time (>= 0; D > 0): the faults hit the processes in real time, whatever
// the clock of the simulated world.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace swarm::sim::hil {

enum class FaultKind : std::uint8_t { kDrop, kCorrupt, kBusOff, kKill, kLinkDown };

struct Fault {
  FaultKind kind = FaultKind::kDrop;
  std::size_t robot = 1;     // 1-based
  double probability = 0.0;  // drop, corrupt
  double at_s = 0.0;         // bus-off, kill, link-down
  double duration_s = 0.0;   // bus-off, link-down
  bool done = false;         // started (timed faults)
  bool ended = false;        // over (faults with a duration)
};

struct FaultParseResult {
  Fault fault;
  std::string error;  // names what is wrong in the spec
  explicit operator bool() const noexcept { return error.empty(); }
};

// Parses one --fault spec; `robots` bounds K.
FaultParseResult parse_fault(std::string_view spec, std::size_t robots);

// The name of a fault kind as the spec writes it.
std::string_view fault_kind_name(FaultKind kind) noexcept;

// Describes a fault as the spec would write it (for logs and the summary).
std::string describe_fault(const Fault& fault);

}  // namespace swarm::sim::hil
