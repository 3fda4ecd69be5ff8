// The paper's fitness functions for swarm robot learning (Shao, Lin and
// Zhang 2013, section 3.2, eqs. 11, 12, 15 and 16), as plain functions.
//
// How this project uses them (the paper does not say where f enters):
// - In the XCS-GD learners, fit2 (a rule's "strength", eq. 12) is the
//   classifier's payoff prediction p_j, the XCS counterpart of an LCS
//   strength; F_i is its accuracy-based fitness.
// - GA parent selection in the action set weighs each classifier by
//   f_j = (1 + fit1) * fit2 * fit3 * F_j (eq. 16). The two per-situation
//   factors (1 + fit1) and fit3 are the same for every classifier of a set,
//   so they act as a gate: the GA does not run while the robot is unsafe
//   (fit1 = -1) or the swarm plan is infeasible (fit3 = 0); within a set,
//   selection is proportional to p_j * F_j (Xcs::set_ga_gate and
//   XcsParameters::integrated_fitness_selection).
// - Rule sharing publishes the rules with the highest f_j.
// - Deletion is XCS's usual vote (numerosity, action-set size, fitness).
// Each use can be switched off to measure its effect.
#pragma once

namespace swarm::core {

// eq. (11): 0 when the nearest obstacle is at distance d >= R (safe), -1
// when it is closer than the safety radius R.
constexpr double safety_fitness(double nearest_obstacle_distance, double safety_radius) noexcept {
  return nearest_obstacle_distance < safety_radius ? -1.0 : 0.0;
}

// eq. (12): fit2 = S_i(t + 1), the rule's strength after this step's
// update (for XCS: its prediction, floored at 0 so that f stays >= 0).
constexpr double strength_fitness(double strength_after_update) noexcept {
  return strength_after_update > 0.0 ? strength_after_update : 0.0;
}

// Threshold of eq. (15).
inline constexpr double kSwarmFeasibilityThreshold = 0.65;

// eq. (15): 1 when the swarm plan is feasible (P_system >= 0.65), else 0.
constexpr double feasibility_fitness(double p_system,
                                     double threshold = kSwarmFeasibilityThreshold) noexcept {
  return p_system >= threshold ? 1.0 : 0.0;
}

// eq. (16): f = (1 + fit1) * fit2 * fit3 * F_i.
constexpr double integrated_fitness(double fit1, double fit2, double fit3,
                                    double classifier_fitness) noexcept {
  return (1.0 + fit1) * fit2 * fit3 * classifier_fitness;
}

}  // namespace swarm::core
