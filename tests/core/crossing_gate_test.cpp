#include "swarm/core/crossing_gate.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <optional>
#include <tuple>
#include <utility>

#include "allocation_counter.hpp"
#include "scan_test_world.hpp"
#include "swarm/core/learning_navigator.hpp"
#include "swarm/core/mover_tracker.hpp"

namespace swarm::core {
namespace {

using test::kPi;
using test::TestWorld;

constexpr std::uint64_t kAll = (std::uint64_t{1} << kMotionPrimitives) - 1;

// A disc of radius 0.25 going to and fro across the x axis at x = lane_x,
// between y = -0.6 and 0.6 at 0.2 m/s (a period of 12 s), from y = -0.6
// upwards at time 0.
struct Patroller {
  double lane_x = 1.5;
  double y_at(double time) const {
    const double phase = std::fmod(0.2 * time, 2.4);
    return -0.6 + (phase <= 1.2 ? phase : 2.4 - phase);
  }
  std::array<double, 3> disc(double time) const { return {lane_x, y_at(time), 0.25}; }
};

MoverTrackerSettings patrol_settings() {
  MoverTrackerSettings s;
  s.enabled = true;
  s.patrol = true;
  return s;
}

// A robot at (x, y) facing +x, standing, while the patroller goes on.
struct Watcher {
  TestWorld world;
  Patroller patroller;
  MoverTracker tracker;
  MoverTrackerSettings settings = patrol_settings();
  NavigationObservation last;
  double x = 0.0;

  Watcher() { world.wall_x = 20.0; }  // out of range
  void run(double from, double to) {
    run(from, to, [] {});
  }
  // `after_step()` after each update.
  template <class AfterStep>
  void run(double from, double to, const AfterStep& after_step) {
    for (int step = static_cast<int>(std::lround(from * 10.0));
         step <= static_cast<int>(std::lround(to * 10.0)); ++step) {
      const double time = 0.1 * step;
      world.disc = patroller.disc(time);
      last = world.scan(x, 0.0, 0.0, time);
      tracker.update(last, settings);
      after_step();
    }
  }
  const MoverTracker::Track* patroller_track() const {
    for (const auto& t : tracker.tracks()) {
      if (MoverTracker::patrols(t, settings))
        return &t;
    }
    return nullptr;
  }
};

TEST(MoverTrackerPatrol, ADiscGoingToAndFroIsAPatrollerPredictedOnItsLine) {
  Watcher w;
  w.run(0.0, 5.0);  // not yet turned at both ends
  EXPECT_EQ(w.patroller_track(), nullptr);
  w.run(5.1, 26.0);
  const MoverTracker::Track* t = w.patroller_track();
  ASSERT_NE(t, nullptr);
  EXPECT_GT(std::fabs(t->axis_y), 0.97);  // its line: across the x axis
  EXPECT_NEAR(t->along_hi - t->along_lo, 1.2, 0.3);
  EXPECT_NEAR(t->patrol_speed, 0.2, 0.05);
  // Predicted within the margin (and the centre estimate's error) over
  // the next 6 s, a half period: through a turn.
  for (const double ahead : {0.5, 2.0, 4.0, 6.0}) {
    double ax = 0.0;
    double ay = 0.0;
    double bx = 0.0;
    double by = 0.0;
    MoverTracker::reach_of(*t, 26.0, ahead, w.settings, ax, ay, bx, by);
    EXPECT_NEAR(0.5 * (ax + bx), 1.5, 0.15) << "ahead " << ahead;
    EXPECT_NEAR(0.5 * (ay + by), w.patroller.y_at(26.0 + ahead), 0.2) << "ahead " << ahead;
    EXPECT_LT(std::hypot(bx - ax, by - ay), 2.0 * (0.05 + 0.03 * (ahead + 0.1)) + 1e-6);
  }
  // Without the patrol model: anywhere within its travel (both ways).
  MoverTrackerSettings plain = w.settings;
  plain.patrol = false;
  double ax = 0.0;
  double ay = 0.0;
  double bx = 0.0;
  double by = 0.0;
  MoverTracker::reach_of(*t, 26.0, 4.0, plain, ax, ay, bx, by);
  EXPECT_GT(std::hypot(bx - ax, by - ay), 1.0);
}

// A wall that a mover's centre cannot pass (blocked beyond y = 0.3): the
// known lane's and the patroller's line end on that side is pulled in to
// the last free step before it, the other end stays; a line whose middle is
// blocked, or one that nothing blocks, is left as it is.
TEST(MoverTrackerPatrol, AWallAtALanesEndPullsTheEndIn) {
  Watcher w;
  w.run(0.0, 26.0);
  ASSERT_NE(w.patroller_track(), nullptr);
  // The y of a line's two ends, lowest first.
  const auto ends = [](double anchor_y, double axis_y, double lo, double hi) {
    const double a = anchor_y + lo * axis_y;
    const double b = anchor_y + hi * axis_y;
    return std::pair{std::fmin(a, b), std::fmax(a, b)};
  };
  const auto lane_ends = [&w, &ends] {
    for (const auto& lane : w.tracker.known_lanes()) {
      if (lane.used)
        return ends(lane.anchor_y, lane.axis_y, lane.along_lo, lane.along_hi);
    }
    return std::pair{0.0, 0.0};
  };
  const auto track_ends = [&w, &ends] {
    const MoverTracker::Track* t = w.patroller_track();
    return t == nullptr ? std::pair{0.0, 0.0}
                        : ends(t->anchor_y, t->axis_y, t->along_lo, t->along_hi);
  };
  const auto lane_before = lane_ends();
  const auto track_before = track_ends();
  ASSERT_GT(lane_before.second, 0.45);  // the disc turns at 0.6
  ASSERT_GT(track_before.second, 0.45);
  w.tracker.keep_lanes_off([](double, double) { return false; }, 0.1, w.settings);
  EXPECT_EQ(lane_ends(), lane_before) << "nothing blocked: unchanged";
  w.tracker.keep_lanes_off([](double, double y) { return std::fabs(y) < 0.1; }, 0.1, w.settings);
  EXPECT_EQ(lane_ends(), lane_before) << "the middle blocked: unchanged";
  EXPECT_EQ(track_ends(), track_before);
  w.tracker.keep_lanes_off([](double, double y) { return y > 0.3; }, 0.1, w.settings);
  for (const auto& [name, now, before] : {std::tuple{"known lane", lane_ends(), lane_before},
                                          std::tuple{"patroller", track_ends(), track_before}}) {
    EXPECT_LE(now.second, 0.3) << name;
    EXPECT_GT(now.second, 0.3 - 0.1 - 1e-9) << name;
    EXPECT_EQ(now.first, before.first) << name;
  }
  EXPECT_NE(w.patroller_track(), nullptr) << "still a patroller on its shorter line";
}

// patrol_coast: a patroller hidden for 4 s (out of sight) is kept where
// its patrol brings it, and the hits there when it shows again are its: the
// same track, a patroller at once, near its true place. Off (forget_after
// 1.5 s), the track ends and the disc is no patroller at once.
TEST(MoverTrackerPatrol, AHiddenPatrollerIsKeptOnItsPatrolForPatrolCoast) {
  for (const double coast : {6.0, 0.0}) {
    Watcher w;
    w.settings.patrol_coast = coast;
    w.run(0.0, 26.0);
    const MoverTracker::Track* before = w.patroller_track();
    ASSERT_NE(before, nullptr);
    const auto slot = before - w.tracker.tracks().data();
    for (int step = 261; step <= 300; ++step) {  // hidden from 26.1 s to 30 s
      const double time = 0.1 * step;
      w.world.disc = {50.0, 50.0, 0.25};
      w.tracker.update(w.world.scan(0.0, 0.0, 0.0, time), w.settings);
    }
    const MoverTracker::Track* hidden = w.patroller_track();
    if (coast > 0.0) {
      ASSERT_NE(hidden, nullptr) << "kept for " << coast << " s";
      double ax = 0.0;
      double ay = 0.0;
      double bx = 0.0;
      double by = 0.0;
      MoverTracker::reach_of(*hidden, 30.0, 0.0, w.settings, ax, ay, bx, by);
      EXPECT_NEAR(0.5 * (ay + by), w.patroller.y_at(30.0), 0.2) << "where its patrol brings it";
      EXPECT_LT(w.tracker.margin_at(1.5, w.patroller.y_at(30.0), 0.0, 0.2, w.settings, 0.0), 0.0)
          << "the robot there would meet it";
    } else {
      EXPECT_EQ(hidden, nullptr) << "off: forgotten after forget_after";
    }
    if (coast > 0.0) {
      w.run(30.1, 30.6);  // seen again
      const MoverTracker::Track* again = w.patroller_track();
      ASSERT_NE(again, nullptr);
      EXPECT_EQ(again - w.tracker.tracks().data(), slot) << "the same track";
      EXPECT_NEAR(again->y, w.patroller.y_at(30.6), 0.15);
    }
  }
}

TEST(MoverTrackerPatrol, ADiscGoingRoundIsNoPatroller) {
  TestWorld world;
  world.wall_x = 20.0;
  MoverTracker tracker;
  const MoverTrackerSettings settings = patrol_settings();
  bool tracked = false;
  for (int step = 0; step <= 400; ++step) {
    const double time = 0.1 * step;
    const double angle = 0.5 * time;  // 0.3 m/s on a circle of 0.6 m
    world.disc = std::array<double, 3>{1.6 + 0.6 * std::cos(angle), 0.6 * std::sin(angle), 0.25};
    tracker.update(world.scan(0.0, 0.0, 0.0, time), settings);
    for (const auto& t : tracker.tracks()) {
      tracked = tracked || (t.live && t.mover);
      EXPECT_FALSE(MoverTracker::patrols(t, settings)) << "t " << time;
    }
  }
  EXPECT_TRUE(tracked);
}

TEST(MoverTrackerPatrol, AKnownLaneMakesTheNextEpisodesMoverAPatrollerAtOnce) {
  Watcher w;
  w.run(0.0, 26.0);
  ASSERT_NE(w.patroller_track(), nullptr);
  bool known = false;
  for (const auto& lane : w.tracker.known_lanes())
    known = known || lane.used;
  EXPECT_TRUE(known);
  // A new episode (the tracks end, the lanes stay): a patroller again
  // within 3 s, before it could turn at both ends.
  w.tracker.reset();
  w.run(30.0, 33.0);
  EXPECT_NE(w.patroller_track(), nullptr);
  // Forgotten lanes: not within those 3 s.
  w.tracker.forget_lanes();
  w.tracker.reset();
  w.run(40.0, 43.0);
  EXPECT_EQ(w.patroller_track(), nullptr);
}

// adopt_episodes: a lane seen in one episode makes the next episode's
// mover a patroller at once only from the lane's second episode on.
TEST(MoverTrackerPatrol, AdoptEpisodesWaitsForALaneSeenInThatManyEpisodes) {
  Watcher w;
  w.settings.adopt_episodes = 2;
  w.run(0.0, 26.0);  // episode 1: seen turning at both ends, learnt
  ASSERT_NE(w.patroller_track(), nullptr);
  w.tracker.reset();
  w.run(30.0, 33.0);  // episode 2: the lane has 1 episode, no adoption
  EXPECT_EQ(w.patroller_track(), nullptr);
  w.run(33.1, 56.0);  // turned at both ends again: its lane's 2nd episode
  ASSERT_NE(w.patroller_track(), nullptr);
  w.tracker.reset();
  w.run(60.0, 63.0);  // episode 3: a patroller at once
  EXPECT_NE(w.patroller_track(), nullptr);
}

// With every lane slot taken, a new lane replaces the one last seen in the
// earliest episode, though the tracker's time of that sighting (it restarts
// with each episode) is the latest of all.
TEST(MoverTrackerPatrol, ANewLaneReplacesTheLaneLastSeenInTheEarliestEpisode) {
  Watcher w;
  const auto lane_at = [&w](double lane_x) {
    for (const auto& lane : w.tracker.known_lanes()) {
      if (lane.used && std::fabs(std::fabs(lane.axis_y) - 1.0) < 0.05 &&
          std::fabs(lane.anchor_x - lane_x) < 0.2)
        return true;
    }
    return false;
  };
  // Lane k at x = 1.5 + 0.5 k, watched from x = 0.5 k; lane 0 for 60 s,
  // the others for 26 s each, one episode each.
  for (std::size_t k = 0; k <= MoverTracker::kMaxLanes; ++k) {
    w.tracker.reset();
    w.x = 0.5 * static_cast<double>(k);
    w.patroller.lane_x = 1.5 + w.x;
    w.run(0.0, k == 0 ? 60.0 : 26.0);
    ASSERT_TRUE(lane_at(w.patroller.lane_x)) << "lane " << k;
  }
  EXPECT_FALSE(lane_at(1.5)) << "lane 0, seen first, is kept";
  for (std::size_t k = 1; k <= MoverTracker::kMaxLanes; ++k)
    EXPECT_TRUE(lane_at(1.5 + 0.5 * static_cast<double>(k))) << "lane " << k << " was replaced";
}

// A known lane whose ends a wall pulled in (keep_lanes_off) so that the
// patroller's fit has its middle beyond them is still the same lane: the
// fit merges into it and takes no slot of its own at each update (copies
// of one lane filled all eight slots in narrow_channel, README session
// 25). A lane pulled in to less than patrol_min_extent is forgotten.
TEST(MoverTrackerPatrol, ALanePulledInOffAWallKeepsOneSlot) {
  Watcher w;
  w.run(0.0, 26.0);
  ASSERT_NE(w.patroller_track(), nullptr);
  const auto used_lanes = [&w] {
    return std::count_if(w.tracker.known_lanes().begin(), w.tracker.known_lanes().end(),
                         [](const MoverTracker::KnownLane& lane) { return lane.used; });
  };
  ASSERT_EQ(used_lanes(), 1);
  // A wall above y = 0.3, then (more of it seen) above y = -0.1: the
  // lane's upper end comes down to about -0.2, below the fit's middle (0).
  w.tracker.keep_lanes_off([](double, double y) { return y > 0.3; }, 0.05, w.settings);
  w.run(26.1, 60.0, [&w] {
    w.tracker.keep_lanes_off([](double, double y) { return y > -0.1; }, 0.05, w.settings);
  });
  EXPECT_EQ(used_lanes(), 1);
  const MoverTracker::KnownLane* lane = nullptr;
  for (const auto& known : w.tracker.known_lanes()) {
    if (known.used)
      lane = &known;
  }
  ASSERT_NE(lane, nullptr);
  const double top = std::fmax(lane->anchor_y + lane->along_lo * lane->axis_y,
                               lane->anchor_y + lane->along_hi * lane->axis_y);
  EXPECT_LT(top, -0.1);
  // Above y = -0.35 too: about 0.2 m of lane is left, less than
  // patrol_min_extent.
  w.tracker.keep_lanes_off([](double, double y) { return y > -0.35; }, 0.05, w.settings);
  EXPECT_EQ(used_lanes(), 0);
}

// The first track in `tracker` that is a live mover, or nullptr.
const MoverTracker::Track* mover_track(const MoverTracker& tracker) {
  for (const auto& t : tracker.tracks()) {
    if (t.live && t.mover)
      return &t;
  }
  return nullptr;
}

TEST(MoverTrackerPatrol, AMoverThatTurnedAtOneEndOfAShortLineMayBecomeAPatroller) {
  Watcher w;  // the patroller turns at y = 0.6 at 6 s and at y = -0.6 at 12 s
  w.run(0.0, 5.0);
  ASSERT_NE(mover_track(w.tracker), nullptr);
  EXPECT_FALSE(MoverTracker::patrol_candidate(*mover_track(w.tracker), w.settings));
  w.run(5.1, 9.0);
  const MoverTracker::Track* t = mover_track(w.tracker);
  ASSERT_NE(t, nullptr);
  EXPECT_FALSE(MoverTracker::patrols(*t, w.settings));
  EXPECT_TRUE(MoverTracker::patrol_candidate(*t, w.settings));
  MoverTrackerSettings shorter = w.settings;
  shorter.patrol_candidate_extent = 0.8;  // its line: 1.2 m
  EXPECT_FALSE(MoverTracker::patrol_candidate(*t, shorter));
  MoverTrackerSettings plain = w.settings;
  plain.patrol = false;
  EXPECT_FALSE(MoverTracker::patrol_candidate(*t, plain));
  w.run(9.1, 26.0);  // turned at both ends: a patroller, no more a candidate
  ASSERT_NE(w.patroller_track(), nullptr);
  EXPECT_FALSE(MoverTracker::patrol_candidate(*w.patroller_track(), w.settings));
}

TEST(MoverTrackerPatrol, AMoverThatTurnedAtTheEndOfALongLaneIsNoCandidate) {
  // Along y = 1 from x = -1 to 1.5 and back at 0.3 m/s: 2.5 m seen before
  // its first turn (at 8.3 s).
  TestWorld world;
  world.wall_x = 20.0;
  MoverTracker tracker;
  const MoverTrackerSettings settings = patrol_settings();
  for (int step = 0; step <= 100; ++step) {
    const double time = 0.1 * step;
    const double travel = 0.3 * time;
    const double x = travel <= 2.5 ? -1.0 + travel : 1.5 - (travel - 2.5);
    world.disc = std::array<double, 3>{x, 1.0, 0.25};
    tracker.update(world.scan(0.0, 0.0, 0.0, time), settings);
  }
  const MoverTracker::Track* t = mover_track(tracker);
  ASSERT_NE(t, nullptr);
  ASSERT_NE(t->turned_lo, t->turned_hi);  // turned once
  EXPECT_FALSE(MoverTracker::patrol_candidate(*t, settings));
  MoverTrackerSettings longer = settings;
  longer.patrol_candidate_extent = 3.0;
  EXPECT_TRUE(MoverTracker::patrol_candidate(*t, longer));
}

// map_out with the patrol model keeps a patroller's readings out of the
// map, not those of a mover going straight on (another robot).
TEST(MoverTrackerPatrol, OnlyThePatrolModelsMoversRaysAreKeptOutOfTheMap) {
  Watcher w;
  w.run(0.0, 26.0);
  ASSERT_NE(w.patroller_track(), nullptr);
  EXPECT_NE(w.tracker.mover_rays(w.last, w.settings, true), 0U);
  TestWorld world;
  world.wall_x = 20.0;
  MoverTracker tracker;
  NavigationObservation last;
  for (int step = 0; step <= 60; ++step) {
    const double time = 0.1 * step;
    world.disc = std::array<double, 3>{1.2, -1.5 + 0.3 * time, 0.25};
    last = world.scan(0.0, 0.0, 0.0, time);
    tracker.update(last, w.settings);
  }
  ASSERT_NE(mover_track(tracker), nullptr);
  EXPECT_NE(tracker.mover_rays(last, w.settings), 0U);
  EXPECT_EQ(tracker.mover_rays(last, w.settings, true), 0U);
}

TEST(MoverTrackerPatrol, SettingsAreChecked) {
  MoverTrackerSettings s = patrol_settings();
  EXPECT_EQ(validate_movers(s), std::nullopt);
  s.patrol_growth = -0.1;
  EXPECT_NE(validate_movers(s), std::nullopt);
  s = patrol_settings();
  s.patrol_width = std::nan("");
  EXPECT_NE(validate_movers(s), std::nullopt);
  s = patrol_settings();
  s.patrol_candidate_extent = -0.5;
  EXPECT_NE(validate_movers(s), std::nullopt);
  s = patrol_settings();
  s.patrol_coast = -1.0;
  EXPECT_NE(validate_movers(s), std::nullopt);
}

// A robot 1.5 m before the patroller's lane, heading for (4, 0) across it
// (every primitive safe: no walls): it stands for the first 7 s (the
// tracker's first sight of the disc and its first turn, at 6 s), then
// drives with the gate's choice, or straight on where the gate leaves the
// choice to the learner.
struct GateRun {
  TestWorld world;
  Patroller patroller;
  MoverTracker tracker;
  MoverTrackerSettings settings = patrol_settings();
  CrossingGate gate;
  CrossingGateSettings gate_settings;
  double x = 0.0;
  double y = 0.0;
  double heading = 0.0;
  double closest = 1e9;  // m between the robot's and the disc's centres
  int holds = 0;
  int engaged = 0;
  double crossed_at = -1.0;

  GateRun() {
    world.wall_x = 20.0;
    gate_settings.enabled = true;
  }
  void run(double end_time) {
    VelocityCommand command{};
    for (int step = 0; 0.1 * step <= end_time + 1e-9; ++step) {
      const double time = 0.1 * step;
      world.disc = patroller.disc(time);
      closest = std::fmin(closest, std::hypot(x - patroller.lane_x, y - patroller.y_at(time)));
      const NavigationObservation o = world.scan(x, y, heading, time);
      tracker.update(o, settings);
      if (step % 5 == 0) {
        const GateChoice choice =
            gate.decide(o, 4.0, 0.0, tracker, settings, kAll, 0.5, 2.0, 0.5, gate_settings);
        engaged += choice.engaged ? 1 : 0;
        holds += choice.engaged && choice.hold ? 1 : 0;
        // Not engaged: the learner's place; here it drives on towards the goal.
        command = choice.engaged ? choice.command : VelocityCommand{0.5, -heading};
        if (time < 7.0)
          command = {};
      }
      heading += command.omega * 0.1;
      x += command.v * 0.1 * std::cos(heading);
      y += command.v * 0.1 * std::sin(heading);
      if (crossed_at < 0.0 && x > patroller.lane_x + 0.7)
        crossed_at = time;
    }
  }
};

TEST(CrossingGate, WaitsForThePatrollerAndCrossesItsLaneWithoutContact) {
  GateRun run;
  run.run(60.0);
  EXPECT_GT(run.crossed_at, 0.0);
  EXPECT_LT(run.crossed_at, 45.0);
  EXPECT_GT(run.holds, 0);                 // it waited (watching, then for the window)
  EXPECT_GT(run.closest, 0.2 + 0.25);      // never in contact
  EXPECT_GT(run.x, run.patroller.lane_x);  // and went on
}

// Just inside the widened lane (0.35 m before the lane's line; widened
// by the robot's and the assumed mover's radii, 0.5 m), facing across it, with the patroller
// coming down towards the robot's way (0.5 m up, 2.5 s away): driving
// through would meet it, so the gate backs out in reverse, without a turn
// on the spot in the lane.
TEST(CrossingGate, InTheLaneItBacksOutInReverseWhenThroughIsNotClear) {
  Watcher w;
  w.run(0.0, 30.4);
  ASSERT_NE(w.patroller_track(), nullptr);
  const double time = 30.5;  // the patroller at y = 0.5, going down
  ASSERT_NEAR(w.patroller.y_at(time), 0.5, 1e-9);
  w.world.disc = w.patroller.disc(time);
  const NavigationObservation o = w.world.scan(1.15, 0.0, 0.0, time);
  w.tracker.update(o, w.settings);
  CrossingGate gate;
  CrossingGateSettings gate_settings;
  gate_settings.enabled = true;
  const GateChoice choice =
      gate.decide(o, 4.0, 0.0, w.tracker, w.settings, kAll, 0.5, 2.0, 0.5, gate_settings);
  EXPECT_TRUE(gate.crossing());
  EXPECT_TRUE(choice.engaged);
  EXPECT_LT(choice.command.v, 0.0);
  EXPECT_EQ(choice.command.omega, 0.0);
}

TEST(CrossingGate, WithoutMoversItLeavesTheChoiceToTheLearner) {
  TestWorld world;
  world.wall_x = 20.0;
  MoverTracker tracker;
  const MoverTrackerSettings settings = patrol_settings();
  CrossingGate gate;
  CrossingGateSettings gate_settings;
  gate_settings.enabled = true;
  for (int step = 0; step < 100; ++step) {
    const NavigationObservation o = world.scan(0.05 * step, 0.0, 0.0, 0.1 * step);
    tracker.update(o, settings);
    EXPECT_FALSE(
        gate.decide(o, 6.0, 0.0, tracker, settings, kAll, 0.5, 2.0, 0.5, gate_settings).engaged)
        << "step " << step;
  }
}

// Watching holds the robot for a mover that may become a patroller, not
// for one crossing its way on a straight line (another robot, a mover on a
// long lane): that one is left to the shield and the learner.
TEST(CrossingGate, ItWatchesAMoverThatMayPatrolButNotOneGoingStraightOn) {
  const MoverTrackerSettings settings = patrol_settings();
  CrossingGateSettings gate_settings;
  gate_settings.enabled = true;
  const auto holds_while = [&](const auto& disc_at) {
    TestWorld world;
    world.wall_x = 20.0;
    MoverTracker tracker;
    CrossingGate gate;
    int holds = 0;
    for (int step = 0; step <= 100; ++step) {
      const double time = 0.1 * step;
      world.disc = disc_at(time);
      const NavigationObservation o = world.scan(0.0, 0.0, 0.0, time);
      tracker.update(o, settings);
      const GateChoice choice =
          gate.decide(o, 4.0, 0.0, tracker, settings, kAll, 0.5, 2.0, 0.5, gate_settings);
      holds += choice.engaged && choice.hold ? 1 : 0;
    }
    return holds;
  };
  const Patroller patroller;  // turns at 6 s: a candidate from then on
  EXPECT_GT(holds_while([&](double time) { return patroller.disc(time); }), 0);
  // Across the way at x = 1.2 from y = -1.5 upwards at 0.3 m/s, never
  // turning.
  EXPECT_EQ(holds_while([](double time) {
              return std::array<double, 3>{1.2, -1.5 + 0.3 * time, 0.25};
            }),
            0);
}

// Beside the top end of the patroller's lane (it turns at (1.5, 0.6)),
// 0.56 m from that turn, with the way leading off at 50 degrees to the
// lane: neither across the lane nor along it, so no plan, and standing is
// not clear of the tracker's reach of the patroller (robot, assumed mover
// radius and clearance: 0.6 m) as it comes up. Without the escape the
// gate leaves the choice to the learner; with it the gate drives the robot
// away, and it keeps the tracker's reach of the patroller over its turn.
TEST(CrossingGate, NextToALaneWithNoPlanItEscapesClearOfThePatroller) {
  const auto run = [](bool escape, bool& engaged) {
    Watcher w;
    w.run(0.0, 26.4);  // the patroller at y = -0.1 going up, at its turn at 30 s
    EXPECT_NE(w.patroller_track(), nullptr);
    CrossingGate gate;
    CrossingGateSettings gate_settings;
    gate_settings.enabled = true;
    gate_settings.escape = escape;
    double x = 1.9;
    double y = 1.0;
    double heading = 0.5 * kPi;
    double closest = 1e9;
    VelocityCommand command{};
    for (int step = 265; step <= 340; ++step) {
      const double time = 0.1 * step;
      w.world.disc = w.patroller.disc(time);
      closest = std::fmin(closest, std::hypot(x - 1.5, y - w.patroller.y_at(time)));
      const NavigationObservation o = w.world.scan(x, y, heading, time);
      w.tracker.update(o, w.settings);
      if (step % 5 == 0) {
        const double way_x = x - 4.0 * std::sin(50.0 * kPi / 180.0);
        const double way_y = y + 4.0 * std::cos(50.0 * kPi / 180.0);
        const GateChoice choice =
            gate.decide(o, way_x, way_y, w.tracker, w.settings, kAll, 0.5, 2.0, 0.5, gate_settings);
        engaged = engaged || choice.engaged;
        command = choice.engaged ? choice.command : VelocityCommand{};  // else: standing
      }
      heading += command.omega * 0.1;
      x += command.v * 0.1 * std::cos(heading);
      y += command.v * 0.1 * std::sin(heading);
    }
    return closest;
  };
  bool engaged = false;
  const double standing = run(false, engaged);
  EXPECT_FALSE(engaged);  // left to the learner at every decision
  EXPECT_LT(standing, 0.2 + 0.3 + 0.1);
  engaged = false;
  const double escaping = run(true, engaged);
  EXPECT_TRUE(engaged);
  EXPECT_GT(escaping, 0.2 + 0.3 + 0.1);
}

// Beside a patroller going along the way (at y = 0.5 between x = 0 and 2,
// 0.3 m/s), on the side line below it: the gate drives the robot along.
// A way point that wavers towards the lane (56 degrees off it, as a way
// along the middle of a channel does next to the robot) does not make the
// gate take the lane for one to cross while the robot is beside it; a gate
// that was not beside it takes it for one.
TEST(CrossingGate, BesideALaneAWaveringWayDoesNotMakeItCrossTheLane) {
  TestWorld world;
  world.wall_x = 20.0;
  MoverTracker tracker;
  const MoverTrackerSettings settings = patrol_settings();
  const auto disc_x = [](double time) {
    const double phase = std::fmod(0.3 * time, 4.0);
    return phase <= 2.0 ? phase : 4.0 - phase;
  };
  const double x = 0.4;
  const double y = 0.5 - (0.2 + 0.3 + 0.1 + 0.05);  // on the side line
  NavigationObservation o;
  for (int step = 0; step <= 300; ++step) {
    const double time = 0.1 * step;
    world.disc = std::array<double, 3>{disc_x(time), 0.5, 0.25};
    o = world.scan(x, y, 0.0, time);
    tracker.update(o, settings);
  }
  bool patrolled = false;
  for (const auto& t : tracker.tracks())
    patrolled = patrolled || MoverTracker::patrols(t, settings);
  ASSERT_TRUE(patrolled);
  CrossingGateSettings gate_settings;
  gate_settings.enabled = true;
  const double waver_x = x + 0.3;
  const double waver_y = y + 0.3 * std::tan(56.0 * kPi / 180.0);
  CrossingGate beside;
  const GateChoice along =
      beside.decide(o, x + 3.0, y, tracker, settings, kAll, 0.5, 2.0, 0.5, gate_settings);
  ASSERT_TRUE(along.engaged);
  const GateChoice kept =
      beside.decide(o, waver_x, waver_y, tracker, settings, kAll, 0.5, 2.0, 0.5, gate_settings);
  CrossingGate fresh;
  const GateChoice crossing =
      fresh.decide(o, waver_x, waver_y, tracker, settings, kAll, 0.5, 2.0, 0.5, gate_settings);
  EXPECT_TRUE(kept.engaged);
  EXPECT_EQ(kept.hold, along.hold);
  EXPECT_EQ(kept.command.v, along.command.v);
  EXPECT_EQ(kept.command.omega, along.command.omega);
  EXPECT_FALSE(crossing.engaged && crossing.command.v == along.command.v &&
               crossing.command.omega == along.command.omega);
}

// unseen_wait: in a new episode the patroller's lane is known (seen in
// unseen_episodes episodes) but the patroller is out of sight. Just before
// the widened lane the gate holds the robot for unseen_wait s, then leaves
// the choice to the learner until the robot leaves that place; farther
// back, in the lane, with unseen_wait 0, or with a lane seen in fewer
// episodes or not in the last unseen_recent, it leaves it to the learner at
// once.
TEST(CrossingGate, BeforeAKnownLaneWhosePatrollerIsNotSeenItWaitsUnseenWait) {
  Watcher w;
  w.run(0.0, 26.0);
  ASSERT_NE(w.patroller_track(), nullptr);
  for (int episode = 1; episode < 3; ++episode) {  // two more episodes that see it
    w.tracker.reset();
    w.run(30.0 * episode, 30.0 * episode + 3.0);
  }
  std::uint32_t episodes = 0;
  for (const auto& lane : w.tracker.known_lanes())
    episodes = lane.used ? std::max(episodes, lane.episodes) : episodes;
  ASSERT_EQ(episodes, 3U);
  w.tracker.reset();  // a new episode: the lane stays known
  w.world.disc = {50.0, 50.0, 0.25};
  // The widened lane begins 0.2 + 0.3 + 0.1 m before x = 1.5.
  const auto holds_at = [&w](double x, double unseen_wait, double from, double to,
                             std::uint32_t unseen_episodes = 3, std::uint32_t unseen_recent = 0) {
    CrossingGate gate;
    CrossingGateSettings gate_settings;
    gate_settings.enabled = true;
    gate_settings.unseen_wait = unseen_wait;
    gate_settings.unseen_episodes = unseen_episodes;
    gate_settings.unseen_recent = unseen_recent;
    int holds = 0;
    int decisions = 0;
    for (double time = from; time <= to + 1e-9; time += 0.5) {
      const NavigationObservation o = w.world.scan(x, 0.0, 0.0, time);
      w.tracker.update(o, w.settings);
      const GateChoice choice =
          gate.decide(o, 4.0, 0.0, w.tracker, w.settings, kAll, 0.5, 2.0, 0.5, gate_settings);
      EXPECT_TRUE(!choice.engaged || choice.hold) << "x " << x << " time " << time;
      holds += choice.engaged ? 1 : 0;
      ++decisions;
    }
    return std::pair{holds, decisions};
  };
  const auto [held, decisions] = holds_at(0.7, 6.0, 100.0, 110.0);
  EXPECT_EQ(held, 13) << "held from 100 s to 106 s of " << decisions;
  EXPECT_EQ(holds_at(0.7, 0.0, 120.0, 122.0).first, 0) << "off";
  EXPECT_EQ(holds_at(0.7, 6.0, 125.0, 127.0, 4).first, 0) << "seen in too few episodes";
  EXPECT_EQ(holds_at(0.2, 6.0, 130.0, 132.0).first, 0) << "not yet near the lane";
  EXPECT_EQ(holds_at(1.2, 6.0, 140.0, 142.0).first, 0) << "in the lane: the shield's";
  // unseen_recent: last seen in episode 2, this is episode 3, then 5.
  EXPECT_GT(holds_at(0.7, 6.0, 150.0, 152.0, 3, 1).first, 0) << "seen in the last episode";
  w.tracker.reset();
  w.tracker.reset();
  EXPECT_EQ(holds_at(0.7, 6.0, 160.0, 162.0, 3, 2).first, 0) << "not seen in the last 2";
  EXPECT_GT(holds_at(0.7, 6.0, 170.0, 172.0, 3, 3).first, 0) << "seen in the last 3";
}

TEST(CrossingGate, SettingsAreChecked) {
  EXPECT_EQ(validate_crossing_gate(CrossingGateSettings{}), std::nullopt);
  CrossingGateSettings s;
  s.engage_distance = -1.0;
  EXPECT_NE(validate_crossing_gate(s), std::nullopt);
  s = CrossingGateSettings{};
  s.longest_wait = 61.0;
  EXPECT_NE(validate_crossing_gate(s), std::nullopt);
  s = CrossingGateSettings{};
  s.watch_time = std::nan("");
  EXPECT_NE(validate_crossing_gate(s), std::nullopt);
  s = CrossingGateSettings{};
  s.escape_stand = 11.0;
  EXPECT_NE(validate_crossing_gate(s), std::nullopt);
  s = CrossingGateSettings{};
  s.unseen_wait = -1.0;
  EXPECT_NE(validate_crossing_gate(s), std::nullopt);
  s = CrossingGateSettings{};
  s.escape_near = -0.5;
  EXPECT_NE(validate_crossing_gate(s), std::nullopt);

  // The navigator needs what the gate builds on.
  NavigatorSettings n = default_navigator_settings();
  n.crossing_gate.enabled = true;
  EXPECT_NE(XcsNavigator<4096>::validate(n), std::nullopt);  // movers off
  n.movers.enabled = true;
  enable_crossing_gate(n);
  EXPECT_EQ(XcsNavigator<4096>::validate(n), std::nullopt);
  n.guidance.enabled = false;
  EXPECT_NE(XcsNavigator<4096>::validate(n), std::nullopt);
}

// The navigator with the gate, driving across the patroller's lane towards
// its goal again and again: the gate chooses at some decisions, and a
// decision step allocates nothing.
TEST(CrossingGate, ANavigatorsDecisionWithTheGateAllocatesNothing) {
  NavigatorSettings settings = default_navigator_settings();
  settings.movers.enabled = true;
  enable_crossing_gate(settings);
  settings.xcs.seed = 3;
  ASSERT_EQ(XcsNavigator<4096>::validate(settings), std::nullopt);
  auto navigator = std::make_unique<XcsNavigator<4096>>(settings);
  TestWorld world;
  world.wall_x = 6.0;
  const Patroller patroller;
  double x = 0.0;
  double y = 0.0;
  double heading = 0.0;
  double time = 0.0;
  int banded_episodes = 0;
  int wide_bands = 0;
  const auto observe = [&] {
    world.disc = patroller.disc(time);
    NavigationObservation o = world.scan(x, y, heading, time);
    o.goal_x = 4.0;
    o.goal_y = 0.0;
    return o;
  };
  navigator->start_episode(observe());
  const auto drive = [&](int decisions) {
    for (int k = 0; k < decisions; ++k) {
      time += 0.5;
      const VelocityCommand c = navigator->decide(observe(), XcsMode::kExplore);
      heading += c.omega * 0.5;
      x += c.v * 0.5 * std::cos(heading);
      y += c.v * 0.5 * std::sin(heading);
      if (x > 3.5 || std::fabs(y) > 2.0 || x < -1.0) {  // a new episode from the start
        navigator->end_episode();
        x = 0.0;
        y = 0.0;
        heading = 0.0;
        navigator->start_episode(observe());
        // The patroller's lane, seen in several episodes, lately: a band
        // of the robot's map (GuidanceSettings::lane_cost), its line
        // x = 1.5 from y = -0.6 to 0.6 widened by the robot's radius and
        // the assumed mover's (0.5 m).
        const auto& map = navigator->guidance_map();
        if (map.in_lane_band(1.5, 0.0))
          ++banded_episodes;
        if (map.in_lane_band(2.3, 0.0) || map.in_lane_band(1.5, 1.5))
          ++wide_bands;
      }
    }
  };
  drive(2000);
  const std::uint64_t gated_before = navigator->gated_decisions();
  const long before = swarm::testing::heap_operations();
  drive(2000);
  EXPECT_EQ(swarm::testing::heap_operations() - before, 0);
  EXPECT_GT(navigator->gated_decisions(), gated_before);
  EXPECT_GT(banded_episodes, 10);
  EXPECT_EQ(wide_bands, 0);
}

}  // namespace
}  // namespace swarm::core
