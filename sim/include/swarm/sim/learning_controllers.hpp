// The learning controllers of swarm_sim: the core's XCS navigator (XCS-GD,
// or plain XCS without the gradient) behind the simulator's controller
// interface. It decides every decision_period seconds and holds the command
// in between, deciding at once when the safety shield no longer allows the
// held primitive (the shield runs at the control rate); in training it
// learns while it drives (explore mode, online, multistep), in evaluation it
// only acts (exploit).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <span>

#include "swarm/core/rule_sharing.hpp"
#include "swarm/core/xcs_navigator.hpp"
#include "swarm/sim/controller.hpp"

namespace swarm::sim {

class SharedRuleBoard;

struct LearningControllerOptions {
  bool gradient_descent = true;  // XCS-GD; false: plain XCS
  bool evaluation = false;       // exploit only, no learning
  std::uint64_t seed = 1;
  std::uint32_t robot = 0;                           // origin of the rules it publishes
  SharedRuleBoard* rule_board = nullptr;             // the public rule set; null: no sharing
  std::span<const std::uint8_t> initial_population;  // a saved population to start from
  core::RuleSharingSettings sharing;
};

class XcsNavigationController final : public RobotController {
 public:
  using Navigator = core::XcsNavigator<4096>;

  explicit XcsNavigationController(const LearningControllerOptions& options);
  ~XcsNavigationController() override;

  void start_episode(const Observation& first) override;
  MotionCommand decide(const Observation& observation) override;
  void finish_episode(const Observation& last) override;

  Navigator* navigator() noexcept { return navigator_.get(); }

 private:
  core::NavigationObservation convert(const Observation& o) const noexcept;

  LearningControllerOptions options_;
  void share_rules(const Observation& o);

  std::unique_ptr<Navigator> navigator_;
  core::RuleSharer<Navigator::Learner> sharer_;
  std::uint64_t board_cursor_ = 0;
  std::array<Navigator::Learner::Init, core::kMaxRulesPerPublication>
      rule_buffer_{};  // made at the first episode (needs the robot's limits)
  double next_decision_ = 0.0;
  std::uint32_t contacts_seen_ = 0;
  MotionCommand command_{};
};

}  // namespace swarm::sim
