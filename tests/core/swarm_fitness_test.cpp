// The paper's fitness functions (eqs. 11, 12, 15, 16) and the leader
// estimate (eqs. 13-15), with hand-computed cases.
#include "swarm/core/swarm_fitness.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "swarm/core/leader_estimate.hpp"

namespace swarm::core {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(SwarmFitness, SafetyFitnessIsMinusOneInsideTheSafetyRadius) {  // eq. (11)
  EXPECT_EQ(safety_fitness(0.49, 0.5), -1.0);
  EXPECT_EQ(safety_fitness(0.5, 0.5), 0.0);  // d >= R is safe
  EXPECT_EQ(safety_fitness(3.0, 0.5), 0.0);
}

TEST(SwarmFitness, StrengthFeasibilityAndIntegratedFitness) {  // eqs. (12), (15), (16)
  EXPECT_EQ(strength_fitness(420.0), 420.0);
  EXPECT_EQ(strength_fitness(-3.0), 0.0);
  EXPECT_EQ(feasibility_fitness(0.65), 1.0);
  EXPECT_EQ(feasibility_fitness(0.6499), 0.0);
  EXPECT_EQ(feasibility_fitness(0.5, 0.4), 1.0);
  EXPECT_DOUBLE_EQ(integrated_fitness(0.0, 500.0, 1.0, 0.2), 100.0);
  EXPECT_EQ(integrated_fitness(-1.0, 500.0, 1.0, 0.2), 0.0);  // unsafe
  EXPECT_EQ(integrated_fitness(0.0, 500.0, 0.0, 0.2), 0.0);   // plan infeasible
}

MotionEstimate at(double x, double y, double speed, double azimuth) {
  MotionEstimate m;
  m.position = {x, y};
  m.speed = speed;
  m.azimuth = azimuth;
  return m;
}

TEST(LeaderEstimate, MeetingTimeOfEquation13ByHand) {
  // Straight at a still target 10 m away, 1 m/s, safety radius 0.5: 9.5 s.
  EXPECT_DOUBLE_EQ(*predicted_meeting_time(at(0, 0, 1, 0), at(10, 0, 0, 0), 0.5), 9.5);
  // The target drives away at 0.5 m/s: closing at 0.5 m/s, 19 s.
  EXPECT_DOUBLE_EQ(*predicted_meeting_time(at(0, 0, 1, 0), at(10, 0, 0.5, 0), 0.5), 19.0);
  // Head on: closing at 2 m/s, 4.75 s.
  EXPECT_DOUBLE_EQ(*predicted_meeting_time(at(0, 0, 1, 0), at(10, 0, 1, std::numbers::pi), 0.5),
                   4.75);
  // Diagonal: from (0, 0) at 45 degrees, sqrt(2) m/s, to (3, 3): |a| = 3 sqrt 2.
  const double t =
      *predicted_meeting_time(at(0, 0, std::sqrt(2.0), std::numbers::pi / 4), at(3, 3, 0, 0), 0.5);
  EXPECT_NEAR(t, (3.0 * std::sqrt(2.0) - 0.5) / std::sqrt(2.0), 1e-12);
  // Passing 1 m beside the target never comes within 0.5 m.
  EXPECT_FALSE(predicted_meeting_time(at(0, 1, 1, 0), at(10, 0, 0, 0), 0.5).has_value());
  // Passing 0.3 m beside it does: enters the 0.5 m circle 0.4 m before abeam.
  EXPECT_NEAR(*predicted_meeting_time(at(0, 0.3, 1, 0), at(10, 0, 0, 0), 0.5), 9.6, 1e-12);
  // Driving away, standing still: never.
  EXPECT_FALSE(predicted_meeting_time(at(0, 0, 1, std::numbers::pi), at(10, 0, 0, 0), 0.5));
  EXPECT_FALSE(predicted_meeting_time(at(0, 0, 0, 0), at(10, 0, 0, 0), 0.5));
  // Already inside the safety radius: 0.
  EXPECT_EQ(*predicted_meeting_time(at(9.8, 0, 0, 0), at(10, 0, 0, 0), 0.5), 0.0);
}

TEST(LeaderEstimate, TheFastestFreshRobotLeadsTiesByLowestId) {
  SwarmFeasibility swarm;
  EXPECT_FALSE(swarm.leader(0.0).has_value());
  EXPECT_TRUE(swarm.hear({2, 5.0, false, 0.0}));
  EXPECT_TRUE(swarm.hear({7, 3.0, false, 0.0}));
  EXPECT_TRUE(swarm.hear({4, 3.0, false, 0.0}));
  EXPECT_TRUE(swarm.hear({1, 1.0, true, 0.0}));  // arrived: does not lead
  const auto lead = swarm.leader(0.5);
  ASSERT_TRUE(lead.has_value());
  EXPECT_EQ(lead->robot, 4U);  // 3 s, lower id than 7
  EXPECT_EQ(lead->t_leader, 3.0);
}

TEST(LeaderEstimate, ALeaderThatFallsSilentIsReplaced) {
  SwarmFeasibility swarm({/*stale_after=*/2.0, /*horizon_factor=*/2.0});
  swarm.hear({0, 4.0, false, 0.0});  // leader, then silent
  swarm.hear({1, 6.0, false, 1.5});
  swarm.hear({2, 9.0, false, 1.5});
  EXPECT_EQ(swarm.leader(1.9)->robot, 0U);
  EXPECT_EQ(swarm.leader(2.1)->robot, 1U);  // robot 0 not heard for 2.1 s
  EXPECT_FALSE(swarm.leader(3.6).has_value());
  EXPECT_EQ(swarm.p_system(3.6), 1.0);  // nobody left to plan with
}

TEST(LeaderEstimate, PSystemIsTheShareWithinTheLeadersHorizon) {  // eq. (14)
  SwarmFeasibility swarm({10.0, 2.0});
  swarm.hear({0, 3.0, false, 0.0});
  swarm.hear({1, 5.0, false, 0.0});
  swarm.hear({2, 7.0, false, 0.0});
  swarm.hear({3, kInf, false, 0.0});           // cannot reach its target as it drives
  EXPECT_DOUBLE_EQ(swarm.p_system(0.0), 0.5);  // 3 and 5 are within 2 * 3
  EXPECT_EQ(feasibility_fitness(swarm.p_system(0.0)), 0.0);
  swarm.hear({3, 6.0, false, 0.1});
  EXPECT_DOUBLE_EQ(swarm.p_system(0.1), 0.75);
  EXPECT_EQ(feasibility_fitness(swarm.p_system(0.1)), 1.0);
}

TEST(LeaderEstimate, BadEstimatesAreIgnored) {
  SwarmFeasibility swarm;
  EXPECT_FALSE(swarm.hear({256, 1.0, false, 0.0}));
  EXPECT_FALSE(swarm.hear({3, std::nan(""), false, 0.0}));
  EXPECT_FALSE(swarm.hear({3, -1.0, false, 0.0}));
  EXPECT_FALSE(swarm.hear({3, 1.0, false, kInf}));
  EXPECT_FALSE(swarm.leader(0.0).has_value());
}

}  // namespace
}  // namespace swarm::core
