// One robot's connection to the rest of its swarm, as the core robot
// controller sees it: the public rule set (swarm/rules) and the arrival
// estimates (swarm/leader). Implementations: the simulator's in-process
// board, and a Fast DDS node (transport/swarm_node_link.hpp) on the robots
// and in HIL. Every call is made from the control loop: noexcept, bounded,
// allocation-free, never blocking.
//
// Robot numbering: the core's robot index (ArrivalEstimate::robot, the
// SwarmFeasibility slot) is the DDS robot id minus one.
#pragma once

#include <cstddef>
#include <span>

#include "swarm/core/leader_estimate.hpp"

namespace swarm::core {

template <class Record>
class SwarmLink {
 public:
  virtual ~SwarmLink() = default;
  SwarmLink() = default;
  SwarmLink(const SwarmLink&) = delete;
  SwarmLink& operator=(const SwarmLink&) = delete;

  // Offers this robot's picked rules to the public rule set.
  virtual void publish_rules(std::span<const Record> rules) noexcept = 0;
  // Rules the others published that this robot has not taken yet, up to
  // out.size(); returns how many it wrote.
  virtual std::size_t take_rules(std::span<Record> out) noexcept = 0;
  // This robot's estimate (eq. 13; its leader and P_system as it sees them).
  virtual void publish_estimate(const SwarmEstimate& mine) noexcept = 0;
  // Lets `listener` hear every estimate this robot knows of (its own
  // included). `now` is the controller's clock: a link whose robots share
  // no clock (real robots) stamps what it receives with it; one on a shared
  // clock (the simulator) keeps the sender's stamp.
  virtual void hear_estimates(SwarmFeasibility& listener, double now) noexcept = 0;
  // Takes in what arrived since the last call, stamping it with `now`; a
  // controller that does not decide at every step (a robot standing still)
  // calls it every step so that what it hears later is not taken as fresh.
  // Links that keep the sender's clock need nothing here.
  virtual void receive(double /*now*/) noexcept {}
};

}  // namespace swarm::core
