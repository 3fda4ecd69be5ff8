#include "swarm/sim/learning_controllers.hpp"

#include <algorithm>

#include "swarm/core/population_codec.hpp"
#include "swarm/sim/swarm_channel.hpp"

namespace swarm::sim {

template <class N>
NavigationController<N>::NavigationController(const LearningControllerOptions& options)
    : options_(options), rules_(options.sharing) {}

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
  if (!navigator_) {
    core::NavigatorSettings settings = core::default_navigator_settings();
    settings.max_speed = first.max_speed;
    settings.max_turn_rate = first.max_turn_rate;
    settings.xcs.gradient_descent = options_.gradient_descent;
    core::learner_parameters<typename N::LearnerParameters>(settings).seed = options_.seed;
    navigator_ = std::make_unique<N>(settings);
    if constexpr (kSharesRules) {
      if (!options_.initial_population.empty()) {
        // Checked by the caller (check_population_for): a failure leaves the
        // learner empty, and the run reports it through its results.
        (void)core::load_population(navigator_->learner(), options_.initial_population);
      }
    }
  }
  contacts_seen_ = first.contacts;
  feasibility_.clear();
  fit3_ = 1.0;
  if constexpr (kSharesRules)
    rules_.sharer.restart_schedule();
  navigator_->start_episode(convert(first));
  next_decision_ = first.time;
  command_ = {};
}

// eq. (13)-(15): publish this robot's arrival estimate, hear the swarm's,
// and derive fit3 from P_system.
template <class N>
void NavigationController<N>::update_feasibility(const Observation& o) noexcept {
  if (options_.board == nullptr)
    return;
  core::MotionEstimate self;
  self.position = {o.self.x, o.self.y};
  self.speed = o.self.v;
  self.azimuth = o.self.theta;
  core::MotionEstimate target;
  target.position = {o.goal.x, o.goal.y};
  const std::optional<double> t =
      core::predicted_meeting_time(self, target, navigator_->settings().encoding.safety_radius);
  core::ArrivalEstimate mine;
  mine.robot = options_.robot;
  mine.time_to_target = t.value_or(std::numeric_limits<double>::infinity());
  mine.at_target = o.reached_goal;
  mine.heard_at = o.time;
  options_.board->publish_estimate(mine);
  options_.board->hear_estimates(options_.robot, feasibility_);
  fit3_ = core::feasibility_fitness(feasibility_.p_system(o.time));
}

template <class N>
MotionCommand NavigationController<N>::decide(const Observation& o) {
  // A decision is due every decision_period, and at once when the shield
  // (checked at every control step) no longer allows the held primitive.
  const core::NavigationObservation now = convert(o);
  if (o.time + 1e-9 >= next_decision_ || !navigator_->holds_safe_action(now)) {
    update_feasibility(o);
    const core::XcsMode mode =
        options_.evaluation ? core::XcsMode::kExploit : core::XcsMode::kExplore;
    const core::VelocityCommand c = navigator_->decide(now, mode, fit3_);
    contacts_seen_ = o.contacts;
    command_ = {c.v, c.omega};
    share_rules(o);
    next_decision_ = o.time + navigator_->settings().decision_period;
  }
  return command_;
}

template <class N>
void NavigationController<N>::share_rules(const Observation& o) noexcept {
  if constexpr (kSharesRules) {
    if (options_.board == nullptr || !options_.share_rules || options_.evaluation)
      return;
    // Publish behind the gate (1 + fit1) * fit3: fit1 (eq. 11) from the
    // nearest reading of the decision just taken, fit3 from the leader
    // estimate (eq. 15).
    const double nearest = navigator_->last_situation().nearest_range;
    const double gate =
        (1.0 + core::safety_fitness(nearest, navigator_->settings().encoding.safety_radius)) *
        fit3_;
    auto& buffer = rules_.buffer;
    const std::size_t picked = rules_.sharer.pick(navigator_->learner(), o.time, gate, buffer);
    options_.board->publish(options_.robot, {buffer.data(), picked});
    // Take in what the others published since the last look.
    const std::size_t received = options_.board->read(options_.robot, rules_.cursor, buffer);
    rules_.sharer.take(navigator_->learner(), {buffer.data(), received});
  }
}

template <class N>
void NavigationController<N>::finish_episode(const Observation& last) {
  if (last.reached_goal) {
    const core::XcsMode mode =
        options_.evaluation ? core::XcsMode::kExploit : core::XcsMode::kExplore;
    navigator_->decide(convert(last), mode, fit3_);  // rewards the last decision, trial over
  }
  navigator_->end_episode();
}

template class NavigationController<core::XcsNavigator<4096>>;
template class NavigationController<core::StrengthLcsNavigator<4096>>;
template class NavigationController<core::QLearningNavigator<16384>>;

}  // namespace swarm::sim
