// What the controller of one robot sees and does in the simulator: it gets
// the robot's observation each step and returns a motion command. Learning
// controllers (XCS-GD and friends) and the baselines (potential field,
// Bug2) implement the same interface, so swarm_sim and HIL drive them alike.
#pragma once

#include <cstdint>
#include <span>
#include <string>

#include "swarm/sim/geometry.hpp"
#include "swarm/sim/kinematics.hpp"
#include "swarm/sim/world.hpp"

namespace swarm::sim {

// What a robot hears from a neighbour within communication range (the
// paper's wireless network; on the robots it arrives over DDS).
struct NeighbourMessage {
  std::uint32_t robot = 0;
  Vec2 position;
  double heading = 0.0;  // rad
  double speed = 0.0;    // m/s
  bool reached_goal = false;
};

struct Observation {
  std::uint32_t robot = 0;
  double time = 0.0;                         // s since the episode started
  RangeScan scan;                            // this step's range readings
  const RangeSensorModel* sensor = nullptr;  // ray angles and range of `scan`
  UnicycleState self;                        // pose and speeds (localisation)
  Vec2 goal;
  double goal_radius = 0.3;
  double radius = 0.2;     // the robot's (ranges are measured from its rim)
  double max_speed = 0.5;  // the robot's limits
  double max_turn_rate = 2.0;
  std::uint32_t contacts = 0;  // contact streaks so far this episode (a bumper count)
  bool in_contact = false;     // blocked at the last step
  bool reached_goal = false;
  // Neighbours heard this step; empty unless the run sets a communication
  // range. Valid during decide() only.
  std::span<const NeighbourMessage> neighbours;
};

class RobotController {
 public:
  virtual ~RobotController() = default;
  // A new episode starts; `first` is the observation at its first step.
  virtual void start_episode(const Observation& first) = 0;
  virtual MotionCommand decide(const Observation& observation) = 0;
  // The episode is over for this robot: it reached its goal
  // (last.reached_goal) or the episode hit its step limit. Learning
  // controllers take their final reward here.
  virtual void finish_episode(const Observation& /*last*/) {}
};

// The robots of a swarm whose decisions are made elsewhere: hardware in the
// loop, one firmware process per robot over its CAN bus. The episode runner
// hands over every robot's observation of a step at once and takes every
// command back, so the robots decide in parallel; robots at their goal are
// included (their firmware keeps stepping). A false return is a failure the
// remote side could not recover from: the runner ends the episode there and
// reports it (EpisodeOutcome::failed), error() says what happened.
class RemoteSwarm {
 public:
  virtual ~RemoteSwarm() = default;
  // A new episode starts; first[i] is robot i's observation at its first
  // step; `traced`: the run records this episode's trajectories.
  virtual bool start_episode(std::span<const Observation> first, bool traced) = 0;
  // One step: observations[i] of robot i in, commands[i] out.
  virtual bool exchange(std::span<const Observation> observations,
                        std::span<MotionCommand> commands) = 0;
  [[nodiscard]] virtual std::string error() const = 0;
};

// Fills an observation of robot i of the world (sensing included); leaves
// `neighbours` as it is.
void observe(World& world, std::size_t robot, Observation& observation) noexcept;

// Writes the messages of the robots within `range` metres of robot i (not
// itself), in robot order, up to out.size(); returns how many it wrote.
std::size_t gather_neighbours(const World& world, std::size_t robot, double range,
                              std::span<NeighbourMessage> out) noexcept;

}  // namespace swarm::sim
