// The navigation encoding: sectors, bits, motion primitives, rewards, the
// escape memory; and the XCS navigator's decision step allocates nothing.
#include "swarm/core/navigation_encoding.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <memory>
#include <numbers>
#include <type_traits>
#include <vector>

#include "allocation_counter.hpp"
#include "scan_test_world.hpp"
#include "swarm/core/learning_navigator.hpp"

namespace swarm::core {
namespace {

constexpr double kPi = std::numbers::pi;

NavigationObservation open_field() {
  NavigationObservation o;
  o.rays = 8;
  for (std::size_t k = 0; k < 8; ++k) {
    o.angle[k] = 2.0 * kPi * static_cast<double>(k) / 8.0;
    o.range[k] = 2.0;
  }
  o.max_range = 2.0;
  o.goal_x = 5.0;
  return o;
}

TEST(NavigationEncoding, SectorsAreCentredOnTheHeading) {
  EXPECT_EQ(sector_of(0.0), 0U);
  EXPECT_EQ(sector_of(kPi / 8.0 - 1e-9), 0U);
  EXPECT_EQ(sector_of(kPi / 8.0 + 1e-9), 1U);
  EXPECT_EQ(sector_of(kPi / 2.0), 2U);
  EXPECT_EQ(sector_of(kPi), 4U);
  EXPECT_EQ(sector_of(-kPi / 2.0), 6U);
  EXPECT_EQ(sector_of(-kPi / 8.0 + 1e-9), 0U);
  EXPECT_EQ(sector_of(-kPi / 8.0 - 1e-9), 7U);
  EXPECT_EQ(sector_of(2.0 * kPi + 0.1), 0U);
}

TEST(NavigationEncoding, ObstacleBitsGoalBearingAndModes) {
  NavigationObservation o = open_field();
  o.range[0] = 0.3;  // ahead: near and close
  o.range[2] = 0.7;  // left: close only
  const NavigationEncodingSettings s;
  EscapeMemory escape;
  escape.reset(5.0, 0.0);
  EncodedSituation e = encode_situation(o, escape, s);
  EXPECT_TRUE(e.input.bit(0));
  EXPECT_TRUE(e.input.bit(1));
  EXPECT_FALSE(e.input.bit(4));
  EXPECT_TRUE(e.input.bit(5));
  for (std::size_t b : {2U, 3U, 6U, 7U, 8U, 9U, 10U, 11U, 12U, 13U, 14U, 15U})
    EXPECT_FALSE(e.input.bit(b)) << b;
  EXPECT_EQ(e.goal_sector, 0U);  // goal straight ahead: Gray 000
  EXPECT_FALSE(e.input.bit(16) || e.input.bit(17) || e.input.bit(18));
  EXPECT_FALSE(e.input.bit(19));  // 5 m away
  EXPECT_DOUBLE_EQ(e.nearest_range, 0.3);
  // Goal behind (sector 4, Gray 110) and near.
  o.goal_x = -1.0;
  e = encode_situation(o, escape, s);
  EXPECT_EQ(e.goal_sector, 4U);
  EXPECT_FALSE(e.input.bit(16));
  EXPECT_TRUE(e.input.bit(17));
  EXPECT_TRUE(e.input.bit(18));
  EXPECT_TRUE(e.input.bit(19));
  // Neighbouring goal sectors differ in one bit.
  for (std::size_t k = 0; k < 8; ++k)
    EXPECT_EQ(std::popcount(static_cast<unsigned>(kGrayCode[k] ^ kGrayCode[(k + 1) % 8])), 1);
}

TEST(NavigationEncoding, EscapeModeStartsAfterAStallAndEndsCloser) {
  const NavigationEncodingSettings s;  // stall 8 s, margin 0.25 m
  EscapeMemory escape;
  escape.reset(5.0, 0.0);
  escape.update(4.0, 1.0, true, 3.0, 1.0, s);  // progress
  EXPECT_FALSE(escape.escaping());
  escape.update(4.0, 8.5, true, 3.0, 1.0, s);  // 7.5 s since progress
  EXPECT_FALSE(escape.escaping());
  escape.update(4.1, 9.5, true, 3.0, 1.0, s);  // 8.5 s: escape, left is freer
  EXPECT_TRUE(escape.escaping());
  EXPECT_FALSE(escape.keep_left());             // turn left, boundary on the right
  escape.update(3.6, 12.0, true, 3.0, 1.0, s);  // closer, but the way is blocked
  EXPECT_TRUE(escape.escaping());
  escape.update(3.6, 12.5, false, 3.0, 1.0, s);  // closer and free: seek again
  EXPECT_FALSE(escape.escaping());
}

TEST(NavigationEncoding, RewardsOfADecision) {
  const NavigationEncodingSettings s;
  const NavigationRewardSettings r;
  EscapeMemory escape;
  escape.reset(5.0, 0.0);
  NavigationObservation before = open_field();
  NavigationObservation now = before;
  now.x = 0.25;  // full progress for reach 0.25
  const EncodedSituation eb = encode_situation(before, escape, s);
  EncodedSituation en = encode_situation(now, escape, s);
  EXPECT_DOUBLE_EQ(decision_reward(eb, before, en, now, false, false, 0.25, s, r).reward, 600.0);
  now.x = -0.125;  // half a reach away from the goal
  en = encode_situation(now, escape, s);
  EXPECT_DOUBLE_EQ(decision_reward(eb, before, en, now, false, false, 0.25, s, r).reward, 0.0);
  now.range[3] = 0.2;  // unsafe: capped
  now.x = 0.25;
  en = encode_situation(now, escape, s);
  EXPECT_DOUBLE_EQ(decision_reward(eb, before, en, now, false, false, 0.25, s, r).reward, 100.0);
  now.contact = true;
  DecisionOutcome out = decision_reward(eb, before, en, now, false, false, 0.25, s, r);
  EXPECT_EQ(out.reward, 0.0);
  EXPECT_TRUE(out.ends_trial);
  now.at_goal = true;
  out = decision_reward(eb, before, en, now, false, false, 0.25, s, r);
  EXPECT_EQ(out.reward, 1000.0);
  EXPECT_TRUE(out.ends_trial);
}

// Guided: the bearing bits give the guidance point's sector, and progress
// is the distance driven towards it (not the goal's distance) less the
// distance driven across its direction.
TEST(NavigationEncoding, GuidedBearingAndProgressFollowTheGuidancePoint) {
  const NavigationEncodingSettings s;
  const NavigationRewardSettings r;
  EscapeMemory escape;
  escape.reset(5.0, 0.0);
  NavigationObservation before = open_field();  // goal straight ahead at (5, 0)
  const GuidancePoint left{0.0, 1.5};           // the way turns left
  const EncodedSituation eb = encode_situation(before, escape, s, &left);
  EXPECT_TRUE(eb.guided);
  EXPECT_EQ(eb.goal_sector, 2U);
  EXPECT_EQ(encode_situation(before, escape, s).goal_sector, 0U);
  NavigationObservation now = before;
  now.y = 0.25;  // a full reach towards the guidance point
  EncodedSituation en = encode_situation(now, escape, s, &left);
  EXPECT_DOUBLE_EQ(decision_reward(eb, before, en, now, false, false, 0.25, s, r).reward, 600.0);
  now.y = 0.0;
  now.x = 0.25;  // towards the goal, across the way: the drift counts against it
  en = encode_situation(now, escape, s, &left);
  EXPECT_NEAR(decision_reward(eb, before, en, now, false, false, 0.25, s, r).reward, -200.0, 1e-9);
  now.x = 0.25 * std::sqrt(0.5);  // 45 degrees off the way: as much drift as progress
  now.y = now.x;
  en = encode_situation(now, escape, s, &left);
  EXPECT_NEAR(decision_reward(eb, before, en, now, false, false, 0.25, s, r).reward, 200.0, 1e-9);
  NavigationRewardSettings along_only = r;
  along_only.drift_penalty = 0.0;  // only the distance along the way
  EXPECT_NEAR(decision_reward(eb, before, en, now, false, false, 0.25, s, along_only).reward,
              200.0 + 400.0 * std::sqrt(0.5), 1e-9);
  now.x = 0.25;
  now.y = 0.0;
  en = encode_situation(now, escape, s, &left);
  EXPECT_NEAR(decision_reward(eb, before, en, now, false, false, 0.25, s, along_only).reward, 200.0,
              1e-9);
}

TEST(NavigationEncoding, MotionPrimitivesRespectTheLimits) {
  for (std::size_t a = 0; a < kMotionPrimitives; ++a) {
    const VelocityCommand c = command_for(static_cast<MotionPrimitive>(a), 0.5, 2.0);
    EXPECT_LE(std::abs(c.v), 0.5);
    EXPECT_LE(std::abs(c.omega), 2.0);
  }
  EXPECT_EQ(command_for(MotionPrimitive::kForward, 0.5, 2.0).v, 0.5);
  EXPECT_GT(command_for(MotionPrimitive::kTurnLeft, 0.5, 2.0).omega, 0.0);
  EXPECT_LT(command_for(MotionPrimitive::kBackOff, 0.5, 2.0).v, 0.0);
}

// One full decision step (encode, reward, learn, decide) after warm-up: no
// heap operation, for every learner the navigator runs.
template <class Navigator>
class LearningNavigatorTest : public ::testing::Test {};
using Navigators =
    ::testing::Types<XcsNavigator<4096>, StrengthLcsNavigator<4096>, QLearningNavigator<16384>>;
TYPED_TEST_SUITE(LearningNavigatorTest, Navigators);

TYPED_TEST(LearningNavigatorTest, ADecisionStepAllocatesNothing) {
  NavigatorSettings settings = default_navigator_settings();
  settings.movers.enabled = true;  // the mover tracker's prediction in every step too
  learner_parameters<typename TypeParam::LearnerParameters>(settings).seed = 4;
  ASSERT_EQ(TypeParam::validate(settings), std::nullopt);
  auto navigator = std::make_unique<TypeParam>(settings);
  NavigationObservation o = open_field();
  navigator->start_episode(o);
  const auto drive = [&](int decisions) {
    for (int k = 0; k < decisions; ++k) {
      o.time += 0.5;
      const VelocityCommand c = navigator->decide(o, XcsMode::kExplore);
      o.heading += c.omega * 0.5;
      o.x += c.v * 0.5 * std::cos(o.heading);
      o.y += c.v * 0.5 * std::sin(o.heading);
      if (std::hypot(o.x, o.y) > 4.0) {  // back to the start: the robot stays on its map
        o.x = 0.0;
        o.y = 0.0;
      }
      // One reading short at a time (something passing): the map does not
      // fill with the trails of readings that move with the robot.
      for (std::size_t ray = 0; ray < o.rays; ++ray)
        o.range[ray] = o.max_range;
      o.range[static_cast<std::size_t>(k) % 8] = 0.2 + 0.1 * static_cast<double>(k % 17);
      o.contact = k % 23 == 0;
    }
  };
  drive(3000);
  const std::uint64_t plans_before = navigator->guidance_map().plans();
  const long before = swarm::testing::heap_operations();
  drive(3000);
  EXPECT_EQ(swarm::testing::heap_operations() - before, 0);
  // The counted steps include the robot's map and new ways through it.
  EXPECT_GT(navigator->guidance_map().plans(), plans_before + 100);
  EXPECT_GT(navigator->learner().counters().steps, 5000U);
  if constexpr (!std::is_same_v<typename TypeParam::LearnerParameters, TabularQParameters>) {
    EXPECT_GT(navigator->learner().counters().ga_runs, 10U);
  }
}

// The shield's mask reaches every learner: with only the turns allowed
// (everything around closer than the shield distance) no learner drives.
TYPED_TEST(LearningNavigatorTest, EveryLearnerKeepsToTheShield) {
  NavigatorSettings settings = default_navigator_settings();
  learner_parameters<typename TypeParam::LearnerParameters>(settings).seed = 5;
  auto navigator = std::make_unique<TypeParam>(settings);
  NavigationObservation o = open_field();
  for (std::size_t k = 0; k < o.rays; ++k)
    o.range[k] = 0.15;  // below half the shield distance all round: only the turns
  navigator->start_episode(o);
  for (int k = 0; k < 500; ++k) {
    o.time += 0.5;
    const VelocityCommand c =
        navigator->decide(o, k % 2 == 0 ? XcsMode::kExplore : XcsMode::kExploit);
    EXPECT_EQ(c.v, 0.0) << "decision " << k;
    o.heading += c.omega * 0.5;
  }
}

// Evaluation (exploit, no learning): a turn on the spot is not reversed at
// the next decision, at most commit_decisions times in a row; with
// commit_motion off, or while learning, the learner's choice stands.
// (XCS: the learner that evaluation runs on the robots; the strength-based
// LCS of this test turns one way only, so it cannot show a reversal.)
TEST(XcsNavigator, InEvaluationAMotionIsNotReversedAtTheNextDecision) {
  using Navigator = XcsNavigator<4096>;
  // Only the turns are allowed (everything around is close), so every
  // change of primitive is a reversal.
  const auto turns = [](bool commit, XcsMode mode, std::uint64_t& committed) {
    NavigatorSettings settings = default_navigator_settings();
    settings.xcs.seed = 6;
    settings.commit_motion = commit;
    settings.stall_recovery = false;  // held in place: it would turn towards the goal
    auto navigator = std::make_unique<Navigator>(settings);
    NavigationObservation o = open_field();
    for (std::size_t k = 0; k < o.rays; ++k)
      o.range[k] = 0.15;
    navigator->start_episode(o);
    for (int k = 0; k < 300; ++k) {  // learning first: the turns get different predictions
      o.time += 0.5;
      o.heading += navigator->decide(o, XcsMode::kExplore).omega * 0.5;
    }
    navigator->start_episode(o);
    std::vector<int> sides;
    for (int k = 0; k < 300; ++k) {
      o.time += 0.5;
      const VelocityCommand c = navigator->decide(o, mode);
      sides.push_back(c.omega > 0.0 ? 1 : -1);
      o.heading += c.omega * (0.5 + 0.1 * static_cast<double>(k % 3));  // uneven turns
    }
    committed = navigator->committed_motions();
    return sides;
  };
  // The shortest run of one turn that ended in the other turn.
  const auto shortest_run_before_a_reversal = [](const std::vector<int>& sides) {
    std::size_t shortest = sides.size();
    std::size_t run = 1;
    for (std::size_t k = 1; k < sides.size(); ++k) {
      if (sides[k] == sides[k - 1]) {
        ++run;
        continue;
      }
      shortest = std::min(shortest, run);
      run = 1;
    }
    return shortest;
  };
  const std::uint32_t hold = default_navigator_settings().commit_decisions;
  std::uint64_t committed = 0;
  const std::vector<int> free = turns(false, XcsMode::kExploit, committed);
  EXPECT_EQ(committed, 0U);
  EXPECT_LE(shortest_run_before_a_reversal(free), hold) << "the learner alone reverses turns";
  const std::vector<int> held = turns(true, XcsMode::kExploit, committed);
  EXPECT_GT(committed, 0U);
  EXPECT_GE(shortest_run_before_a_reversal(held), hold + 1);
  (void)turns(true, XcsMode::kExplore, committed);
  EXPECT_EQ(committed, 0U) << "learning: the learner's choice stands";
}

// Guided: a robot that came no nearer its goal for stall_time moves towards
// its guidance point (here straight to the goal across an open field) with
// the fastest motion the shield allows, whatever the learner prefers, until
// it makes progress: in evaluation instead of the learner's choice, while
// learning as the only motion the learner may choose (so its action set is
// the motion driven). With stall_recovery off, or only in evaluation
// (stall_recovery_in_training off) while learning, the learner's choice
// stands.
TEST(XcsNavigator, AStalledRobotMovesTowardsItsGuidancePoint) {
  using Navigator = XcsNavigator<4096>;
  const NavigatorSettings defaults = default_navigator_settings();
  struct Run {
    std::vector<VelocityCommand> stalled;  // the commands from stall_time on
    std::uint64_t recoveries_when_stalled = 0;
    std::uint64_t recoveries_after_progress = 0;
  };
  const auto run = [&defaults](bool stall_recovery, bool in_training, XcsMode mode,
                               double heading) {
    NavigatorSettings settings = defaults;
    settings.xcs.seed = 8;
    settings.stall_recovery = stall_recovery;
    settings.stall_recovery_in_training = in_training;
    settings.commit_motion = false;
    auto navigator = std::make_unique<Navigator>(settings);
    NavigationObservation o = open_field();
    o.heading = heading;
    navigator->start_episode(o);
    Run r;
    // Held in place (the commands are not driven): no progress.
    for (int k = 0; k < 40; ++k) {
      o.time += 0.5;
      const VelocityCommand c = navigator->decide(o, mode);
      if (o.time >= settings.stall_time)
        r.stalled.push_back(c);
    }
    r.recoveries_when_stalled = navigator->stall_recoveries();
    // 0.2 m nearer the goal: the learner's choice for the next stall_time.
    o.x += 0.2;
    for (int k = 0; k < 18; ++k) {
      o.time += 0.5;
      (void)navigator->decide(o, mode);
    }
    r.recoveries_after_progress = navigator->stall_recoveries() - r.recoveries_when_stalled;
    return r;
  };
  const VelocityCommand forward =
      command_for(MotionPrimitive::kForward, defaults.max_speed, defaults.max_turn_rate);
  const VelocityCommand left =
      command_for(MotionPrimitive::kTurnLeft, defaults.max_speed, defaults.max_turn_rate);
  const VelocityCommand right =
      command_for(MotionPrimitive::kTurnRight, defaults.max_speed, defaults.max_turn_rate);
  for (const XcsMode mode : {XcsMode::kExploit, XcsMode::kExplore}) {
    const char* name = mode == XcsMode::kExploit ? "evaluation" : "training";
    std::uint64_t overrides = 0;
    // The goal ahead: forward. Behind to the left (heading -100 degrees),
    // or to the right (+100): the turn on the spot to that side.
    for (const auto& [heading, want] :
         {std::pair{0.0, forward}, std::pair{-1.75, left}, std::pair{1.75, right}}) {
      const Run r = run(true, true, mode, heading);
      ASSERT_EQ(r.stalled.size(), 21U);
      for (std::size_t k = 0; k < r.stalled.size(); ++k) {
        EXPECT_EQ(r.stalled[k].v, want.v) << name << ", heading " << heading << ", decision " << k;
        EXPECT_EQ(r.stalled[k].omega, want.omega)
            << name << ", heading " << heading << ", decision " << k;
      }
      EXPECT_EQ(r.recoveries_after_progress, 0U) << name << ", heading " << heading;
      overrides += r.recoveries_when_stalled;
    }
    // (While learning every stalled decision counts; the learner's own
    // choices are shown below to differ.)
    EXPECT_GT(overrides, 0U) << name
                             << ": the learner never chose otherwise: the test shows nothing";
  }
  for (const double heading : {0.0, -1.75, 1.75}) {
    EXPECT_EQ(run(false, true, XcsMode::kExploit, heading).recoveries_when_stalled, 0U);
    EXPECT_EQ(run(false, true, XcsMode::kExplore, heading).recoveries_when_stalled, 0U);
    const Run learning = run(true, false, XcsMode::kExplore, heading);
    EXPECT_EQ(learning.recoveries_when_stalled, 0U);
    // Left to itself, the learner explores: not the one motion throughout.
    const VelocityCommand first = learning.stalled.front();
    EXPECT_TRUE(std::any_of(
        learning.stalled.begin(), learning.stalled.end(),
        [&first](const VelocityCommand& c) { return c.v != first.v || c.omega != first.omega; }))
        << "heading " << heading;
  }
}

}  // namespace
}  // namespace swarm::core

namespace swarm::core {
namespace {

TEST(NavigationEncoding, TheShieldMasksPrimitivesDrivingIntoCloseSectors) {
  NavigationObservation o = open_field();
  const NavigationEncodingSettings s;  // shield distance 0.35
  EscapeMemory escape;
  escape.reset(5.0, 0.0);
  const auto allowed = [&](MotionPrimitive p) {
    return ((safe_actions(encode_situation(o, escape, s), s) >> static_cast<unsigned>(p)) & 1U) !=
           0;
  };
  EXPECT_TRUE(allowed(MotionPrimitive::kForward));
  o.range[1] = 0.3;  // front-left blocked
  EXPECT_FALSE(allowed(MotionPrimitive::kForward));
  EXPECT_FALSE(allowed(MotionPrimitive::kForwardLeft));
  EXPECT_TRUE(allowed(MotionPrimitive::kForwardRight));
  EXPECT_TRUE(allowed(MotionPrimitive::kTurnLeft));  // turning on the spot is always safe
  o.range[0] = 0.1;                                  // ahead blocked
  EXPECT_FALSE(allowed(MotionPrimitive::kSlowForward));
  EXPECT_TRUE(allowed(MotionPrimitive::kBackOff));
  o.range[4] = 0.1;  // behind blocked
  EXPECT_FALSE(allowed(MotionPrimitive::kBackOff));
  EXPECT_TRUE(allowed(MotionPrimitive::kTurnRight));
}

// With the mover tracker on, a disc crossing 0.7 m ahead of a standing
// robot masks driving forward and sets the guided encoding's mover bits;
// with it off both bits stay 0.
TEST(XcsNavigator, TrackedMoversMaskForwardAndSetTheMoverBits) {
  for (const bool movers : {true, false}) {
    NavigatorSettings settings = default_navigator_settings();
    settings.movers.enabled = movers;
    settings.xcs.seed = 8;
    auto navigator = std::make_unique<XcsNavigator<>>(settings);
    test::TestWorld world;
    world.wall_x = 20.0;  // out of range
    const auto scan = [&](double time) {
      world.disc = std::array<double, 3>{1.2, -1.2 + 0.2 * time, 0.25};
      NavigationObservation o = world.scan(0.5, 0.0, 0.0, time);
      o.goal_x = 5.0;
      return o;
    };
    navigator->start_episode(scan(0.0));
    for (int step = 1; step <= 35; ++step) {
      const NavigationObservation o = scan(0.1 * step);
      if (step % 5 == 0)
        navigator->decide(o, XcsMode::kExploit);
      else
        navigator->holds_safe_action(o);
    }
    const auto& input = navigator->last_situation().input;
    EXPECT_EQ(input.bit(20), movers) << "movers " << movers;
    EXPECT_EQ(input.bit(21), movers) << "movers " << movers;
    if (movers) {
      EXPECT_NE(navigator->last_action(), MotionPrimitive::kForward);
    }
  }
}

}  // namespace
}  // namespace swarm::core
