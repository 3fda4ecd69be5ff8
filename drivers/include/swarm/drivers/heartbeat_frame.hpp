// Node heartbeat CAN frame codec (every node on a robot's bus, e.g. 10 Hz): a
// pure function pair over Linux `struct can_frame`, no I/O. Layout (classic
// CAN, 11-bit ids; see drivers/README.md):
//   id       0x700 + node, node 1..127 (the CANopen heartbeat id range)
//   dlc      4
//   byte 0   node state (NodeState)
//   byte 1   sequence number, +1 per heartbeat, wraps at 255
//   byte 2-3 fault flags, u16 little-endian, node-specific bits, 0 = no fault
#pragma once

#include <linux/can.h>

#include <cstdint>

#include "swarm/drivers/decode_error.hpp"

namespace swarm::drivers {

inline constexpr canid_t kHeartbeatBaseId = 0x700;
inline constexpr std::uint8_t kHeartbeatFrameLength = 4;
inline constexpr std::uint8_t kMinNodeId = 1;
inline constexpr std::uint8_t kMaxNodeId = 127;

// Node ids on one robot's bus.
inline constexpr std::uint8_t kRobotControllerNode = 1;  // the firmware (firmware_app)
inline constexpr std::uint8_t kPlantNode = 2;            // the simulated plant in HIL
inline constexpr std::uint8_t kMotorControllerNode = 3;
inline constexpr std::uint8_t kFirstSensorBoardNode = 16;  // sensor boards: 16, 17, ...

enum class NodeState : std::uint8_t {
  kBooting = 0,
  kOperational = 1,
  kFault = 2,     // the fault flags say what
  kSafeStop = 3,  // stopped on purpose (safe-stop command or lost peer)
};

struct Heartbeat {
  std::uint8_t node = kRobotControllerNode;
  NodeState state = NodeState::kBooting;
  std::uint8_t sequence = 0;
  std::uint16_t fault_flags = 0;
  friend bool operator==(const Heartbeat&, const Heartbeat&) = default;
};

// Result of a decode: `error == kNone` means `heartbeat` is valid.
struct HeartbeatDecodeResult {
  Heartbeat heartbeat;
  DecodeError error = DecodeError::kNone;
  explicit operator bool() const noexcept { return error == DecodeError::kNone; }
};

// Encodes a heartbeat. A node id outside [kMinNodeId, kMaxNodeId] is clamped
// to that range; a state other than the four known ones encodes as kFault.
can_frame encode_heartbeat(const Heartbeat& heartbeat) noexcept;

// Decodes a frame; any malformed frame gives an error and a default heartbeat.
// Ids 0x700 (node 0) and 0x780.. are not heartbeats (kUnknownId).
HeartbeatDecodeResult decode_heartbeat(const can_frame& frame) noexcept;

}  // namespace swarm::drivers
