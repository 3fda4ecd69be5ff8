// What the controller of one robot sees and does in the simulator: it gets
// the robot's observation each step and returns a motion command. Learning
// controllers (XCS-GD and friends) and the baselines (potential field,
// Bug2) implement the same interface, so swarm_sim and HIL drive them alike.
#pragma once

#include <cstdint>

#include "swarm/sim/geometry.hpp"
#include "swarm/sim/kinematics.hpp"
#include "swarm/sim/world.hpp"

namespace swarm::sim {

struct Observation {
  std::uint32_t robot = 0;
  double time = 0.0;                         // s since the episode started
  RangeScan scan;                            // this step's range readings
  const RangeSensorModel* sensor = nullptr;  // ray angles and range of `scan`
  UnicycleState self;                        // pose and speeds (localisation)
  Vec2 goal;
  double goal_radius = 0.3;
};

class RobotController {
 public:
  virtual ~RobotController() = default;
  // A new episode starts; `first` is the observation at its first step.
  virtual void start_episode(const Observation& first) = 0;
  virtual MotionCommand decide(const Observation& observation) = 0;
};

// Fills an observation of robot i of the world (sensing included).
void observe(World& world, std::size_t robot, Observation& observation) noexcept;

}  // namespace swarm::sim
