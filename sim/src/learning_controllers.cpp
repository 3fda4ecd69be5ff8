#include "swarm/sim/learning_controllers.hpp"

#include <algorithm>

namespace swarm::sim {

XcsNavigationController::XcsNavigationController(const LearningControllerOptions& options)
    : options_(options) {}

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
  }
  contacts_seen_ = first.contacts;
  navigator_->start_episode(convert(first));
  next_decision_ = first.time;
  command_ = {};
}

MotionCommand XcsNavigationController::decide(const Observation& o) {
  if (o.time + 1e-9 >= next_decision_) {
    const core::XcsMode mode =
        options_.evaluation ? core::XcsMode::kExploit : core::XcsMode::kExplore;
    const core::VelocityCommand c = navigator_->decide(convert(o), mode);
    contacts_seen_ = o.contacts;
    command_ = {c.v, c.omega};
    next_decision_ = o.time + navigator_->settings().decision_period;
  }
  return command_;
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
