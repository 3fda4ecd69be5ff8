// The learning controllers of swarm_sim: the core's learning navigator
// (core/learning_navigator.hpp) behind the simulator's controller
// interface, with XCS-GD, plain XCS, the paper's strength-based LCS or
// tabular Q-learning as the learner. It decides every decision_period
// seconds and holds the command in between, deciding at once when the
// safety shield no longer allows the held primitive (the shield runs at the
// control rate); in training it learns while it drives (explore mode,
// online, multistep), in evaluation it only acts (exploit).
//
// Swarm side, through the SwarmChannel (in process, or DDS as on the robots):
// at each decision the robot publishes its arrival estimate (eq. 13: its
// position, speed and heading against its goal, Sigma = the safety radius
// R), hears the others', elects the leader and computes P_system (eq. 14)
// and fit3 (eq. 15). fit3 gates the GA (eq. 16, when the navigator's
// swarm_fitness is on) and rule publication. The XCS learners also share
// rules when the run shares (the public rule set); the LCS and Q-learning
// baselines do not (their rules have no accuracy to vouch for them).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <type_traits>

#include "swarm/core/leader_estimate.hpp"
#include "swarm/core/learning_navigator.hpp"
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
  std::span<const std::uint8_t> initial_population;  // XCS learners: a saved population
  core::RuleSharingSettings sharing;
};

// A robot's side of the public rule set (XCS learners only).
template <class Learner, bool Shares>
struct RuleSharingState {
  explicit RuleSharingState(const core::RuleSharingSettings&) noexcept {}
};
template <class Learner>
struct RuleSharingState<Learner, true> {
  explicit RuleSharingState(const core::RuleSharingSettings& settings) noexcept
      : sharer(settings) {}
  core::RuleSharer<Learner> sharer;
  std::uint64_t cursor = 0;
  std::array<typename Learner::Init, core::kMaxRulesPerPublication> buffer{};
};

template <class NavigatorType>
class NavigationController final : public RobotController {
 public:
  using Navigator = NavigatorType;
  using Learner = typename Navigator::Learner;
  static constexpr bool kSharesRules =
      std::is_same_v<typename Navigator::LearnerParameters, core::XcsParameters>;

  explicit NavigationController(const LearningControllerOptions& options);
  ~NavigationController() override;

  void start_episode(const Observation& first) override;
  MotionCommand decide(const Observation& observation) override;
  void finish_episode(const Observation& last) override;

  Navigator* navigator() noexcept { return navigator_.get(); }
  // fit3 (eq. 15) at the last decision.
  double feasibility() const noexcept { return fit3_; }

 private:
  core::NavigationObservation convert(const Observation& o) const noexcept;
  void update_feasibility(const Observation& o) noexcept;
  void share_rules(const Observation& o) noexcept;

  LearningControllerOptions options_;
  std::unique_ptr<Navigator> navigator_;
  RuleSharingState<Learner, kSharesRules> rules_;
  core::SwarmFeasibility feasibility_;
  double fit3_ = 1.0;
  double next_decision_ = 0.0;
  std::uint32_t contacts_seen_ = 0;
  MotionCommand command_{};
};

using XcsNavigationController = NavigationController<core::XcsNavigator<4096>>;
using StrengthLcsNavigationController = NavigationController<core::StrengthLcsNavigator<4096>>;
using QLearningNavigationController = NavigationController<core::QLearningNavigator<16384>>;

extern template class NavigationController<core::XcsNavigator<4096>>;
extern template class NavigationController<core::StrengthLcsNavigator<4096>>;
extern template class NavigationController<core::QLearningNavigator<16384>>;

}  // namespace swarm::sim
