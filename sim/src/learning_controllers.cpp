#include "swarm/sim/learning_controllers.hpp"

#include <algorithm>
#include <cstdlib>

#include "swarm/core/population_codec.hpp"
#include "swarm/sim/swarm_channel.hpp"

namespace swarm::sim {

void ChannelLink::publish_rules(std::span<const core::SharedRuleRecord> rules) noexcept {
  channel_->publish(robot_, rules);
}

std::size_t ChannelLink::take_rules(std::span<core::SharedRuleRecord> out) noexcept {
  return channel_->read(robot_, cursor_, out);
}

void ChannelLink::publish_estimate(const core::SwarmEstimate& mine) noexcept {
  // The channel keeps the arrival part, on the swarm's shared clock.
  channel_->publish_estimate({robot_, mine.time_to_target, mine.at_target, mine.stamp});
}

void ChannelLink::hear_estimates(core::SwarmFeasibility& listener, double /*now*/) noexcept {
  channel_->hear_estimates(robot_, listener);
}

template <class N>
NavigationController<N>::NavigationController(const LearningControllerOptions& options)
    : options_(options), link_(options.board, options.robot) {}

template <class N>
NavigationController<N>::~NavigationController() = default;

template <class N>
core::NavigationObservation NavigationController<N>::convert(const Observation& o) const noexcept {
  core::NavigationObservation n;
  n.rays = std::min<std::size_t>(o.scan.rays, core::kMaxNavigationRays);
  for (std::size_t k = 0; k < n.rays; ++k) {
    n.range[k] = o.scan.distance[k];
    n.angle[k] = o.sensor != nullptr ? o.sensor->angles[k] : 0.0;
  }
  n.max_range = o.sensor != nullptr ? o.sensor->max_range : 2.0;
  n.x = o.self.x;
  n.y = o.self.y;
  n.heading = o.self.theta;
  n.speed = o.self.v;
  n.goal_x = o.goal.x;
  n.goal_y = o.goal.y;
  n.time = o.time;
  n.robot_radius = o.radius;
  n.contact = o.in_contact || o.contacts != contacts_seen_;
  n.at_goal = o.reached_goal;
  return n;
}

template <class N>
void NavigationController<N>::start_episode(const Observation& first) {
  if (!core_) {
    core::NavigatorSettings settings = core::default_navigator_settings();
    settings.max_speed = first.max_speed;
    settings.max_turn_rate = first.max_turn_rate;
    settings.xcs.gradient_descent = options_.gradient_descent;
    settings.guidance.enabled = options_.map_guidance;
    settings.commit_motion = options_.commit_motion;
    settings.stall_recovery = options_.stall_recovery;
    settings.movers.enabled = options_.predict_movers;
    if (options_.crossing_gate)
      core::enable_crossing_gate(settings);
    core::learner_parameters<typename N::LearnerParameters>(settings).seed = options_.seed;
    core::RobotControllerOptions core_options;
    core_options.robot = options_.robot;
    core_options.evaluation = options_.evaluation;
    core_options.share_rules = options_.share_rules;
    core_options.sharing = options_.sharing;
    core_ = std::make_unique<Core>(settings, core_options,
                                   options_.board != nullptr ? &link_ : nullptr);
    if (options_.initial_map != nullptr)
      core_->navigator().guidance_map().restore(*options_.initial_map,
                                                core_->navigator().settings().guidance);
    if constexpr (Core::kSharesRules) {
      if (!options_.initial_population.empty()) {
        // Checked by the caller (check_population_for): a failure leaves the
        // learner empty, and the run reports it through its results.
        (void)core::load_population(core_->navigator().learner(), options_.initial_population);
      }
    }
  }
  contacts_seen_ = first.contacts;
  core_->start_episode(convert(first));
}

template <class N>
MotionCommand NavigationController<N>::decide(const Observation& o) {
  const core::ControlStep step = core_->step(convert(o));
  if (step.decided)
    contacts_seen_ = o.contacts;
  return {step.command.v, step.command.omega};
}

template <class N>
void NavigationController<N>::finish_episode(const Observation& last) {
  core_->finish_episode(convert(last));
}

template class NavigationController<core::XcsNavigator<4096>>;
template class NavigationController<core::StrengthLcsNavigator<4096>>;
template class NavigationController<core::QLearningNavigator<16384>>;

}  // namespace swarm::sim
