// The simulated CAN bus: a userspace bus that behaves like a vcan interface
// for several processes on one machine, also across network namespaces.
//
// Mechanism: the bus is a file, DIR/NAME.bus (DIR is $SWARM_CAN_SIM_DIR, else
// /dev/shm/swarm-can-UID, mode 0700: the user's own), mapped into every node's memory. It holds a
// ring of kSimBusFrames frames in one global order (a CAN bus's arbitration order): a writer takes
// the bus's robust process-shared mutex for the few stores of one frame (not priority-inheriting:
// the simulated bus serves simulation and HIL, a robot's control loop uses SocketCAN; and qemu-user
// 7.2, which runs the cross builds' tests, crashes on a contended PI mutex); readers are lock-free,
// each with its own cursor, and detect being lapped (counted as rx_lost). A reader sleeps on its
// own FIFO, DIR/NAME.node<K>.wake; a writer writes one byte to the FIFO of
// each node that said it is about to sleep, so a busy reader costs writers
// nothing. Node slots are claimed with open-file-description locks on the bus
// file, which the kernel releases when a process dies: nodes join and leave
// at any time, in any order, with no daemon; the first node to open a bus
// creates it.
//
// URI: sim:NAME[?key=value&...], NAME of [A-Za-z0-9_.-], at most 48 characters.
// Keys: node=LABEL (the node's name, for fault injection), and the bus model
// (applies to the whole bus when given; the last node to set it wins):
// bitrate=BITS_PER_S (0: no timing model), txqueue=FRAMES, drop=P, corrupt=P,
// seed=N.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "swarm/drivers/can_port.hpp"

namespace swarm::drivers {

inline constexpr std::size_t kSimBusNodes = 16;     // nodes on one bus at once
inline constexpr std::size_t kSimBusFrames = 4096;  // frames a slow reader may lag
inline constexpr std::size_t kSimBusNameLength = 48;
inline constexpr std::size_t kSimNodeLabelLength = 32;

// The optional physical model of the bus. With a bit rate each frame takes
// its worst-case stuffed length on the wire; frames queue behind each other
// and reach readers when their transmission ends; a writer whose backlog
// exceeds its transmit queue gets kBusy (SocketCAN's ENOBUFS).
struct SimBusModel {
  std::uint32_t bitrate = 0;           // bit/s; 0 = no timing model
  std::uint32_t tx_queue_frames = 10;  // frames a node may have waiting (txqueuelen)
  double drop_probability = 0.0;       // each frame is lost on the wire
  double corrupt_probability = 0.0;    // each frame has one bit flipped in its data
  std::uint64_t seed = 1;              // of the bus's fault generator

  friend bool operator==(const SimBusModel&, const SimBusModel&) = default;
};

// Empty if the model is valid, else what is wrong.
std::string validate(const SimBusModel& model);

// Bits a classic frame occupies on the wire, worst-case bit stuffing and the
// interframe space included (for example 135 for an 8-byte standard frame).
std::uint32_t frame_bits_on_wire(const can_frame& frame) noexcept;

// What the bus as a whole has seen since it was created.
struct SimBusStatistics {
  std::uint64_t frames_delivered = 0;  // put on the bus
  std::uint64_t frames_dropped = 0;    // lost by the fault model
  std::uint64_t frames_corrupted = 0;  // delivered with a flipped bit
  std::uint64_t frames_refused_busy = 0;
  std::uint64_t frames_refused_bus_off = 0;
  std::uint64_t busy_ns = 0;        // wire time of the delivered frames (bit-rate model)
  std::int64_t model_since_ns = 0;  // CLOCK_MONOTONIC when the model was last set
  std::size_t live_nodes = 0;
  // Fraction of wall time the wire was busy since the model was set.
  [[nodiscard]] double load(std::int64_t now_ns) const noexcept;
};

struct SimCanPortSettings {
  std::string label;         // node label (URI key node=)
  bool apply_model = false;  // set `model` on the bus when joining
  SimBusModel model;
  std::string directory;  // empty: sim_bus_directory()
};

// $SWARM_CAN_SIM_DIR, else /dev/shm/swarm-can-UID (or /tmp/swarm-can-UID without
// /dev/shm), UID the user's id: a bus is its user's, created 0700 / 0600.
std::string sim_bus_directory();

class SimCanPort final : public CanPort {
 public:
  struct OpenResult {
    std::unique_ptr<SimCanPort> port;
    std::string error;
    explicit operator bool() const noexcept { return port != nullptr; }
  };

  // Joins bus `name` (creating it if this is the first node).
  static OpenResult open(std::string_view name, const CanPortOptions& options,
                         const SimCanPortSettings& settings = {});
  // Parses the part of a sim: URI after "sim:" into a bus name and settings.
  static std::string parse_uri(std::string_view rest, std::string& name,
                               SimCanPortSettings& settings);

  ~SimCanPort() override;

  ReadStatus read(ReceivedFrame& out) noexcept override;
  WriteStatus write(const can_frame& frame) noexcept override;
  [[nodiscard]] int poll_fd() const noexcept override;
  [[nodiscard]] const CanPortCounters& counters() const noexcept override;
  [[nodiscard]] BusState bus_state() const noexcept override;
  [[nodiscard]] int last_errno() const noexcept override;
  [[nodiscard]] std::string_view interface_name() const noexcept override;

  // Sets the bus model for every node (validate() it first; invalid ones are ignored).
  bool set_bus_model(const SimBusModel& model) noexcept;
  [[nodiscard]] SimBusModel bus_model() const noexcept;
  // Puts the nodes labelled `label` (every other node when empty) bus-off for
  // `duration_ns`: each gets a bus-off error frame, its writes are refused
  // with kBusOff, and when the time is over it gets a restarted error frame.
  // Returns how many nodes it hit.
  std::size_t inject_bus_off(std::int64_t duration_ns, std::string_view label = {}) noexcept;
  [[nodiscard]] SimBusStatistics bus_statistics() const noexcept;
  [[nodiscard]] std::size_t node_index() const noexcept;

  struct State;

 private:
  explicit SimCanPort(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

}  // namespace swarm::drivers
