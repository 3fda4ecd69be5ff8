#include "swarm/core/xcs_parameters.hpp"

#include <cmath>
#include <string>

namespace swarm::core {
namespace {

std::string describe(const char* field, const char* rule, double value) {
  return std::string(field) + " must be " + rule + ", got " + std::to_string(value);
}

bool in_closed(double x, double low, double high) {
  return std::isfinite(x) && x >= low && x <= high;
}

}  // namespace

std::optional<std::string> XcsParameters::validate(std::size_t population_capacity,
                                                   std::size_t condition_capacity_bits) const {
  if (population_size == 0 || population_size + 2 > population_capacity)
    return "population_size must be in [1, capacity - 2] = [1, " +
           std::to_string(population_capacity < 2 ? 0 : population_capacity - 2) + "], got " +
           std::to_string(population_size);
  if (!(std::isfinite(beta) && beta > 0.0 && beta <= 1.0))
    return describe("beta", "in (0, 1]", beta);
  if (!(std::isfinite(alpha) && alpha > 0.0 && alpha <= 1.0))
    return describe("alpha", "in (0, 1]", alpha);
  if (!(std::isfinite(epsilon0) && epsilon0 > 0.0))
    return describe("epsilon0", "finite and > 0", epsilon0);
  if (!(std::isfinite(nu) && nu > 0.0))
    return describe("nu", "finite and > 0", nu);
  if (!in_closed(gamma, 0.0, 1.0))
    return describe("gamma", "in [0, 1]", gamma);
  if (!(std::isfinite(theta_ga) && theta_ga >= 0.0))
    return describe("theta_ga", "finite and >= 0", theta_ga);
  if (!in_closed(chi, 0.0, 1.0))
    return describe("chi", "in [0, 1]", chi);
  if (!in_closed(mu, 0.0, 1.0))
    return describe("mu", "in [0, 1]", mu);
  if (!in_closed(delta, 0.0, 1.0))
    return describe("delta", "in [0, 1]", delta);
  if (!in_closed(p_hash, 0.0, 1.0))
    return describe("p_hash", "in [0, 1]", p_hash);
  if (!std::isfinite(p_initial))
    return describe("p_initial", "finite", p_initial);
  if (!(std::isfinite(epsilon_initial) && epsilon_initial >= 0.0))
    return describe("epsilon_initial", "finite and >= 0", epsilon_initial);
  if (!(std::isfinite(fitness_initial) && fitness_initial > 0.0))
    return describe("fitness_initial", "finite and > 0", fitness_initial);
  if (!in_closed(p_explr, 0.0, 1.0))
    return describe("p_explr", "in [0, 1]", p_explr);
  if (!(std::isfinite(tau) && tau > 0.0 && tau <= 1.0))
    return describe("tau", "in (0, 1]", tau);
  if (!(std::isfinite(blx_alpha) && blx_alpha >= 0.0))
    return describe("blx_alpha", "finite and >= 0", blx_alpha);
  if (!std::isfinite(policy_initial_min) || !std::isfinite(policy_initial_max) ||
      policy_initial_min > policy_initial_max)
    return "policy_initial_min/policy_initial_max must be finite with min <= max, got [" +
           std::to_string(policy_initial_min) + ", " + std::to_string(policy_initial_max) + "]";
  if (condition_length == 0 || condition_length > condition_capacity_bits)
    return "condition_length must be in [1, " + std::to_string(condition_capacity_bits) +
           "], got " + std::to_string(condition_length);
  if (number_of_actions < 2 || number_of_actions > kMaxXcsActions)
    return "number_of_actions must be in [2, " + std::to_string(kMaxXcsActions) + "], got " +
           std::to_string(number_of_actions);
  if (theta_mna > number_of_actions)
    return "theta_mna must be in [0, number_of_actions] (0: all actions), got " +
           std::to_string(theta_mna);
  return std::nullopt;
}

}  // namespace swarm::core
