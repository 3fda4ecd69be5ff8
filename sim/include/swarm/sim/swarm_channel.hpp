// How the robots of a simulated swarm reach each other: the public rule set
// (swarm/rules) and each robot's arrival estimate (swarm/leader). Two
// implementations: SharedRuleBoard, in process and deterministic (the
// default), and DdsSwarmChannel (sim/hil/), which gives every simulated
// robot its own transport::SwarmNode so that rules and estimates go over
// Fast DDS as on the robots (swarm_sim --transport dds).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "swarm/core/leader_estimate.hpp"
#include "swarm/core/learning_navigator.hpp"

namespace swarm::sim {

class SwarmChannel {
 public:
  using Record = core::XcsNavigator<4096>::Learner::Init;

  virtual ~SwarmChannel() = default;
  SwarmChannel() = default;
  SwarmChannel(const SwarmChannel&) = delete;
  SwarmChannel& operator=(const SwarmChannel&) = delete;

  // Robot `origin` offers `rules` to the public rule set.
  virtual void publish(std::uint32_t origin, std::span<const Record> rules) noexcept = 0;
  // The rules others published that robot `reader` has not seen yet (up to
  // out.size(); `cursor` is the reader's own bookmark). Returns how many.
  virtual std::size_t read(std::uint32_t reader, std::uint64_t& cursor,
                           std::span<Record> out) noexcept = 0;
  // A robot's own arrival estimate (eq. 13); its latest replaces the last.
  virtual void publish_estimate(const core::ArrivalEstimate& estimate) noexcept = 0;
  // A new episode: the estimates of the last one are gone.
  virtual void clear_estimates() noexcept = 0;
  // Lets robot `listener_robot`'s `listener` hear every estimate it knows of
  // (its own included).
  virtual void hear_estimates(std::uint32_t listener_robot,
                              core::SwarmFeasibility& listener) noexcept = 0;
};

}  // namespace swarm::sim
