// The parameters of an XCS-GD learner, with the defaults of Butz and Wilson,
// "An algorithmic description of XCS" (2001), and a check that names the
// first bad field.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

namespace swarm::core {

// Largest number of actions an XCS instance supports (one bit each in a
// 64-bit "actions present" mask).
inline constexpr std::size_t kMaxXcsActions = 64;

enum class XcsMode { kExplore, kExploit };

// How an explore step picks its action: uniformly among the actions of the
// match set (Butz and Wilson), or epsilon-greedy with probability p_explr.
enum class ExploreStrategy { kRandom, kEpsilonGreedy };

enum class SelectionKind { kRouletteWheel, kTournament };

enum class CrossoverKind { kOnePoint, kTwoPoint, kUniform };

// Order of the prediction and prediction-error updates in UPDATE SET.
// - kErrorBeforePrediction (default): eps is moved towards |P - p| with the
//   prediction p that was used to act, then p is updated. This is Wilson's
//   1995 order and the one of Butz's reference implementation XCSJava
//   ("in order to be more conservative the prediction error is updated
//   before the prediction"). It does not under-estimate the error: with
//   MAM, prediction-first sets p = P on the first update and hence eps = 0,
//   which makes every fresh classifier look perfectly accurate.
// - kPredictionBeforeError: the literal order of Butz and Wilson's 2001
//   UPDATE SET listing (p first, then eps with the new p).
enum class ErrorUpdateOrder { kErrorBeforePrediction, kPredictionBeforeError };

struct XcsParameters {
  // N: bound on the number of micro-classifiers (sum of numerosities).
  std::size_t population_size = 400;
  double beta = 0.2;       // learning rate
  double alpha = 0.1;      // accuracy fall-off, eq. (8) of the paper
  double epsilon0 = 10.0;  // error threshold: 1% of the maximum reward 1000
  double nu = 5.0;         // accuracy exponent, eq. (8)
  double gamma = 0.71;     // discount, eq. (5)
  double theta_ga = 25.0;  // GA threshold on the average time since the last GA
  double chi = 0.8;        // crossover probability
  double mu = 0.04;        // mutation probability per position (and for the action)
  std::uint32_t theta_del =
      20;              // experience a classifier needs before its fitness counts in deletion
  double delta = 0.1;  // fraction of the mean fitness below which the deletion vote grows
  std::uint32_t theta_sub = 20;   // experience a classifier needs to subsume
  double p_hash = 0.33;           // P#: probability of '#' at each position in covering
  double p_initial = 10.0;        // p_I
  double epsilon_initial = 0.0;   // epsilon_I
  double fitness_initial = 0.01;  // F_I
  double p_explr = 0.5;           // exploration probability of the epsilon-greedy strategy
  // theta_mna: minimal number of actions in [M]; 0 means "the number of actions".
  std::size_t theta_mna = 0;
  bool do_ga_subsumption = true;
  bool do_action_set_subsumption = true;
  SelectionKind selection = SelectionKind::kRouletteWheel;
  double tau = 0.4;  // tournament size as a fraction of the action set's numerosity
  CrossoverKind crossover = CrossoverKind::kTwoPoint;
  // XCS-GD (Butz, Goldberg and Lanzi 2005): scale the prediction update by F_j / sum F over [A].
  bool gradient_descent = true;
  // MAM (moyenne adaptive modifiee): 1/exp instead of beta while exp < 1/beta.
  bool mam = true;
  // Multistep exploit steps also update predictions, errors, fitness and
  // action-set sizes of [A]-1 (and of [A] on the last step), without GA and
  // without advancing time, as Butz's XCSJava does. Off by default (Butz and
  // Wilson 2001: exploit trials only measure). Single-step reward() never
  // learns in exploit.
  bool learn_in_exploit = false;
  ErrorUpdateOrder error_update_order = ErrorUpdateOrder::kErrorBeforePrediction;
  ExploreStrategy explore_strategy = ExploreStrategy::kRandom;
  // Paper eq. (16) in GA selection (swarm_fitness.hpp): parents are chosen
  // in proportion to fit2 * F_j = max(p_j, 0) * F_j instead of F_j
  // (roulette), or by the highest max(p_j, 0) * F_j / num_j (tournament).
  // The per-situation factors (1 + fit1) * fit3 gate the GA through
  // Xcs::set_ga_gate.
  bool integrated_fitness_selection = false;
  // Paper section 3.1: BLX-alpha range extension of the policy-parameter crossover.
  double blx_alpha = 0.5;
  // Covering draws each policy parameter uniformly in [policy_initial_min, policy_initial_max].
  double policy_initial_min = 0.0;
  double policy_initial_max = 0.0;
  std::size_t condition_length = 6;
  std::size_t number_of_actions = 2;
  std::uint64_t seed = 1;

  std::size_t effective_theta_mna() const noexcept {
    return theta_mna == 0 ? number_of_actions : theta_mna;
  }

  // nullopt when every field is in range; otherwise a message that starts
  // with the name of the first bad field. `population_capacity` and
  // `condition_capacity_bits` are the instance's compile-time bounds.
  std::optional<std::string> validate(std::size_t population_capacity,
                                      std::size_t condition_capacity_bits) const;
};

}  // namespace swarm::core
