// The robot controller: what runs at every control step of a robot, in the
// simulator (sim/learning_controllers.hpp) and on the robot (firmware_app),
// the same code on both. It holds the learning navigator
// (learning_navigator.hpp) and the robot's side of the swarm:
//
//   - a decision every decision_period seconds, the command held in between;
//     a new decision at once when the safety shield (checked at every
//     control step) no longer allows the held primitive;
//   - at each decision the robot's arrival estimate (eq. 13: its position,
//     speed and heading against its goal, Sigma = the safety radius R) is
//     published, the swarm's estimates are heard, the leader elected, and
//     P_system (eq. 14) and fit3 (eq. 15) computed; fit3 gates the GA
//     (eq. 16, with the navigator's swarm_fitness on) and rule publication;
//   - XCS learners share rules (the public rule set, rule_sharing.hpp):
//     publish behind the gate (1 + fit1) * fit3 and take in the others'.
//     The strength-based LCS and Q-learning do not (their rules have no
//     accuracy to vouch for them).
//
// Time is the caller's clock in seconds (simulated time, or the robot's
// monotonic clock); one clock per controller. Allocation-free after
// construction; every call is noexcept.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <span>
#include <type_traits>

#include "swarm/core/leader_estimate.hpp"
#include "swarm/core/learning_navigator.hpp"
#include "swarm/core/rule_sharing.hpp"
#include "swarm/core/swarm_link.hpp"

namespace swarm::core {

// The record type of the public rule set: an XCS navigator's classifier.
using SharedRuleRecord = XcsNavigator<4096>::Learner::Init;
using RobotSwarmLink = SwarmLink<SharedRuleRecord>;

struct RobotControllerOptions {
  std::uint32_t robot = 0;      // core robot index (DDS robot id - 1)
  bool evaluation = false;      // exploit only, no learning, no rule publication
  bool share_rules = true;      // XCS learners: publish and take rules
  RuleSharingSettings sharing;  // what and how often to publish
};

// What the robot does this control step.
struct ControlStep {
  VelocityCommand command;
  bool decided = false;  // a new decision was taken this step
};

template <class NavigatorType>
class RobotController {
 public:
  using Navigator = NavigatorType;
  using Learner = typename Navigator::Learner;
  static constexpr bool kSharesRules =
      std::is_same_v<typename Navigator::LearnerParameters, XcsParameters>;

  // Precondition: Navigator::validate(settings) is nullopt. Allocates the
  // navigator (large); `link` may be null (a robot alone) and must outlive
  // the controller.
  RobotController(const NavigatorSettings& settings, const RobotControllerOptions& options,
                  RobotSwarmLink* link)
      : options_(options),
        link_(link),
        navigator_(std::make_unique<Navigator>(settings)),
        rules_(options.sharing) {}

  // A new episode starts at `first` (the population stays).
  void start_episode(const NavigationObservation& first) noexcept {
    feasibility_.clear();
    fit3_ = 1.0;
    if constexpr (kSharesRules)
      rules_.sharer.restart_schedule();
    navigator_->start_episode(first);
    next_decision_ = first.time;
    command_ = {};
  }

  // One control step: decides when a decision is due, else holds.
  ControlStep step(const NavigationObservation& now) noexcept {
    ControlStep out;
    if (period_due(now.time) || !navigator_->holds_safe_action(now)) {
      update_feasibility(now);
      command_ = navigator_->decide(now, mode(), fit3_);
      share_rules(now);
      start_period(now.time);
      ++decisions_;
      out.decided = true;
    }
    out.command = command_;
    return out;
  }

  // The episode is over for this robot: at its goal (`last.at_goal`: the
  // last decision is rewarded) or at a step limit (it is dropped).
  void finish_episode(const NavigationObservation& last) noexcept {
    if (last.at_goal)
      navigator_->decide(last, mode(), fit3_);  // rewards the last decision, trial over
    navigator_->end_episode();
  }

  // Not deciding (at its goal waiting for the next episode, or held in a
  // safe stop by the firmware's loop) while the others drive: at each
  // decision period it takes in the rules they published, as a decision
  // would (RuleSharer::take's bound per decision holds). Without it a
  // bounded link drops what arrives meanwhile: the firmware's DDS queue
  // holds 256 rules, and a robot that waited a whole episode at its goal in
  // HIL lost a third of the swarm's rules that way.
  void listen_between_decisions(double time) noexcept {
    if (!period_due(time))
      return;
    start_period(time);
    take_shared_rules();
  }

  // Forces a new decision at the next step (e.g. after a safe stop: the
  // held command is stale).
  void decide_at_next_step() noexcept { next_decision_ = -std::numeric_limits<double>::infinity(); }

  Navigator& navigator() noexcept { return *navigator_; }
  const Navigator& navigator() const noexcept { return *navigator_; }
  // fit3 (eq. 15) and P_system (eq. 14) at the last decision.
  double feasibility() const noexcept { return fit3_; }
  double p_system() const noexcept { return p_system_; }
  std::uint64_t decisions() const noexcept { return decisions_; }
  // Rules published and taken in (XCS learners; 0 otherwise).
  std::uint64_t rules_published() const noexcept {
    if constexpr (kSharesRules)
      return rules_.sharer.published();
    return 0;
  }
  std::uint64_t rules_taken() const noexcept {
    if constexpr (kSharesRules)
      return rules_.sharer.taken();
    return 0;
  }
  // Rules received in a decision beyond the bound it takes in (RuleSharer::
  // over_bound): read from the link and dropped, bounded influence.
  std::uint64_t rules_over_bound() const noexcept {
    if constexpr (kSharesRules)
      return rules_.sharer.over_bound();
    return 0;
  }
  const RobotControllerOptions& options() const noexcept { return options_; }

 private:
  // A robot's side of the public rule set (XCS learners only).
  template <bool Shares, class = void>
  struct RuleState {
    explicit RuleState(const RuleSharingSettings&) noexcept {}
  };
  template <class Unused>
  struct RuleState<true, Unused> {
    static_assert(std::is_same_v<typename Learner::Init, SharedRuleRecord>,
                  "an XCS learner whose rules the public rule set cannot carry");
    explicit RuleState(const RuleSharingSettings& settings) noexcept : sharer(settings) {}
    RuleSharer<Learner> sharer;
    std::array<SharedRuleRecord, kMaxRulesPerPublication> buffer{};
  };

  // The decision period: due at `time` (step decides, listen_between_decisions takes
  // in rules), and the next one starting at `time`.
  bool period_due(double time) const noexcept { return time + 1e-9 >= next_decision_; }
  void start_period(double time) noexcept {
    next_decision_ = time + navigator_->settings().decision_period;
  }

  XcsMode mode() const noexcept {
    return options_.evaluation ? XcsMode::kExploit : XcsMode::kExplore;
  }

  // eq. (13)-(15): publish this robot's arrival estimate, hear the swarm's,
  // and derive fit3 from P_system.
  void update_feasibility(const NavigationObservation& o) noexcept {
    if (link_ == nullptr)
      return;
    MotionEstimate self;
    self.position = {o.x, o.y};
    self.speed = o.speed;
    self.azimuth = o.heading;
    MotionEstimate target;
    target.position = {o.goal_x, o.goal_y};
    const std::optional<double> t =
        predicted_meeting_time(self, target, navigator_->settings().encoding.safety_radius);
    SwarmEstimate mine;
    mine.robot = static_cast<std::uint16_t>(options_.robot + 1);
    mine.stamp = o.time;
    mine.motion = self;
    mine.target = target.position;
    mine.time_to_target = t.value_or(std::numeric_limits<double>::infinity());
    mine.at_target = o.at_goal;
    const std::optional<LeaderView> leader = feasibility_.leader(o.time);
    if (leader) {
      mine.leader_robot = static_cast<std::uint16_t>(leader->robot + 1);
      mine.t_leader = leader->t_leader;
    }
    mine.p_system = p_system_;
    link_->publish_estimate(mine);
    link_->hear_estimates(feasibility_, o.time);
    p_system_ = feasibility_.p_system(o.time);
    fit3_ = feasibility_fitness(p_system_);
  }

  void share_rules(const NavigationObservation& o) noexcept {
    if constexpr (kSharesRules) {
      if (link_ == nullptr || !options_.share_rules || options_.evaluation)
        return;
      // Publish behind the gate (1 + fit1) * fit3: fit1 (eq. 11) from the
      // nearest reading of the decision just taken, fit3 from the leader
      // estimate (eq. 15).
      const double nearest = navigator_->last_situation().nearest_range;
      const double gate =
          (1.0 + safety_fitness(nearest, navigator_->settings().encoding.safety_radius)) * fit3_;
      auto& buffer = rules_.buffer;
      const std::size_t picked = rules_.sharer.pick(navigator_->learner(), o.time, gate, buffer);
      link_->publish_rules({buffer.data(), picked});
      take_shared_rules();
    }
  }

  // Takes in what the others published since the last look.
  void take_shared_rules() noexcept {
    if constexpr (kSharesRules) {
      if (link_ == nullptr || !options_.share_rules || options_.evaluation)
        return;
      auto& buffer = rules_.buffer;
      const std::size_t received = link_->take_rules(buffer);
      rules_.sharer.take(navigator_->learner(), {buffer.data(), received});
    }
  }

  RobotControllerOptions options_;
  RobotSwarmLink* link_;
  std::unique_ptr<Navigator> navigator_;
  RuleState<kSharesRules> rules_;
  SwarmFeasibility feasibility_;
  double fit3_ = 1.0;
  double p_system_ = 1.0;
  double next_decision_ = 0.0;
  std::uint64_t decisions_ = 0;
  VelocityCommand command_{};
};

}  // namespace swarm::core
