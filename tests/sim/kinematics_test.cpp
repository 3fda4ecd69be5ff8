#include "swarm/sim/kinematics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace swarm::sim {
namespace {

constexpr double kPi = std::numbers::pi;

UnicycleLimits generous() {
  UnicycleLimits l;
  l.max_speed = 10.0;
  l.max_turn_rate = 10.0;
  l.max_acceleration = 1e9;
  l.max_angular_acceleration = 1e9;
  return l;
}

TEST(Kinematics, WrapAngleKeepsHalfOpenInterval) {
  EXPECT_DOUBLE_EQ(wrap_angle(0.0), 0.0);
  EXPECT_DOUBLE_EQ(wrap_angle(kPi), kPi);
  EXPECT_DOUBLE_EQ(wrap_angle(-kPi), kPi);
  EXPECT_NEAR(wrap_angle(3.0 * kPi), kPi, 1e-12);
  EXPECT_NEAR(wrap_angle(-0.5 * kPi - 4.0 * kPi), -0.5 * kPi, 1e-12);
  EXPECT_NEAR(wrap_angle(7.0), 7.0 - 2.0 * kPi, 1e-12);
}

TEST(Kinematics, StraightLineAtConstantSpeed) {
  UnicycleState s{1.0, 2.0, kPi / 2.0, 0.0, 0.0};
  s = step_unicycle(s, {0.5, 0.0}, generous(), 2.0);
  EXPECT_NEAR(s.x, 1.0, 1e-12);
  EXPECT_NEAR(s.y, 3.0, 1e-12);
  EXPECT_DOUBLE_EQ(s.v, 0.5);
}

TEST(Kinematics, QuarterCircleFollowsTheExactArc) {
  // v = 1 m/s, omega = pi/2 rad/s for 1 s: a quarter circle of radius 2/pi
  // from (0,0) heading +x, ending at (r, r) heading +y.
  UnicycleState s;
  s = step_unicycle(s, {1.0, kPi / 2.0}, generous(), 1.0);
  const double r = 2.0 / kPi;
  EXPECT_NEAR(s.x, r, 1e-12);
  EXPECT_NEAR(s.y, r, 1e-12);
  EXPECT_NEAR(s.theta, kPi / 2.0, 1e-12);
}

TEST(Kinematics, FullCircleInManySmallStepsReturnsToTheStart) {
  UnicycleState s;
  for (int i = 0; i < 1000; ++i)
    s = step_unicycle(s, {0.3, 2.0 * kPi / 10.0}, generous(), 0.01);
  EXPECT_NEAR(s.x, 0.0, 1e-9);
  EXPECT_NEAR(s.y, 0.0, 1e-9);
  EXPECT_NEAR(s.theta, 0.0, 1e-9);
}

TEST(Kinematics, TurningOnTheSpotDoesNotMove) {
  UnicycleState s{3.0, 4.0, 0.0, 0.0, 0.0};
  s = step_unicycle(s, {0.0, 1.0}, generous(), 0.5);
  EXPECT_DOUBLE_EQ(s.x, 3.0);
  EXPECT_DOUBLE_EQ(s.y, 4.0);
  EXPECT_NEAR(s.theta, 0.5, 1e-12);
}

TEST(Kinematics, SpeedAndAccelerationLimitsHold) {
  UnicycleLimits limits;  // 0.5 m/s, 2 rad/s, 1 m/s^2, 6 rad/s^2
  UnicycleState s;
  s = step_unicycle(s, {5.0, -9.0}, limits, 0.1);
  EXPECT_NEAR(s.v, 0.1, 1e-12);       // +1 m/s^2 * 0.1 s
  EXPECT_NEAR(s.omega, -0.6, 1e-12);  // -6 rad/s^2 * 0.1 s
  for (int i = 0; i < 100; ++i)
    s = step_unicycle(s, {5.0, -9.0}, limits, 0.1);
  EXPECT_DOUBLE_EQ(s.v, 0.5);
  EXPECT_DOUBLE_EQ(s.omega, -2.0);
  s = step_unicycle(s, {0.0, 0.0}, limits, 0.1);  // braking is limited too
  EXPECT_NEAR(s.v, 0.4, 1e-12);
}

TEST(Kinematics, WheelSpeedsRoundTrip) {
  const WheelSpeeds w = wheel_speeds_from({0.4, 1.0}, 0.3);
  EXPECT_NEAR(w.left, 0.25, 1e-12);
  EXPECT_NEAR(w.right, 0.55, 1e-12);
  const MotionCommand c = motion_from(w, 0.3);
  EXPECT_NEAR(c.v, 0.4, 1e-12);
  EXPECT_NEAR(c.omega, 1.0, 1e-12);
}

}  // namespace
}  // namespace swarm::sim
