// Unit tests of the XCS-GD engine's operators on hand-made populations:
// parameters, covering, MAM and fitness updates, gradient descent,
// subsumption, deletion vote, GA operators, invariants and determinism.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "swarm/core/policy_crossover.hpp"
#include "swarm/core/random.hpp"
#include "swarm/core/ternary.hpp"
#include "swarm/core/ternary_condition_store.hpp"
#include "swarm/core/xcs.hpp"
#include "swarm/core/xcs_parameters.hpp"

namespace swarm::core {
namespace {

using Xcs6 = TernaryXcs<1, 512>;
using Condition1 = TernaryCondition<1>;
using Input1 = BitString<1>;
using Store1 = TernaryConditionStore<1, 512>;

Condition1 condition(const char* text) {
  return *Condition1::parse(text);
}
Input1 input(const char* text) {
  return *Input1::parse(text);
}

XcsParameters quiet_parameters() {
  // No GA and no subsumption unless a test asks for them.
  XcsParameters p;
  p.population_size = 400;
  p.condition_length = 6;
  p.number_of_actions = 2;
  p.theta_ga = 1e12;
  p.do_action_set_subsumption = false;
  p.do_ga_subsumption = false;
  p.gradient_descent = false;
  return p;
}

std::unique_ptr<Xcs6> make(const XcsParameters& p) {
  EXPECT_EQ(Xcs6::validate(p), std::nullopt);
  return std::make_unique<Xcs6>(p);
}

Xcs6::Init classifier(const char* text, int action, double prediction, double error, double fitness,
                      std::uint32_t numerosity, std::uint32_t experience) {
  Xcs6::Init init;
  init.condition = condition(text);
  init.action = action;
  init.prediction = prediction;
  init.error = error;
  init.fitness = fitness;
  init.numerosity = numerosity;
  init.experience = experience;
  return init;
}

// Explore decisions until the random action is `wanted` (no learning happens
// without a reward), so that tests can pick the action set.
void decide_until(Xcs6& xcs, const Input1& in, int wanted) {
  for (int tries = 0; tries < 200; ++tries) {
    if (xcs.decide(in, XcsMode::kExplore) == wanted)
      return;
  }
  FAIL() << "action " << wanted << " never chosen";
}

std::uint64_t numerosity_sum(const Xcs6& xcs) {
  std::uint64_t sum = 0;
  xcs.for_each_classifier([&](std::uint32_t, const Xcs6::View& v) { sum += v.numerosity; });
  return sum;
}

// ---- Parameters -------------------------------------------------------

TEST(XcsParameters, DefaultsAreButzAndWilsons) {
  const XcsParameters p;
  EXPECT_DOUBLE_EQ(p.beta, 0.2);
  EXPECT_DOUBLE_EQ(p.alpha, 0.1);
  EXPECT_DOUBLE_EQ(p.epsilon0, 10.0);
  EXPECT_DOUBLE_EQ(p.nu, 5.0);
  EXPECT_DOUBLE_EQ(p.gamma, 0.71);
  EXPECT_DOUBLE_EQ(p.theta_ga, 25.0);
  EXPECT_DOUBLE_EQ(p.chi, 0.8);
  EXPECT_DOUBLE_EQ(p.mu, 0.04);
  EXPECT_EQ(p.theta_del, 20U);
  EXPECT_DOUBLE_EQ(p.delta, 0.1);
  EXPECT_EQ(p.theta_sub, 20U);
  EXPECT_DOUBLE_EQ(p.p_hash, 0.33);
  EXPECT_DOUBLE_EQ(p.p_initial, 10.0);
  EXPECT_DOUBLE_EQ(p.epsilon_initial, 0.0);
  EXPECT_DOUBLE_EQ(p.fitness_initial, 0.01);
  EXPECT_DOUBLE_EQ(p.tau, 0.4);
  EXPECT_TRUE(p.gradient_descent);
  EXPECT_TRUE(p.mam);
  EXPECT_FALSE(p.learn_in_exploit);
  EXPECT_EQ(p.effective_theta_mna(), p.number_of_actions);
  EXPECT_EQ(Xcs6::validate(p), std::nullopt);
}

TEST(XcsParameters, ValidateNamesTheBadField) {
  struct Case {
    const char* field;
    void (*spoil)(XcsParameters&);
  };
  const Case cases[] = {
      {"population_size", [](XcsParameters& p) { p.population_size = 0; }},
      {"population_size", [](XcsParameters& p) { p.population_size = 511; }},
      {"beta", [](XcsParameters& p) { p.beta = 0.0; }},
      {"beta", [](XcsParameters& p) { p.beta = 1.5; }},
      {"alpha", [](XcsParameters& p) { p.alpha = -0.1; }},
      {"epsilon0", [](XcsParameters& p) { p.epsilon0 = 0.0; }},
      {"nu", [](XcsParameters& p) { p.nu = std::nan(""); }},
      {"gamma", [](XcsParameters& p) { p.gamma = 1.01; }},
      {"theta_ga", [](XcsParameters& p) { p.theta_ga = -1.0; }},
      {"chi", [](XcsParameters& p) { p.chi = 2.0; }},
      {"mu", [](XcsParameters& p) { p.mu = -0.5; }},
      {"delta", [](XcsParameters& p) { p.delta = 1.5; }},
      {"p_hash", [](XcsParameters& p) { p.p_hash = 1.2; }},
      {"p_initial",
       [](XcsParameters& p) { p.p_initial = std::numeric_limits<double>::infinity(); }},
      {"epsilon_initial", [](XcsParameters& p) { p.epsilon_initial = -1.0; }},
      {"fitness_initial", [](XcsParameters& p) { p.fitness_initial = 0.0; }},
      {"p_explr", [](XcsParameters& p) { p.p_explr = 1.1; }},
      {"tau", [](XcsParameters& p) { p.tau = 0.0; }},
      {"blx_alpha", [](XcsParameters& p) { p.blx_alpha = -0.1; }},
      {"policy_initial_min", [](XcsParameters& p) { p.policy_initial_min = 2.0; }},
      {"condition_length", [](XcsParameters& p) { p.condition_length = 0; }},
      {"condition_length", [](XcsParameters& p) { p.condition_length = 65; }},
      {"number_of_actions", [](XcsParameters& p) { p.number_of_actions = 1; }},
      {"number_of_actions", [](XcsParameters& p) { p.number_of_actions = 65; }},
      {"theta_mna", [](XcsParameters& p) { p.theta_mna = 3; }},
  };
  for (const Case& c : cases) {
    XcsParameters p;
    c.spoil(p);
    const auto error = Xcs6::validate(p);
    ASSERT_TRUE(error.has_value()) << c.field;
    EXPECT_EQ(error->rfind(c.field, 0), 0U) << *error;
  }
}

// ---- Covering -----------------------------------------------------------

TEST(XcsCovering, OneSpecificClassifierPerMissingAction) {
  XcsParameters p = quiet_parameters();
  p.p_hash = 0.0;
  p.number_of_actions = 4;
  auto xcs = make(p);
  const Input1 in = input("101100");
  xcs->decide(in, XcsMode::kExploit);
  EXPECT_EQ(xcs->counters().coverings, 4U);
  ASSERT_EQ(xcs->match_set().size(), 4U);
  std::set<int> actions;
  for (const std::uint32_t slot : xcs->match_set()) {
    const auto v = xcs->classifier(slot);
    EXPECT_EQ(v.condition, condition("101100"));
    EXPECT_DOUBLE_EQ(v.prediction, p.p_initial);
    EXPECT_DOUBLE_EQ(v.error, p.epsilon_initial);
    EXPECT_DOUBLE_EQ(v.fitness, p.fitness_initial);
    EXPECT_EQ(v.numerosity, 1U);
    EXPECT_EQ(v.experience, 0U);
    actions.insert(v.action);
  }
  EXPECT_EQ(actions, (std::set<int>{0, 1, 2, 3}));
  // Matching again covers nothing.
  xcs->decide(in, XcsMode::kExploit);
  EXPECT_EQ(xcs->counters().coverings, 4U);
}

TEST(XcsCovering, OnlyMissingActionsAndThetaMna) {
  XcsParameters p = quiet_parameters();
  p.p_hash = 1.0;
  auto xcs = make(p);
  xcs->add_classifier(classifier("1#####", 0, 500, 0, 0.5, 1, 0));
  xcs->decide(input("110000"), XcsMode::kExploit);
  EXPECT_EQ(xcs->counters().coverings, 1U);
  const auto covering = xcs->classifier(1);
  EXPECT_EQ(covering.action, 1);
  EXPECT_EQ(covering.condition, Condition1::all_dont_care());

  XcsParameters one = quiet_parameters();
  one.theta_mna = 1;
  auto single = make(one);
  single->decide(input("110000"), XcsMode::kExploit);
  EXPECT_EQ(single->counters().coverings, 1U);
}

TEST(XcsCovering, DontCareShareFollowsPHash) {
  XcsParameters p = quiet_parameters();
  p.condition_length = 20;
  p.population_size = 500;
  p.p_hash = 0.33;
  auto xcs = make(p);
  Random rng(5);
  for (int i = 0; i < 100; ++i) {
    Input1 in;
    in.words[0] = rng() & ((1U << 20U) - 1U);
    xcs->decide(in, XcsMode::kExploit);
  }
  std::size_t specified = 0;
  std::size_t total = 0;
  xcs->for_each_classifier([&](std::uint32_t, const Xcs6::View& v) {
    EXPECT_TRUE(v.condition.is_canonical(20));
    specified += v.condition.specificity();
    total += 20;
  });
  ASSERT_GT(total, 1000U);
  const double dont_care_share = 1.0 - static_cast<double>(specified) / static_cast<double>(total);
  EXPECT_NEAR(dont_care_share, 0.33, 0.04);
}

// ---- Updates: MAM, fitness, gradient ----------------------------------

TEST(XcsUpdate, MamValuesByHandErrorBeforePrediction) {
  auto xcs = make(quiet_parameters());
  xcs->add_classifier(classifier("######", 0, 10, 0, 0.01, 1, 0));
  xcs->add_classifier(classifier("######", 1, 10, 0, 0.01, 1, 0));
  const Input1 in = input("000111");
  decide_until(*xcs, in, 0);
  xcs->reward(1000);
  auto v = xcs->classifier(0);
  EXPECT_EQ(v.experience, 1U);
  EXPECT_DOUBLE_EQ(v.error, 990.0);  // |1000 - 10| with the old prediction
  EXPECT_DOUBLE_EQ(v.prediction, 1000.0);
  EXPECT_DOUBLE_EQ(v.action_set_size, 1.0);
  EXPECT_DOUBLE_EQ(v.fitness, 0.01 + 0.2 * (1.0 - 0.01));  // alone: kappa' = 1
  decide_until(*xcs, in, 0);
  xcs->reward(0);
  v = xcs->classifier(0);
  EXPECT_EQ(v.experience, 2U);
  EXPECT_DOUBLE_EQ(v.error, 990.0 + 0.5 * (1000.0 - 990.0));
  EXPECT_DOUBLE_EQ(v.prediction, 500.0);
  EXPECT_DOUBLE_EQ(v.fitness, 0.208 + 0.2 * (1.0 - 0.208));
  // The other action's classifier was never in [A].
  EXPECT_EQ(xcs->classifier(1).experience, 0U);
}

TEST(XcsUpdate, MamValuesByHandPredictionBeforeError) {
  XcsParameters p = quiet_parameters();
  p.error_update_order = ErrorUpdateOrder::kPredictionBeforeError;
  auto xcs = make(p);
  xcs->add_classifier(classifier("######", 0, 10, 0, 0.01, 1, 0));
  xcs->add_classifier(classifier("######", 1, 10, 0, 0.01, 1, 0));
  decide_until(*xcs, input("000111"), 0);
  xcs->reward(1000);
  const auto v = xcs->classifier(0);
  EXPECT_DOUBLE_EQ(v.prediction, 1000.0);
  EXPECT_DOUBLE_EQ(v.error, 0.0);  // |1000 - 1000| with the new prediction
}

// Two experienced classifiers in [A]: beta updates, relative accuracy.
struct TwoClassifierSet {
  double prediction_accurate;
  double prediction_inaccurate;
  double fitness_accurate;
  double fitness_inaccurate;
  double error_inaccurate;
  double action_set_size;
};

TwoClassifierSet run_two_classifier_set(bool gradient) {
  XcsParameters p = quiet_parameters();
  p.gradient_descent = gradient;
  auto xcs = make(p);
  xcs->add_classifier(classifier("######", 0, 1000, 0, 0.5, 2, 100));
  xcs->add_classifier(classifier("1#####", 0, 500, 500, 0.5, 1, 100));
  xcs->add_classifier(classifier("######", 1, 0, 0, 0.5, 1, 100));
  decide_until(*xcs, input("100000"), 0);
  xcs->reward(1000);
  const auto a = xcs->classifier(0);
  const auto b = xcs->classifier(1);
  return {a.prediction, b.prediction, a.fitness, b.fitness, b.error, a.action_set_size};
}

TEST(XcsUpdate, FitnessFromRelativeAccuracyWeightedByNumerosity) {
  const auto r = run_two_classifier_set(false);
  EXPECT_DOUBLE_EQ(r.prediction_accurate, 1000.0);
  EXPECT_DOUBLE_EQ(r.prediction_inaccurate, 500.0 + 0.2 * 500.0);
  EXPECT_DOUBLE_EQ(r.error_inaccurate, 500.0);  // eq. (7): 500 + 0.2 * (500 - 500)
  const double kappa_inaccurate = 0.1 * std::pow(10.0 / 500.0, 5.0);  // eq. (8)
  const double sum = 2.0 * 1.0 + 1.0 * kappa_inaccurate;              // eq. (9)
  EXPECT_NEAR(r.fitness_accurate, 0.5 + 0.2 * (2.0 / sum - 0.5), 1e-12);
  EXPECT_NEAR(r.fitness_inaccurate, 0.5 + 0.2 * (kappa_inaccurate / sum - 0.5), 1e-12);
  EXPECT_DOUBLE_EQ(r.action_set_size, 1.0 + 0.2 * (3.0 - 1.0));
}

TEST(XcsUpdate, GradientScalesThePredictionUpdateByRelativeFitness) {
  const auto plain = run_two_classifier_set(false);
  const auto gradient = run_two_classifier_set(true);
  // p += beta * (P - p) * F_j / sum F over [A]; F_j / sum F = 0.5 / 1.0.
  EXPECT_DOUBLE_EQ(plain.prediction_inaccurate, 600.0);
  EXPECT_DOUBLE_EQ(gradient.prediction_inaccurate, 500.0 + 0.2 * 500.0 * 0.5);
  // The error and the fitness use the ungraded rate.
  EXPECT_DOUBLE_EQ(gradient.error_inaccurate, plain.error_inaccurate);
  EXPECT_DOUBLE_EQ(gradient.fitness_inaccurate, plain.fitness_inaccurate);
}

TEST(XcsUpdate, ExploitDoesNotLearn) {
  auto xcs = make(quiet_parameters());
  xcs->add_classifier(classifier("######", 0, 10, 0, 0.01, 1, 0));
  xcs->add_classifier(classifier("######", 1, 10, 0, 0.01, 1, 0));
  xcs->decide(input("000111"), XcsMode::kExploit);
  xcs->reward(1000);
  EXPECT_EQ(xcs->classifier(0).experience, 0U);
  EXPECT_EQ(xcs->classifier(1).experience, 0U);
  EXPECT_EQ(xcs->time(), 0U);
}

TEST(XcsUpdate, PredictionArrayIsFitnessWeighted) {
  auto xcs = make(quiet_parameters());
  xcs->add_classifier(classifier("######", 0, 1000, 0, 0.3, 1, 0));
  xcs->add_classifier(classifier("1#####", 0, 0, 0, 0.1, 1, 0));
  xcs->add_classifier(classifier("0#####", 0, 0, 0, 0.9, 1, 0));  // does not match
  xcs->add_classifier(classifier("######", 1, 200, 0, 0.2, 1, 0));
  const int best = xcs->decide(input("100000"), XcsMode::kExploit);
  EXPECT_DOUBLE_EQ(xcs->prediction_array(0), (1000 * 0.3 + 0 * 0.1) / 0.4);  // eq. (4)
  EXPECT_DOUBLE_EQ(xcs->prediction_array(1), 200.0);
  EXPECT_EQ(best, 0);
}

// ---- Multistep ----------------------------------------------------------

TEST(XcsMultistep, PreviousActionSetGetsDiscountedMaxPrediction) {
  XcsParameters p = quiet_parameters();
  p.condition_length = 2;
  p.explore_strategy = ExploreStrategy::kEpsilonGreedy;
  p.p_explr = 0.0;  // explore mode, but greedy: the test knows the actions
  auto xcs = make(p);
  xcs->add_classifier(classifier("01", 0, 100, 0, 1, 1, 100));
  xcs->add_classifier(classifier("01", 1, 0, 0, 1, 1, 100));
  xcs->add_classifier(classifier("10", 0, 1000, 0, 1, 1, 100));
  xcs->add_classifier(classifier("10", 1, 0, 0, 1, 1, 100));
  ASSERT_EQ(xcs->decide(input("01"), XcsMode::kExplore), 0);
  xcs->reinforce(0.0, false);
  ASSERT_EQ(xcs->previous_action_set().size(), 1U);
  ASSERT_EQ(xcs->decide(input("10"), XcsMode::kExplore), 0);
  // P = r(-1) + gamma * max PA = 0 + 0.71 * 1000 (eq. 5)
  EXPECT_DOUBLE_EQ(xcs->classifier(0).prediction, 100.0 + 0.2 * (710.0 - 100.0));
  EXPECT_EQ(xcs->classifier(2).experience, 100U);
  xcs->reinforce(1000.0, true);
  EXPECT_EQ(xcs->classifier(2).experience, 101U);
  EXPECT_DOUBLE_EQ(xcs->classifier(2).prediction, 1000.0);
  EXPECT_TRUE(xcs->previous_action_set().empty());
  EXPECT_EQ(xcs->classifier(0).experience, 101U);
}

TEST(XcsMultistep, ExploitTrialsLearnWithoutGaWhenAsked) {
  for (const bool learn : {false, true}) {
    XcsParameters p = quiet_parameters();
    p.condition_length = 2;
    p.theta_ga = 0.0;  // an explore step would run the GA
    p.learn_in_exploit = learn;
    auto xcs = make(p);
    xcs->add_classifier(classifier("01", 0, 100, 0, 1, 1, 100));
    xcs->add_classifier(classifier("01", 1, 0, 0, 1, 1, 100));
    xcs->add_classifier(classifier("10", 0, 1000, 0, 1, 1, 100));
    xcs->add_classifier(classifier("10", 1, 0, 0, 1, 1, 100));
    ASSERT_EQ(xcs->decide(input("01"), XcsMode::kExploit), 0);
    xcs->reinforce(0.0, false);
    EXPECT_EQ(xcs->previous_action_set().size(), learn ? 1U : 0U);
    ASSERT_EQ(xcs->decide(input("10"), XcsMode::kExploit), 0);
    xcs->reinforce(1000.0, true);
    if (learn) {
      // [A]-1 gets r(-1) + gamma * max PA (eq. 5), [A] gets the final reward.
      EXPECT_DOUBLE_EQ(xcs->classifier(0).prediction, 100.0 + 0.2 * (710.0 - 100.0));
      EXPECT_EQ(xcs->classifier(0).experience, 101U);
      EXPECT_EQ(xcs->classifier(2).experience, 101U);
    } else {
      EXPECT_DOUBLE_EQ(xcs->classifier(0).prediction, 100.0);
      EXPECT_EQ(xcs->classifier(0).experience, 100U);
      EXPECT_EQ(xcs->classifier(2).experience, 100U);
    }
    EXPECT_EQ(xcs->classifier(1).experience, 100U);  // not in [A]
    EXPECT_EQ(xcs->counters().ga_runs, 0U);          // never a GA in exploit
    EXPECT_EQ(xcs->time(), 0U);                      // exploit steps do not advance time
    EXPECT_TRUE(xcs->previous_action_set().empty());
  }
}

TEST(XcsMultistep, EndTrialDropsThePendingSet) {
  XcsParameters p = quiet_parameters();
  p.condition_length = 2;
  auto xcs = make(p);
  xcs->decide(input("01"), XcsMode::kExplore);
  xcs->reinforce(0.0, false);
  EXPECT_FALSE(xcs->previous_action_set().empty());
  xcs->end_trial();
  EXPECT_TRUE(xcs->previous_action_set().empty());
}

// ---- Subsumption --------------------------------------------------------

TEST(XcsSubsumption, ActionSetSubsumptionAbsorbsMoreSpecificClassifiers) {
  XcsParameters p = quiet_parameters();
  p.do_action_set_subsumption = true;
  auto xcs = make(p);
  xcs->add_classifier(classifier("1#####", 0, 1000, 0, 0.5, 2, 100));  // subsumer
  xcs->add_classifier(classifier("11####", 0, 1000, 0, 0.2, 3, 5));
  xcs->add_classifier(classifier("111###", 0, 1000, 0, 0.1, 1, 50));
  xcs->add_classifier(classifier("0#####", 0, 1000, 0, 0.1, 1, 50));  // not in [A]
  xcs->add_classifier(classifier("######", 1, 0, 0, 0.1, 1, 50));
  const auto micro_before = xcs->counters().micro_classifiers;
  decide_until(*xcs, input("111000"), 0);
  xcs->reward(1000);
  const auto counters = xcs->counters();
  EXPECT_EQ(counters.subsumptions, 4U);
  EXPECT_EQ(counters.micro_classifiers, micro_before);
  EXPECT_EQ(numerosity_sum(*xcs), micro_before);
  std::set<std::string> conditions;
  xcs->for_each_classifier([&](std::uint32_t, const Xcs6::View& v) {
    conditions.insert(v.condition.to_string(6));
    if (v.condition == condition("1#####")) {
      EXPECT_EQ(v.numerosity, 6U);
    }
  });
  EXPECT_EQ(conditions, (std::set<std::string>{"1#####", "0#####", "######"}));
  EXPECT_EQ(counters.macro_classifiers, 3U);
}

TEST(XcsSubsumption, InexperiencedOrInaccurateClassifiersDoNotSubsume) {
  XcsParameters p = quiet_parameters();
  p.do_action_set_subsumption = true;
  auto xcs = make(p);
  xcs->add_classifier(
      classifier("1#####", 0, 1000, 0, 0.5, 1, 19));  // 20 after the update: not > theta_sub
  xcs->add_classifier(classifier("#1####", 0, 1000, 50, 0.5, 1, 99));  // eps >= eps0
  xcs->add_classifier(classifier("11####", 0, 1000, 0, 0.2, 1, 5));
  xcs->add_classifier(classifier("######", 1, 0, 0, 0.1, 1, 50));
  decide_until(*xcs, input("110000"), 0);
  xcs->reward(1000);
  EXPECT_EQ(xcs->counters().subsumptions, 0U);
  EXPECT_EQ(xcs->counters().macro_classifiers, 4U);
}

TEST(XcsSubsumption, GaSubsumptionAbsorbsMoreSpecificOffspring) {
  // [A] = {1##### accurate and experienced, 11#### young}. With mu = 0 every
  // child is 1##### (identical: inserted into it) or 11#### (subsumed by
  // 1##### when that is a parent, else identical to 11####): no new
  // macroclassifier ever appears and the micro count grows by 2 per GA.
  XcsParameters p = quiet_parameters();
  p.theta_ga = 0.0;
  p.chi = 1.0;
  p.mu = 0.0;
  p.do_ga_subsumption = true;
  auto xcs = make(p);
  xcs->add_classifier(classifier("1#####", 0, 1000, 0, 0.5, 1, 100));
  xcs->add_classifier(classifier("11####", 0, 1000, 0, 0.5, 1, 0));
  xcs->add_classifier(classifier("######", 1, 0, 0, 0.5, 1, 100));
  for (int round = 0; round < 10; ++round) {
    decide_until(*xcs, input("110000"), 0);
    xcs->reward(1000);
    const auto counters = xcs->counters();
    ASSERT_EQ(counters.macro_classifiers, 3U);
    ASSERT_EQ(counters.micro_classifiers, 3U + 2U * counters.ga_runs);
    ASSERT_EQ(numerosity_sum(*xcs), counters.micro_classifiers);
  }
  EXPECT_EQ(xcs->counters().ga_runs, 10U);
  EXPECT_GT(xcs->counters().subsumptions, 0U);
}

// ---- Deletion -----------------------------------------------------------

TEST(XcsDeletion, VoteIsButzAndWilsons) {
  auto xcs = make(quiet_parameters());
  auto young = classifier("######", 0, 0, 0, 0.001, 2, 5);
  young.action_set_size = 10;
  auto weak = classifier("######", 0, 0, 0, 0.001, 1, 100);
  weak.action_set_size = 10;
  auto fit = classifier("######", 0, 0, 0, 0.5, 1, 100);
  fit.action_set_size = 5;
  const auto a = xcs->add_classifier(young);
  const auto b = xcs->add_classifier(weak);
  const auto c = xcs->add_classifier(fit);
  const double average_fitness = 0.2;
  EXPECT_DOUBLE_EQ(xcs->deletion_vote(a, average_fitness), 20.0);  // exp <= theta_del
  EXPECT_DOUBLE_EQ(xcs->deletion_vote(b, average_fitness), 10.0 * 0.2 / 0.001);
  EXPECT_DOUBLE_EQ(xcs->deletion_vote(c, average_fitness), 5.0);  // F/num >= delta * avF
}

TEST(XcsDeletion, RemovesMicroClassifiersFromTheHighestVote) {
  XcsParameters p = quiet_parameters();
  p.population_size = 4;
  auto xcs = make(p);
  auto big = classifier("######", 0, 0, 0, 0.5, 3, 0);
  big.action_set_size = 1e12;
  auto small = classifier("1#####", 1, 0, 0, 0.5, 1, 0);
  small.action_set_size = 1e-12;
  const auto big_slot = xcs->add_classifier(big);
  xcs->add_classifier(small);
  xcs->add_classifier(small);
  EXPECT_EQ(xcs->counters().micro_classifiers, 5U);
  xcs->delete_from_population();
  EXPECT_EQ(xcs->counters().micro_classifiers, 4U);
  EXPECT_EQ(xcs->counters().deletions, 1U);
  EXPECT_EQ(xcs->classifier(big_slot).numerosity, 2U);
  EXPECT_EQ(numerosity_sum(*xcs), 4U);
  // Within the bound: nothing happens.
  xcs->delete_from_population();
  EXPECT_EQ(xcs->counters().deletions, 1U);
}

TEST(XcsDeletion, LastMicroClassifierRemovesTheMacroclassifier) {
  XcsParameters p = quiet_parameters();
  p.population_size = 2;
  auto xcs = make(p);
  auto doomed = classifier("0#####", 0, 0, 0, 0.5, 1, 0);
  doomed.action_set_size = 1e12;
  auto keep = classifier("1#####", 1, 0, 0, 0.5, 1, 0);
  keep.action_set_size = 1e-12;
  xcs->add_classifier(keep);
  xcs->add_classifier(doomed);
  xcs->add_classifier(keep);
  xcs->delete_from_population();
  EXPECT_EQ(xcs->counters().macro_classifiers, 2U);
  xcs->for_each_classifier(
      [&](std::uint32_t, const Xcs6::View& v) { EXPECT_EQ(v.condition, condition("1#####")); });
  // The hole is compacted away at the next step.
  xcs->decide(input("111111"), XcsMode::kExploit);
  EXPECT_EQ(xcs->slot_count(), xcs->counters().macro_classifiers);
}

// ---- GA operators -------------------------------------------------------

Condition1 random_matching_condition(const Input1& in, std::size_t length, Random& rng) {
  return Store1::cover(in, length, 0.5, rng);
}

TEST(XcsGeneticOperators, NicheMutationKeepsMatchingAndCanonical) {
  Random rng(11);
  for (int trial = 0; trial < 2000; ++trial) {
    Input1 in;
    in.words[0] = rng() & ((std::uint64_t{1} << 37U) - 1U);
    Condition1 c = random_matching_condition(in, 37, rng);
    const Condition1 before = c;
    Store1::mutate_niche(c, in, 37, 0.3, rng);
    ASSERT_TRUE(c.matches(in));
    ASSERT_TRUE(c.is_canonical(37));
    Store1::mutate_niche(c, in, 37, 0.0, rng);
    if (trial == 0) {
      EXPECT_NE(c, before);  // mu = 0.3 over 37 positions changes something
    }
  }
  // mu = 1 flips every position: '#' <-> the input's bit.
  Condition1 c = condition("1#0#");
  Store1::mutate_niche(c, input("1001"), 4, 1.0, rng);
  EXPECT_EQ(c, condition("#0#1"));
}

TEST(XcsGeneticOperators, CrossoverExchangesPositionsAndKeepsMatching) {
  Random rng(12);
  for (const CrossoverKind kind :
       {CrossoverKind::kOnePoint, CrossoverKind::kTwoPoint, CrossoverKind::kUniform}) {
    for (int trial = 0; trial < 1000; ++trial) {
      Input1 in;
      in.words[0] = rng() & ((std::uint64_t{1} << 20U) - 1U);
      const Condition1 a = random_matching_condition(in, 20, rng);
      const Condition1 b = random_matching_condition(in, 20, rng);
      Condition1 x = a;
      Condition1 y = b;
      Store1::crossover(x, y, kind, 20, rng);
      ASSERT_TRUE(x.matches(in) && y.matches(in));
      ASSERT_TRUE(x.is_canonical(20) && y.is_canonical(20));
      for (std::size_t i = 0; i < 20; ++i) {
        const bool kept = x.at(i) == a.at(i) && y.at(i) == b.at(i);
        const bool swapped = x.at(i) == b.at(i) && y.at(i) == a.at(i);
        ASSERT_TRUE(kept || swapped);
      }
    }
  }
}

TEST(XcsGeneticOperators, CrossoverMasksHaveTheirShape) {
  Random rng(13);
  const std::uint64_t inside = (std::uint64_t{1} << 11U) - 1U;
  for (int trial = 0; trial < 1000; ++trial) {
    // One-point: [x, 11) with 1 <= x < 11.
    const auto one = Store1::crossover_mask(CrossoverKind::kOnePoint, 11, rng)[0];
    ASSERT_NE(one, 0U);
    const int x = std::countr_zero(one);
    ASSERT_GE(x, 1);
    ASSERT_EQ(one, inside & ~((std::uint64_t{1} << static_cast<unsigned>(x)) - 1U));
    // Two-point: one contiguous run [x, y) inside the condition, possibly empty.
    const auto two = Store1::crossover_mask(CrossoverKind::kTwoPoint, 11, rng)[0];
    ASSERT_EQ(two & ~inside, 0U);
    if (two != 0) {
      const std::uint64_t run = two >> static_cast<unsigned>(std::countr_zero(two));
      ASSERT_EQ(run & (run + 1U), 0U);
    }
    const auto uniform = Store1::crossover_mask(CrossoverKind::kUniform, 11, rng)[0];
    ASSERT_EQ(uniform & ~inside, 0U);
  }
}

TEST(XcsGeneticOperators, TwoWordConditionsCrossAndMutate) {
  using Store2 = TernaryConditionStore<2, 16>;
  Random rng(14);
  BitString<2> in;
  in.words[0] = rng();
  in.words[1] = rng() & 0xffU;
  for (int trial = 0; trial < 500; ++trial) {
    auto a = Store2::cover(in, 72, 0.5, rng);
    auto b = Store2::cover(in, 72, 0.5, rng);
    Store2::crossover(a, b, CrossoverKind::kTwoPoint, 72, rng);
    Store2::mutate_niche(a, in, 72, 0.2, rng);
    ASSERT_TRUE(a.matches(in) && b.matches(in));
    ASSERT_TRUE(a.is_canonical(72) && b.is_canonical(72));
  }
}

TEST(BlxAlphaCrossover, ChildrenLieInTheExtendedInterval) {
  Random rng(15);
  Eigen::Vector2d p1(0.0, 4.0);
  Eigen::Vector2d p2(10.0, 1.0);
  double low0 = 1e9;
  double high0 = -1e9;
  for (int i = 0; i < 5000; ++i) {
    const Eigen::Vector2d c = blx_alpha_crossover<2>(p1, p2, 0.5, rng);
    ASSERT_GE(c[0], 0.0 - 5.0);
    ASSERT_LT(c[0], 10.0 + 5.0);
    ASSERT_GE(c[1], 1.0 - 1.5);
    ASSERT_LT(c[1], 4.0 + 1.5);
    low0 = std::min(low0, c[0]);
    high0 = std::max(high0, c[0]);
  }
  EXPECT_LT(low0, -4.0);  // the range really is extended on both sides
  EXPECT_GT(high0, 14.0);
  const Eigen::Vector2d same = blx_alpha_crossover<2>(p1, p1, 0.5, rng);
  EXPECT_EQ(same, p1);
}

TEST(XcsPolicy, GaCrossoverRecombinesPolicyParametersWithBlx) {
  using PolicyXcs = TernaryXcs<1, 512, 2>;
  XcsParameters p = quiet_parameters();
  p.theta_ga = 0.0;
  p.chi = 1.0;
  p.mu = 0.0;
  p.crossover = CrossoverKind::kUniform;
  auto xcs = std::make_unique<PolicyXcs>(p);
  PolicyXcs::Init a;
  a.condition = condition("1#0###");
  a.fitness = 0.5;
  a.policy = Eigen::Vector2d(0.0, 0.0);
  PolicyXcs::Init b = a;
  b.condition = condition("##0#1#");
  b.policy = Eigen::Vector2d(1.0, 1.0);
  PolicyXcs::Init other = a;
  other.action = 1;
  other.condition = Condition1::all_dont_care();
  xcs->add_classifier(a);
  xcs->add_classifier(b);
  xcs->add_classifier(other);
  // GA rounds until the first offspring differ from both parents; their
  // parents were a and b, whose BLX range is [-0.5, 1.5] per component.
  std::size_t children = 0;
  for (int round = 0; round < 200 && xcs->slot_count() == 3; ++round) {
    int action = 1;
    while (action != 0)
      action = xcs->decide(input("100010"), XcsMode::kExplore);
    xcs->reward(1000);
  }
  xcs->for_each_classifier([&](std::uint32_t slot, const PolicyXcs::View& v) {
    if (slot < 3)
      return;
    ++children;
    for (int j = 0; j < 2; ++j) {
      EXPECT_GE(v.policy[j], -0.5);
      EXPECT_LE(v.policy[j], 1.5);
    }
  });
  EXPECT_GT(children, 0U);
  EXPECT_GT(xcs->counters().ga_runs, 0U);
}

// ---- Whole-cycle invariants and determinism ----------------------------

struct Mux6 {
  Random rng;
  Input1 next() {
    Input1 in;
    in.words[0] = rng() & 63U;
    return in;
  }
  // Address bits first, most significant first (Wilson 1995).
  static int correct(const Input1& in) {
    const auto address =
        static_cast<unsigned>(((in.words[0] & 1U) << 1U) | ((in.words[0] >> 1U) & 1U));
    return static_cast<int>((in.words[0] >> (2U + address)) & 1U);
  }
};

class XcsInvariants
    : public ::testing::TestWithParam<std::tuple<SelectionKind, CrossoverKind, bool>> {};

TEST_P(XcsInvariants, NumerositySumsAndCanonicalConditionsHoldEveryStep) {
  XcsParameters p;
  p.population_size = 200;
  p.selection = std::get<0>(GetParam());
  p.crossover = std::get<1>(GetParam());
  p.gradient_descent = std::get<2>(GetParam());
  p.seed = 21;
  auto xcs = make(p);
  Mux6 env{Random(3)};
  for (int step = 0; step < 3000; ++step) {
    const Input1 in = env.next();
    const int action = xcs->decide(in, XcsMode::kExplore);
    for (const std::uint32_t slot : xcs->action_set()) {
      ASSERT_EQ(xcs->classifier(slot).action, action);
      ASSERT_TRUE(xcs->classifier(slot).condition.matches(in));
    }
    xcs->reward(action == Mux6::correct(in) ? 1000.0 : 0.0);
    const auto counters = xcs->counters();
    ASSERT_LE(counters.micro_classifiers, p.population_size);
    std::uint64_t sum = 0;
    xcs->for_each_classifier([&](std::uint32_t, const Xcs6::View& v) {
      sum += v.numerosity;
      ASSERT_TRUE(v.condition.is_canonical(6));
      ASSERT_TRUE(v.action == 0 || v.action == 1);
      ASSERT_TRUE(std::isfinite(v.prediction) && std::isfinite(v.error) &&
                  std::isfinite(v.fitness));
      ASSERT_GT(v.fitness, 0.0);
    });
    ASSERT_EQ(sum, counters.micro_classifiers);
  }
  const auto counters = xcs->counters();
  EXPECT_GT(counters.ga_runs, 100U);
  EXPECT_GT(counters.deletions, 100U);
  EXPECT_GT(counters.subsumptions, 0U);
  EXPECT_EQ(counters.steps, 3000U);
}

INSTANTIATE_TEST_SUITE_P(
    SelectionCrossoverGradient, XcsInvariants,
    ::testing::Combine(::testing::Values(SelectionKind::kRouletteWheel, SelectionKind::kTournament),
                       ::testing::Values(CrossoverKind::kOnePoint, CrossoverKind::kTwoPoint,
                                         CrossoverKind::kUniform),
                       ::testing::Bool()));

std::vector<std::string> run_and_dump(std::uint64_t seed) {
  XcsParameters p;
  p.seed = seed;
  auto xcs = make(p);
  Mux6 env{Random(99)};
  for (int step = 0; step < 2000; ++step) {
    const Input1 in = env.next();
    const int action = xcs->decide(in, step % 2 == 0 ? XcsMode::kExplore : XcsMode::kExploit);
    xcs->reward(action == Mux6::correct(in) ? 1000.0 : 0.0);
  }
  std::vector<std::string> dump;
  xcs->for_each_classifier([&](std::uint32_t, const Xcs6::View& v) {
    dump.push_back(v.condition.to_string(6) + ":" + std::to_string(v.action) + ":" +
                   std::to_string(v.numerosity) + ":" + std::to_string(v.prediction) + ":" +
                   std::to_string(v.fitness));
  });
  return dump;
}

TEST(XcsDeterminism, SameSeedSamePopulation) {
  EXPECT_EQ(run_and_dump(7), run_and_dump(7));
  EXPECT_NE(run_and_dump(7), run_and_dump(8));
}

}  // namespace
}  // namespace swarm::core
