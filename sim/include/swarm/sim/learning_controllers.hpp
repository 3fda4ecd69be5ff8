// The learning controllers of swarm_sim: the core robot controller
// (core/robot_controller.hpp, the same one the firmware runs) behind the
// simulator's controller interface, with XCS-GD, plain XCS, the paper's
// strength-based LCS or tabular Q-learning as the learner. In training it
// learns while it drives (explore mode, online, multistep), in evaluation it
// only acts (exploit). The swarm side (arrival estimates, eqs. 13-15, and
// the public rule set) goes through the SwarmChannel: in process, or DDS as
// on the robots.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <span>

#include "swarm/core/leader_estimate.hpp"
#include "swarm/core/learning_navigator.hpp"
#include "swarm/core/robot_controller.hpp"
#include "swarm/core/rule_sharing.hpp"
#include "swarm/sim/controller.hpp"

namespace swarm::sim {

class SwarmChannel;

struct LearningControllerOptions {
  bool gradient_descent = true;  // XCS learners: XCS-GD; false: plain XCS
  bool evaluation = false;       // exploit only, no learning
  std::uint64_t seed = 1;
  std::uint32_t robot = 0;        // id of the robot (origin of its rules and estimates)
  SwarmChannel* board = nullptr;  // the swarm's board; null: the robot is alone
  bool share_rules = true;        // XCS learners: publish and take rules on the board
  bool map_guidance = true;       // steer by the robot's own map (core/guidance_map.hpp)
  bool commit_motion = true;      // exploit only: NavigatorSettings::commit_motion
  bool stall_recovery = true;     // exploit only: NavigatorSettings::stall_recovery
  bool predict_movers = false;    // NavigatorSettings::movers.enabled
  bool crossing_gate = false;     // core::enable_crossing_gate (with predict_movers)
  std::span<const std::uint8_t> initial_population;  // XCS learners: a saved population
  const core::KeptMap<>* initial_map = nullptr;      // a saved map (read_saved_map); null: empty
  core::RuleSharingSettings sharing;
};

// One robot's view of a SwarmChannel (which serves the whole swarm), as the
// core robot controller's link.
class ChannelLink final : public core::RobotSwarmLink {
 public:
  ChannelLink(SwarmChannel* channel, std::uint32_t robot) noexcept
      : channel_(channel), robot_(robot) {}
  void publish_rules(std::span<const core::SharedRuleRecord> rules) noexcept override;
  std::size_t take_rules(std::span<core::SharedRuleRecord> out) noexcept override;
  void publish_estimate(const core::SwarmEstimate& mine) noexcept override;
  void hear_estimates(core::SwarmFeasibility& listener, double now) noexcept override;

 private:
  SwarmChannel* channel_;
  std::uint32_t robot_;
  std::uint64_t cursor_ = 0;  // the robot's bookmark in the channel's rules
};

template <class NavigatorType>
class NavigationController final : public RobotController {
 public:
  using Navigator = NavigatorType;
  using Learner = typename Navigator::Learner;
  using Core = core::RobotController<Navigator>;

  explicit NavigationController(const LearningControllerOptions& options);
  ~NavigationController() override;

  void start_episode(const Observation& first) override;
  MotionCommand decide(const Observation& observation) override;
  void finish_episode(const Observation& last) override;

  // Null before the first episode.
  Navigator* navigator() noexcept { return core_ ? &core_->navigator() : nullptr; }
  // Decisions the robot took (0 before the first episode).
  std::uint64_t decisions() const noexcept { return core_ ? core_->decisions() : 0; }
  // fit3 (eq. 15) at the last decision.
  double feasibility() const noexcept { return core_ ? core_->feasibility() : 1.0; }

 private:
  core::NavigationObservation convert(const Observation& o) const noexcept;

  LearningControllerOptions options_;
  ChannelLink link_;
  std::unique_ptr<Core> core_;
  std::uint32_t contacts_seen_ = 0;
};

using XcsNavigationController = NavigationController<core::XcsNavigator<4096>>;
using StrengthLcsNavigationController = NavigationController<core::StrengthLcsNavigator<4096>>;
using QLearningNavigationController = NavigationController<core::QLearningNavigator<16384>>;

extern template class NavigationController<core::XcsNavigator<4096>>;
extern template class NavigationController<core::StrengthLcsNavigator<4096>>;
extern template class NavigationController<core::QLearningNavigator<16384>>;

}  // namespace swarm::sim
