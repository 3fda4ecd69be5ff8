#include "swarm/sim/learning_controllers.hpp"

#include <algorithm>

#include "swarm/core/population_codec.hpp"
#include "swarm/sim/shared_rule_board.hpp"

namespace swarm::sim {

XcsNavigationController::XcsNavigationController(const LearningControllerOptions& options)
    : options_(options), sharer_(options.sharing) {}

XcsNavigationController::~XcsNavigationController() = default;

core::NavigationObservation XcsNavigationController::convert(const Observation& o) const noexcept {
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
  n.contact = o.in_contact || o.contacts != contacts_seen_;
  n.at_goal = o.reached_goal;
  return n;
}

void XcsNavigationController::start_episode(const Observation& first) {
  if (!navigator_) {
    core::NavigatorSettings settings = core::default_navigator_settings();
    settings.max_speed = first.max_speed;
    settings.max_turn_rate = first.max_turn_rate;
    settings.xcs.gradient_descent = options_.gradient_descent;
    settings.xcs.seed = options_.seed;
    navigator_ = std::make_unique<Navigator>(settings);
    if (!options_.initial_population.empty()) {
      // Checked by the caller (check_population_for): a failure leaves the
      // learner empty, and the run reports it through its results.
      (void)core::load_population(navigator_->learner(), options_.initial_population);
    }
  }
  contacts_seen_ = first.contacts;
  sharer_.restart_schedule();
  navigator_->start_episode(convert(first));
  next_decision_ = first.time;
  command_ = {};
}

MotionCommand XcsNavigationController::decide(const Observation& o) {
  // A decision is due every decision_period, and at once when the shield
  // (checked at every control step) no longer allows the held primitive.
  const core::NavigationObservation now = convert(o);
  if (o.time + 1e-9 >= next_decision_ || !navigator_->holds_safe_action(now)) {
    const core::XcsMode mode =
        options_.evaluation ? core::XcsMode::kExploit : core::XcsMode::kExplore;
    const core::VelocityCommand c = navigator_->decide(now, mode);
    contacts_seen_ = o.contacts;
    command_ = {c.v, c.omega};
    share_rules(o);
    next_decision_ = o.time + navigator_->settings().decision_period;
  }
  return command_;
}

void XcsNavigationController::share_rules(const Observation& o) {
  if (options_.rule_board == nullptr || options_.evaluation)
    return;
  // Publish: the gate (1 + fit1) * fit3 with fit3 = 1 (no leader estimate
  // in process yet), fit1 from the nearest reading.
  double nearest = o.sensor != nullptr ? o.sensor->max_range : 2.0;
  for (std::size_t k = 0; k < o.scan.rays; ++k)
    nearest = std::min(nearest, o.scan.distance[k]);
  const double gate =
      1.0 + core::safety_fitness(nearest, navigator_->settings().encoding.safety_radius);
  const std::size_t picked = sharer_.pick(navigator_->learner(), o.time, gate, rule_buffer_);
  options_.rule_board->publish(options_.robot, {rule_buffer_.data(), picked});
  // Take in what the others published since the last look.
  const std::size_t received =
      options_.rule_board->read(options_.robot, board_cursor_, rule_buffer_);
  sharer_.take(navigator_->learner(), {rule_buffer_.data(), received});
}

void XcsNavigationController::finish_episode(const Observation& last) {
  if (last.reached_goal) {
    const core::XcsMode mode =
        options_.evaluation ? core::XcsMode::kExploit : core::XcsMode::kExplore;
    navigator_->decide(convert(last), mode);  // rewards the last decision, trial over
  }
  navigator_->end_episode();
}

}  // namespace swarm::sim
