// The core robot controller: decision timing, the swarm link's traffic
// (estimates with the DDS robot id, rules behind the gate) and what it
// leaves alone without a link.
#include "swarm/core/robot_controller.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "allocation_counter.hpp"

namespace swarm::core {
namespace {

class RecordingLink final : public RobotSwarmLink {
 public:
  void publish_rules(std::span<const SharedRuleRecord> rules) noexcept override {
    published_rules += rules.size();
  }
  std::size_t take_rules(std::span<SharedRuleRecord> out) noexcept override {
    ++rule_reads;
    std::size_t n = 0;
    for (; n < out.size() && next_rule < incoming.size(); ++n)
      out[n] = incoming[next_rule++];
    return n;
  }
  void publish_estimate(const SwarmEstimate& mine) noexcept override {
    last_estimate = mine;
    ++estimates;
  }
  void hear_estimates(SwarmFeasibility& listener, double now) noexcept override {
    last_now = now;
    listener.hear(last_estimate.arrival(now));
    for (const ArrivalEstimate& other : others)
      listener.hear(other);
  }
  SwarmEstimate last_estimate;
  std::size_t estimates = 0;
  std::size_t published_rules = 0;
  std::size_t rule_reads = 0;
  std::vector<SharedRuleRecord> incoming;  // what the others published
  std::size_t next_rule = 0;
  double last_now = -1.0;
  std::array<ArrivalEstimate, 1> others{};
};

NavigationObservation open_field(double time, double x) {
  NavigationObservation o;
  o.rays = 8;
  for (std::size_t k = 0; k < o.rays; ++k) {
    o.range[k] = 2.0;
    o.angle[k] = -M_PI + 2.0 * M_PI * static_cast<double>(k) / 8.0;
  }
  o.max_range = 2.0;
  o.x = x;
  o.y = 0.0;
  o.speed = 0.3;
  o.goal_x = 10.0;
  o.time = time;
  return o;
}

using Controller = RobotController<XcsNavigator<4096>>;

TEST(RobotController, DecidesEveryDecisionPeriodAndHoldsInBetween) {
  NavigatorSettings settings = default_navigator_settings();
  settings.decision_period = 0.5;
  Controller controller(settings, {}, nullptr);
  controller.start_episode(open_field(0.0, 0.0));
  int decided = 0;
  VelocityCommand held{};
  for (int k = 0; k < 100; ++k) {  // 10 s at 10 Hz
    const ControlStep step = controller.step(open_field(0.1 * k, 0.01 * k));
    if (step.decided) {
      ++decided;
      held = step.command;
    } else {
      EXPECT_EQ(step.command.v, held.v);
      EXPECT_EQ(step.command.omega, held.omega);
    }
  }
  EXPECT_EQ(decided, 20);
  EXPECT_EQ(controller.decisions(), 20U);
  controller.decide_at_next_step();
  EXPECT_TRUE(controller.step(open_field(10.01, 1.0)).decided);
}

TEST(RobotController, PublishesItsEstimateWithTheDdsRobotIdAndHearsOnItsClock) {
  RecordingLink link;
  RobotControllerOptions options;
  options.robot = 4;  // DDS robot id 5
  Controller controller(default_navigator_settings(), options, &link);
  controller.start_episode(open_field(0.0, 0.0));
  NavigationObservation o = open_field(3.0, 1.0);
  o.heading = 0.0;
  controller.step(o);
  ASSERT_EQ(link.estimates, 1U);
  EXPECT_EQ(link.last_estimate.robot, 5);
  EXPECT_EQ(link.last_estimate.stamp, 3.0);
  EXPECT_DOUBLE_EQ(link.last_estimate.motion.position.x(), 1.0);
  EXPECT_DOUBLE_EQ(link.last_estimate.target.x(), 10.0);
  // Driving straight at the goal at 0.3 m/s: eq. (13) meets it within R.
  const double r = default_navigator_settings().encoding.safety_radius;
  EXPECT_NEAR(link.last_estimate.time_to_target, (9.0 - r) / 0.3, 1e-9);
  EXPECT_EQ(link.last_now, 3.0);
  EXPECT_EQ(link.rule_reads, 1U);  // rules are taken at every decision
}

TEST(RobotController, AnInfeasibleSwarmTurnsFit3Down) {
  RecordingLink link;
  // Another robot, far slower to its target than this robot, is not the
  // leader; this one leads and the other cannot make 2 * t_leader.
  link.others[0] = {7, 1.0e6, false, 1.0};
  Controller controller(default_navigator_settings(), {}, &link);
  controller.start_episode(open_field(0.0, 0.0));
  controller.step(open_field(1.0, 0.0));
  EXPECT_DOUBLE_EQ(controller.p_system(), 0.5);  // eq. (14): one of two in time
  EXPECT_LT(controller.feasibility(), 1.0);      // eq. (15): below the 0.65 threshold
}

// An experienced, accurate rule of another robot (condition k, action 0).
SharedRuleRecord others_rule(std::uint64_t k) {
  SharedRuleRecord r;
  r.condition.value[0] = k;
  r.condition.care[0] = 0xffU;
  r.action = 0;
  r.prediction = 500.0;
  r.error = 1.0;
  r.fitness = 0.5;
  r.experience = 100;
  return r;
}

TEST(RobotController, AtItsGoalItTakesInTheSwarmsRulesAtEachDecisionPeriod) {
  RecordingLink link;
  NavigatorSettings settings = default_navigator_settings();
  settings.decision_period = 0.5;
  Controller controller(settings, {}, &link);
  controller.start_episode(open_field(0.0, 0.0));
  controller.step(open_field(0.0, 0.0));
  ASSERT_EQ(link.rule_reads, 1U);
  NavigationObservation goal = open_field(0.1, 9.9);
  goal.at_goal = true;
  controller.finish_episode(goal);
  const std::uint64_t decisions = controller.decisions();
  // The others publish 10 rules while it waits, 6 by 0.45 s and 4 more by 2.05 s.
  for (std::uint64_t k = 1; k <= 6; ++k)
    link.incoming.push_back(others_rule(k));
  for (int k = 2; k <= 31; ++k) {  // 0.2 .. 3.1 s at 10 Hz: reads at 0.5, 1.0, .. 3.0
    if (k == 21) {
      for (std::uint64_t r = 7; r <= 10; ++r)
        link.incoming.push_back(others_rule(r));
    }
    controller.listen_between_decisions(0.1 * k);
  }
  EXPECT_EQ(link.rule_reads, 7U);
  EXPECT_EQ(controller.decisions(), decisions);  // no decision
  EXPECT_EQ(link.next_rule, 10U);
  // 6 at 0.5 s (4 offered, 2 over the bound), 4 at 2.5 s: 8 in, 2 counted.
  EXPECT_EQ(controller.rules_taken(), 8U);
  EXPECT_EQ(controller.rules_over_bound(), 2U);
  // Evaluation runs take nothing in, waiting or not.
  RecordingLink quiet;
  quiet.incoming = link.incoming;
  RobotControllerOptions evaluation;
  evaluation.evaluation = true;
  Controller evaluated(settings, evaluation, &quiet);
  evaluated.start_episode(open_field(0.0, 0.0));
  for (int k = 1; k <= 30; ++k)
    evaluated.listen_between_decisions(0.1 * k);
  EXPECT_EQ(quiet.rule_reads, 0U);
}

TEST(RobotController, StepsAllocateNothing) {
  RecordingLink link;
  for (std::uint64_t k = 1; k <= 200; ++k)  // the others' rules, 16 read per look
    link.incoming.push_back(others_rule(k));
  Controller controller(default_navigator_settings(), {}, &link);
  controller.start_episode(open_field(0.0, 0.0));
  const auto before = swarm::testing::heap_operations();
  for (int k = 0; k < 2000; ++k)
    controller.step(open_field(0.05 * k, 0.01 * k));
  controller.finish_episode(open_field(100.0, 2.0));
  for (int k = 0; k < 100; ++k)
    controller.listen_between_decisions(100.0 + 0.1 * k);
  EXPECT_EQ(swarm::testing::heap_operations(), before);
}

}  // namespace
}  // namespace swarm::core
