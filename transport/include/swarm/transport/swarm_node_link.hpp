// A robot's core::SwarmLink over its Fast DDS node: the core robot
// controller's rules and arrival estimates go to and come from the
// SwarmNode's control-side queues (swarm/rules, swarm/leader). Used by the
// firmware on the robots and by the simulator's DDS channel; noexcept,
// allocation-free and non-blocking like the queues under it.
//
// Robot numbering: the core's index is the DDS robot id minus one.
// Received estimates are stamped with the receiver's clock (`now`), for
// robots that share no clock, or keep the sender's stamp (kSender) when all
// run on one clock (a simulation).
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "swarm/core/leader_estimate.hpp"
#include "swarm/core/shared_rule.hpp"
#include "swarm/core/swarm_link.hpp"
#include "swarm/transport/swarm_node.hpp"

namespace swarm::transport {

enum class EstimateClock : std::uint8_t { kReceiver, kSender };

template <class Record>
class SwarmNodeLink final : public core::SwarmLink<Record> {
 public:
  static constexpr std::size_t kMaxRobots = core::SwarmFeasibility::kMaxRobots;

  // `node` must outlive the link; `condition_length` is the learner's (the
  // length every shared rule must have).
  SwarmNodeLink(SwarmNode& node, std::uint16_t condition_length, EstimateClock clock) noexcept
      : node_(node), condition_length_(condition_length), clock_(clock) {}

  void publish_rules(std::span<const Record> rules) noexcept override {
    for (const Record& record : rules) {
      // The node sets origin and sequence number.
      node_.publish_rule(core::to_shared_rule(record, node_.robot_id(), 0, condition_length_));
    }
  }

  std::size_t take_rules(std::span<Record> out) noexcept override {
    std::size_t written = 0;
    core::SharedRule rule;
    while (written < out.size() && node_.take_rule(rule)) {
      if (core::from_shared_rule(rule, condition_length_, out[written])) {
        ++written;
      } else {
        ++unfit_rules_;
      }
    }
    return written;
  }

  void publish_estimate(const core::SwarmEstimate& mine) noexcept override {
    // A robot hears itself at once, on its own clock.
    remember(node_.robot_id(),
             {index_of(node_.robot_id()), mine.time_to_target, mine.at_target, mine.stamp});
    node_.publish_estimate(mine);
  }

  void receive(double now) noexcept override {
    core::SwarmEstimate sample;
    while (node_.take_estimate(sample)) {
      if (sample.robot == 0 || sample.robot > kMaxRobots)
        continue;  // validated by the node; kept out of the table regardless
      const double heard_at = clock_ == EstimateClock::kSender ? sample.stamp : now;
      remember(sample.robot, sample.arrival(heard_at));
      ++estimates_heard_;
    }
  }

  void hear_estimates(core::SwarmFeasibility& listener, double now) noexcept override {
    receive(now);
    for (std::size_t i = 0; i < known_count_; ++i) {
      if (known_[i])
        listener.hear(heard_[i]);
    }
  }

  // Forgets every estimate heard (a new episode in a simulation).
  void clear_estimates() noexcept {
    core::SwarmEstimate stale;
    while (node_.take_estimate(stale)) {
    }
    known_ = {};
    known_count_ = 0;
  }

  // Received rules that do not fit this learner (another condition length).
  [[nodiscard]] std::uint64_t unfit_rules() const noexcept { return unfit_rules_; }
  [[nodiscard]] std::uint64_t estimates_heard() const noexcept { return estimates_heard_; }
  [[nodiscard]] SwarmNode& node() noexcept { return node_; }

 private:
  static std::uint32_t index_of(std::uint16_t robot_id) noexcept {
    return static_cast<std::uint32_t>(robot_id) - 1U;
  }
  void remember(std::uint16_t robot_id, const core::ArrivalEstimate& estimate) noexcept {
    const std::size_t i = index_of(robot_id);
    if (robot_id == 0 || i >= kMaxRobots)
      return;
    heard_[i] = estimate;
    heard_[i].robot = static_cast<std::uint32_t>(i);
    known_[i] = true;
    known_count_ = std::max(known_count_, i + 1);  // hear only up to the highest id seen
  }

  SwarmNode& node_;
  std::uint16_t condition_length_;
  EstimateClock clock_;
  std::array<core::ArrivalEstimate, kMaxRobots> heard_{};
  std::array<bool, kMaxRobots> known_{};
  std::size_t known_count_ = 0;
  std::uint64_t unfit_rules_ = 0;
  std::uint64_t estimates_heard_ = 0;
};

}  // namespace swarm::transport
