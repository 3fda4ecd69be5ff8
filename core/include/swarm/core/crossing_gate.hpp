// The crossing gate: how a robot gets past movers that go to and fro
// (patrollers, mover_tracker.hpp's patrol model) when its way crosses their
// lanes or runs along them. A reflex beside the learner, like the shield:
// while the gate chooses, the learner is not asked. Its commands are a
// stand, a turn on the spot, or a drive at full speed (slow where the
// static shield allows only the slow forward) steering onto a target within
// one decision period. Fixed memory, allocation-free. In order:
//
// Crossing. Engaged when the line from the robot towards its guidance point
// meets a patroller's lane at more than 45 degrees (the segment between its
// turns, widened by both radii and the gate's `clearance`: `reach`, the
// distance its timing keeps; session 22's lanes were widened by the tracker's
// clearance, 0.1 m more than the timing asked for), the robot is at most
// `engage_distance` before the widened lane and has not passed it. Plans: for
// crossing places c every kPlaceStep m along the lane (and 0.3 m beyond its
// ends), an entry E(c) and an exit X(c), `margin` outside the widened lane on
// either side; the robot turns to E, drives to it at full speed, waits w (0 to
// `longest_wait` s by kWaitStep), turns to X and drives through. A plan is
// feasible when its straight legs keep the robot's centre `static_clearance`
// beyond its radius from every reading that is not a mover's, and the tracker's
// prediction (MoverTracker::margin_at, with the gate's `clearance`) keeps it
// clear of every mover at every tenth of a second, also kSlack s early or late.
// An entry or exit in the lane of a patroller going along the way costs
// kBandPenalty s. The gate follows the feasible plan that leaves first, keeping
// the place it chose before unless another leaves kKeepPlan s sooner
// (replanning that flips between places never gets there): it drives to E,
// waits there facing X, or drives through. In the widened lane it drives
// straight through, or backs out (in reverse when it faces across the lane: no
// turn on the spot in the lane), whichever is clear (when none is, the one with
// the most room). Without a feasible plan it holds still when standing is clear
// of every mover over the tracker's horizon, and otherwise escapes (below) or
// leaves the choice to the shield and the learner.
//
// Unseen. The way crosses a known lane (MoverTracker::known_lanes, kept from
// earlier episodes, its patroller seen in `unseen_episodes` of them and in one
// of the last `unseen_recent`) ahead, and no patroller of it is tracked now (at
// a lane's end by a wall, hidden by another robot, or a new track not yet a
// mover): the robot holds (standing clear) within `unseen_approach` of the
// widened lane for up to `unseen_wait` s, time for the tracker to find the
// patroller, then the choice is the learner's until it leaves that place.
//
// Watching. A mover that may become a patroller (MoverTracker::
// patrol_candidate: seen turning back at one end of a short line), moving
// across the way, whose line of motion the robot's next `watch_step` m would
// come within `reach` of, holds the robot (standing clear) for up to
// `watch_time` s after it became a mover: time to see it turn at the other end.
// Other robots and movers on long lanes or loops are left to the shield.
//
// Beside. A patroller's lane that runs along the way next to the robot: the
// robot drives onto the side line (the lane's line offset by reach + margin, on
// the side that keeps the static clearance, its own side first) and along it
// until past the lane's far turn; moving onto it is timed like a crossing, and
// without a clear move it holds (standing clear) or the learner chooses. The
// way runs along a lane within 45 degrees of it, and within 60 degrees of the
// lane the robot was beside at the last decision: a way along the middle of a
// channel wavers next to the robot (its point is near), and a lane along the
// channel is not one to cross towards the wall.
//
// Escape. When none of the above chooses, a patroller or a patrol candidate is
// within `escape_near` and standing is not clear of the movers over the
// tracker's horizon (the learner's primitives look 2 s ahead and turn on the
// spot there, in a pocket between a lane's end and the next lane, until the
// patroller comes), the gate drives to a place nearby (kEscapeDirections
// directions, kEscapeReach and twice that away, or straight back in reverse)
// whose drive and a stand of `escape_stand` s there keep clear of every mover;
// the most margin (up to kEscapeEnough), then the nearest to the way's point.
// None clear: the shield and the learner.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <numbers>
#include <optional>
#include <string>

#include "swarm/core/mover_tracker.hpp"
#include "swarm/core/navigation_encoding.hpp"

namespace swarm::core {

struct CrossingGateSettings {
  bool enabled = false;            // NavigatorSettings::crossing_gate (needs movers.patrol)
  double engage_distance = 1.6;    // m from the robot to the widened lane
  double static_clearance = 0.13;  // m beyond the robot's radius from the readings
  double margin = 0.05;            // m between the widened lane and E or X
  double longest_wait = 10.0;      // s a plan may wait at its entry
  double entry_tolerance = 0.12;   // m: the robot is at E
  double clearance = 0.0;          // m beyond both radii from a mover (the tracker's: clearance)
  // Watching: a mover that may become a patroller (MoverTracker::
  // patrol_candidate), moving across the way,
  // whose line of motion the robot's next `watch_step` m along the way
  // would come within both radii and the clearance of (its line out to
  // `watch_travel` s of its travel each way), holds the robot (standing
  // clear) for up to `watch_time` s after the track became a mover: time
  // to see it turn at the other end.
  double watch_time = 12.0;   // s
  double watch_step = 1.0;    // m
  double watch_travel = 4.0;  // s
  // Escape: within `escape_near` m of a patroller (or a patrol candidate),
  // with no plan and standing not clear of the movers, the gate drives to
  // the nearby place whose drive and a stand of `escape_stand` s there keep
  // clear of them (file comment). Off: the shield and the learner.
  bool escape = true;
  double escape_near = 1.5;   // m from the robot to the mover's centre
  double escape_stand = 2.0;  // s standing at the place after the drive
  // Unseen: the way crosses a known lane (MoverTracker::known_lanes) ahead
  // and no patroller of it is tracked now (hidden by a wall or another
  // robot, or not yet a mover again): the robot holds (standing clear)
  // within `unseen_approach` m before the widened lane for up to
  // `unseen_wait` s, time for the tracker to find the patroller, then
  // the learner chooses until it leaves. 0: off.
  double unseen_wait = 6.0;      // s
  double unseen_approach = 0.4;  // m before the widened lane
  // Only lanes whose patroller was seen in this many episodes (KnownLane::
  // episodes): a lane that another robot going to and fro made once does
  // not hold the robots (it cost `static`, which has no movers, 30 steps an
  // episode; README, session 23).
  std::uint32_t unseen_episodes = 3;
  // And only lanes whose patroller was seen in one of the last
  // `unseen_recent` episodes before this one (KnownLane::last_episode): a
  // true patroller's lane near the way is seen in nearly every episode, one
  // that other robots made now and then, seldom. 0: any.
  std::uint32_t unseen_recent = 0;
};

inline std::optional<std::string> validate_crossing_gate(const CrossingGateSettings& s) {
  for (const double v : {s.engage_distance, s.static_clearance, s.margin, s.longest_wait,
                         s.entry_tolerance, s.clearance, s.watch_time, s.watch_step, s.watch_travel,
                         s.escape_near, s.escape_stand, s.unseen_wait, s.unseen_approach}) {
    if (!std::isfinite(v) || !(v >= 0.0))
      return std::string("crossing_gate: every distance and time must be a finite number >= 0");
  }
  if (s.longest_wait > 60.0)
    return std::string("crossing_gate.longest_wait must be at most 60 s");
  if (s.escape_stand > 10.0)
    return std::string("crossing_gate.escape_stand must be at most 10 s");
  return std::nullopt;
}

struct GateChoice {
  bool engaged = false;  // the gate chooses at this decision
  bool hold = false;     // stand still (command 0, 0)
  // The command: a turn on the spot or a drive at full speed, each steering
  // onto its target within one decision period.
  VelocityCommand command{};
};

class CrossingGate {
 public:
  void reset() noexcept {
    crossing_ = false;
    chosen_ = false;
    beside_ = false;
    unseen_ = false;
    unseen_spent_ = false;
  }

  // The gate's choice for a robot at `o` whose way leads to (way_x, way_y);
  // `safe`: the static shield's primitives (navigation_encoding.hpp).
  GateChoice decide(const NavigationObservation& o, double way_x, double way_y,
                    const MoverTracker& tracker, const MoverTrackerSettings& ms, std::uint64_t safe,
                    double max_speed, double max_turn_rate, double decision_period,
                    const CrossingGateSettings& s) noexcept {
    const GateChoice choice =
        choose(o, way_x, way_y, tracker, ms, safe, max_speed, max_turn_rate, decision_period, s);
    if (choice.engaged || !s.escape || !near_patroller(o, tracker, ms, s) ||
        standing_clear(o, tracker, ms))
      return choice;
    // Next to a patroller's lane, not clear where it stands, and no plan:
    // away to a place clear of the movers (file comment).
    collect_static_points(o, tracker, ms);
    return escape(o, way_x, way_y, tracker, ms,
                  Steering{safe, max_speed, 0.75 * max_turn_rate, decision_period}, s);
  }

  bool crossing() const noexcept { return crossing_; }

  // Whether a known lane is a patroller's, as far as the unseen hold and
  // the map's lane bands (GuidanceSettings::lane_cost) go: its patroller
  // seen in unseen_episodes episodes, the last of them one of the last
  // unseen_recent.
  static bool established(const MoverTracker& tracker, const MoverTracker::KnownLane& known,
                          const CrossingGateSettings& s) noexcept {
    return known.used && known.episodes >= s.unseen_episodes &&
           (s.unseen_recent == 0 || tracker.episode() - known.last_episode <= s.unseen_recent);
  }

 private:
  GateChoice choose(const NavigationObservation& o, double way_x, double way_y,
                    const MoverTracker& tracker, const MoverTrackerSettings& ms, std::uint64_t safe,
                    double max_speed, double max_turn_rate, double decision_period,
                    const CrossingGateSettings& s) noexcept {
    GateChoice out;
    const Lane lane = lane_ahead(o, way_x, way_y, tracker, ms, s);
    if (lane.found)
      beside_ = false;
    if (!lane.found) {
      crossing_ = false;
      chosen_ = false;
      // A mover that may become a patroller crossing ahead first: wait and
      // watch it.
      if (watches(o, way_x, way_y, tracker, ms, s) && standing_clear(o, tracker, ms)) {
        out.engaged = true;
        out.hold = true;
        return out;
      }
      // A known lane ahead whose patroller is not seen now: wait for it.
      if (unseen_lane_ahead(o, way_x, way_y, tracker, ms, s)) {
        if (!unseen_) {
          unseen_ = true;
          unseen_since_ = o.time;
        }
        if (!unseen_spent_ && o.time - unseen_since_ > s.unseen_wait)
          unseen_spent_ = true;
        if (!unseen_spent_ && standing_clear(o, tracker, ms)) {
          out.engaged = true;
          out.hold = true;
          return out;
        }
      } else {
        unseen_ = false;
        unseen_spent_ = false;
      }
      const Lane along = lane_along(o, way_x, way_y, tracker, ms, s);
      beside_ = along.found;
      if (!along.found)
        return out;
      beside_ax_ = along.ax;
      beside_ay_ = along.ay;
      beside_ox_ = along.ox;
      beside_oy_ = along.oy;
      collect_static_points(o, tracker, ms);
      return beside(o, along, tracker, ms,
                    Steering{safe, max_speed, 0.75 * max_turn_rate, decision_period}, s);
    }
    collect_static_points(o, tracker, ms);
    const double turn_rate = 0.75 * max_turn_rate;  // the turns on the spot (command_for)
    const double outside = lane.reach + s.margin;
    const double robot_depth = (o.x - lane.ox) * lane.nx + (o.y - lane.oy) * lane.ny;
    crossing_ = robot_depth > -lane.reach;  // in the widened lane: through, or back out
    double best_exit = std::numeric_limits<double>::infinity();
    double best_ex = 0.0;
    double best_ey = 0.0;
    double best_xx = 0.0;
    double best_xy = 0.0;
    double best_wait = 0.0;
    double kept_exit = std::numeric_limits<double>::infinity();
    double kept_ex = 0.0;
    double kept_ey = 0.0;
    double kept_xx = 0.0;
    double kept_xy = 0.0;
    double kept_wait = 0.0;
    if (crossing_) {
      chosen_ = false;
      // In the lane: only through, straight across from where it is.
      const double xx = o.x + (outside + s.margin - robot_depth) * lane.nx;
      const double xy = o.y + (outside + s.margin - robot_depth) * lane.ny;
      if (feasible_leg(o, o.x, o.y, xx, xy, s) &&
          timed_clear(o, tracker, ms, o.x, o.y, o.heading, o.x, o.y, 0.0, xx, xy, max_speed,
                      turn_rate, s.clearance, best_exit)) {
        best_ex = o.x;
        best_ey = o.y;
        best_xx = xx;
        best_xy = xy;
      } else {
        // Back out to the entry side: in reverse when the robot faces
        // across the lane (a turn on the spot in the lane is what lets the
        // mover come), else turning back and driving straight out.
        const double reverse_speed = kReverseShare * max_speed;
        const double facing = std::cos(o.heading) * lane.nx + std::sin(o.heading) * lane.ny;
        const bool can_reverse = facing > kReverseFacing;
        const double reverse = can_reverse ? (outside + robot_depth) / facing : 0.0;
        const double rx = o.x - reverse * std::cos(o.heading);
        const double ry = o.y - reverse * std::sin(o.heading);
        const double behind = o.heading + std::numbers::pi;
        double back = 0.0;
        const bool reverse_ok = can_reverse && feasible_leg(o, o.x, o.y, rx, ry, s);
        if (reverse_ok && timed_clear(o, tracker, ms, o.x, o.y, behind, rx, ry, 0.0, rx, ry,
                                      reverse_speed, turn_rate, s.clearance, back))
          return reversing(reverse_speed);
        const double bx = o.x - (outside + robot_depth) * lane.nx;
        const double by = o.y - (outside + robot_depth) * lane.ny;
        const Steering steering{safe, max_speed, turn_rate, decision_period};
        if (feasible_leg(o, o.x, o.y, bx, by, s) &&
            timed_clear(o, tracker, ms, o.x, o.y, o.heading, bx, by, 0.0, bx, by, max_speed,
                        turn_rate, s.clearance, back))
          return steer(o, bx, by, steering);
        // None is clear: the one that keeps the most room.
        constexpr double kNone = -std::numeric_limits<double>::infinity();
        const bool through_ok = feasible_leg(o, o.x, o.y, xx, xy, s);
        const bool back_ok = feasible_leg(o, o.x, o.y, bx, by, s);
        const double through = through_ok ? timed_least(o, tracker, ms, o.heading, xx, xy,
                                                        max_speed, turn_rate, s.clearance)
                                          : kNone;
        const double backing = back_ok ? timed_least(o, tracker, ms, o.heading, bx, by, max_speed,
                                                     turn_rate, s.clearance)
                                       : kNone;
        const double reversed = reverse_ok ? timed_least(o, tracker, ms, behind, rx, ry,
                                                         reverse_speed, turn_rate, s.clearance)
                                           : kNone;
        if (through_ok || back_ok || reverse_ok) {
          if (through >= backing && through >= reversed)
            return steer(o, xx, xy, steering);
          return reversed >= backing ? reversing(reverse_speed) : steer(o, bx, by, steering);
        }
      }
    } else {
      const int places = static_cast<int>(std::floor((lane.hi - lane.lo + 0.6) / kPlaceStep));
      for (int place = 0; place <= places && place < kMostPlaces; ++place) {
        const double c = lane.lo - 0.3 + kPlaceStep * place;
        const double px = lane.ox + c * lane.ax;
        const double py = lane.oy + c * lane.ay;
        const double ex = px - outside * lane.nx;
        const double ey = py - outside * lane.ny;
        const double xx = px + (outside + s.margin) * lane.nx;
        const double xy = py + (outside + s.margin) * lane.ny;
        if (!feasible_leg(o, o.x, o.y, ex, ey, s) || !feasible_leg(o, ex, ey, xx, xy, s))
          continue;
        // An entry or exit in the lane of a patroller going along the way
        // is a last resort.
        const double penalty = in_along_band(o, ex, ey, way_x, way_y, tracker, ms, s) ||
                                       in_along_band(o, xx, xy, way_x, way_y, tracker, ms, s)
                                   ? kBandPenalty
                                   : 0.0;
        const bool kept_place = chosen_ && std::hypot(ex - chosen_x_, ey - chosen_y_) < kSamePlace;
        const int waits = static_cast<int>(std::floor(s.longest_wait / kWaitStep + 1e-9));
        for (int step = 0; step <= waits; ++step) {
          const double w = kWaitStep * step;
          // A plan's exit grows with its wait: once it is no sooner than the
          // best (and, at the place kept, than the kept plan's), no longer
          // wait here can be chosen, so its timing is not checked.
          const double planned =
              plan_exit(o.x, o.y, o.heading, ex, ey, w, xx, xy, max_speed, turn_rate) + penalty;
          if (planned >= best_exit && (!kept_place || planned >= kept_exit))
            break;
          double exit = 0.0;
          if (timed_clear(o, tracker, ms, o.x, o.y, o.heading, ex, ey, w, xx, xy, max_speed,
                          turn_rate, s.clearance, exit)) {
            exit += penalty;
            if (exit < best_exit) {
              best_exit = exit;
              best_ex = ex;
              best_ey = ey;
              best_xx = xx;
              best_xy = xy;
              best_wait = w;
            }
            if (kept_place && exit < kept_exit) {
              kept_exit = exit;
              kept_ex = ex;
              kept_ey = ey;
              kept_xx = xx;
              kept_xy = xy;
              kept_wait = w;
            }
            break;  // a longer wait for this place leaves later
          }
        }
      }
      // The place chosen before, unless another leaves kKeepPlan s sooner
      // (replanning that flips between places never gets there).
      if (kept_exit <= best_exit + kKeepPlan) {
        best_exit = kept_exit;
        best_ex = kept_ex;
        best_ey = kept_ey;
        best_xx = kept_xx;
        best_xy = kept_xy;
        best_wait = kept_wait;
      }
      chosen_ = std::isfinite(best_exit);
      chosen_x_ = best_ex;
      chosen_y_ = best_ey;
    }
    if (!std::isfinite(best_exit)) {
      // No plan: hold when standing is clear, else the shield's escape.
      if (!crossing_ && standing_clear(o, tracker, ms)) {
        out.engaged = true;
        out.hold = true;
      }
      return out;
    }
    const Steering steering{safe, max_speed, turn_rate, decision_period};
    const bool at_entry = std::hypot(best_ex - o.x, best_ey - o.y) <= s.entry_tolerance;
    if (!crossing_ && !at_entry)
      return steer(o, best_ex, best_ey, steering);
    if (!crossing_ && best_wait > 0.25) {
      // At the entry, waiting: face the exit, then stand.
      if (std::fabs(bearing_to(o, best_xx, best_xy)) > kFacing)
        return steer(o, best_xx, best_xy, steering);
      out.engaged = true;
      out.hold = true;
      return out;
    }
    return steer(o, best_xx, best_xy, steering);
  }

  struct Steering {
    std::uint64_t safe;  // the static shield's primitives
    double max_speed;
    double turn_rate;
    double period;
  };
  struct Lane {
    bool found = false;
    double ox = 0.0;  // a point of the lane's line (along = 0 there)
    double oy = 0.0;
    double ax = 1.0;  // along the lane
    double ay = 0.0;
    double nx = 0.0;  // across it, towards the robot's way
    double ny = 1.0;
    double lo = 0.0;  // the turns, along the lane
    double hi = 0.0;
    double reach = 0.0;  // both radii and the gate's clearance
  };

  static double bearing_to(const NavigationObservation& o, double x, double y) noexcept {
    return wrap_to_pi(std::atan2(y - o.y, x - o.x) - o.heading);
  }

  // The unit direction from the robot to (x, y); false when it is there.
  static bool direction_to(const NavigationObservation& o, double x, double y, double& gx,
                           double& gy) noexcept {
    const double length = std::hypot(x - o.x, y - o.y);
    if (!(length > 1e-6))
      return false;
    gx = (x - o.x) / length;
    gy = (y - o.y) / length;
    return true;
  }

  // The nearest patroller's lane that the way crosses ahead (file comment).
  Lane lane_ahead(const NavigationObservation& o, double way_x, double way_y,
                  const MoverTracker& tracker, const MoverTrackerSettings& ms,
                  const CrossingGateSettings& s) const noexcept {
    Lane best;
    double gx = 0.0;
    double gy = 0.0;
    if (!direction_to(o, way_x, way_y, gx, gy) || !ms.patrol)
      return best;
    double nearest = std::numeric_limits<double>::infinity();
    for (const MoverTracker::Track& t : tracker.tracks()) {
      if (!MoverTracker::patrols(t, ms))
        continue;
      // The line through the track's place across its axis.
      const double across = -(t.x - t.anchor_x) * t.axis_y + (t.y - t.anchor_y) * t.axis_x;
      const double ox = t.anchor_x - across * t.axis_y;
      const double oy = t.anchor_y + across * t.axis_x;
      const Meeting m = meeting(o, gx, gy, ox, oy, t.axis_x, t.axis_y, along_share(t));
      if (!m.across)
        continue;  // along the lane, not across it
      Lane lane;
      lane.ox = ox;
      lane.oy = oy;
      lane.ax = t.axis_x;
      lane.ay = t.axis_y;
      lane.nx = m.nx;
      lane.ny = m.ny;
      lane.lo = t.along_lo;
      lane.hi = t.along_hi;
      lane.reach = o.robot_radius + ms.assumed_radius + s.clearance;
      if (m.depth > lane.reach + s.margin || m.depth < -(s.engage_distance + lane.reach))
        continue;  // passed, or too far
      if (m.meet < lane.lo - lane.reach || m.meet > lane.hi + lane.reach)
        continue;
      if (std::fabs(m.depth) < nearest) {
        nearest = std::fabs(m.depth);
        best = lane;
        best.found = true;
      }
    }
    return best;
  }

  // Where the way from the robot (unit direction gx, gy) meets the line
  // through (ox, oy) along the unit axis (ax, ay), when it runs across it
  // (its share along the axis at most `share`).
  struct Meeting {
    bool across = false;
    double nx = 0.0;  // across the line, towards the way
    double ny = 1.0;
    double depth = 0.0;  // the robot's place along (nx, ny): < 0 before the line
    double meet = 0.0;   // along the axis from (ox, oy): where the way reaches the
                         // line (the robot's own place once on or past it)
  };
  static Meeting meeting(const NavigationObservation& o, double gx, double gy, double ox, double oy,
                         double ax, double ay, double share) noexcept {
    Meeting m;
    const double cross = gx * ax + gy * ay;
    if (std::fabs(cross) > share)
      return m;
    m.across = true;
    m.nx = -ay;
    m.ny = ax;
    if (gx * m.nx + gy * m.ny < 0.0) {
      m.nx = -m.nx;
      m.ny = -m.ny;
    }
    m.depth = (o.x - ox) * m.nx + (o.y - oy) * m.ny;
    const double along = (o.x - ox) * ax + (o.y - oy) * ay;
    const double towards = gx * m.nx + gy * m.ny;
    m.meet = along + (m.depth < 0.0 ? -m.depth / towards : 0.0) * cross;
    return m;
  }

  // The nearest patroller's lane that runs along the way (within 45
  // degrees of it) next to the robot: `along` oriented with the way, lo and
  // hi its turns in that orientation (file comment, beside()).
  Lane lane_along(const NavigationObservation& o, double way_x, double way_y,
                  const MoverTracker& tracker, const MoverTrackerSettings& ms,
                  const CrossingGateSettings& s) const noexcept {
    Lane best;
    double gx = 0.0;
    double gy = 0.0;
    if (!direction_to(o, way_x, way_y, gx, gy) || !ms.patrol)
      return best;
    double nearest = std::numeric_limits<double>::infinity();
    for (const MoverTracker::Track& t : tracker.tracks()) {
      if (!MoverTracker::patrols(t, ms))
        continue;
      Lane lane = oriented(t, gx, gy, o.robot_radius, ms, s.clearance, along_share(t));
      if (!lane.found)
        continue;
      const double along = (o.x - lane.ox) * lane.ax + (o.y - lane.oy) * lane.ay;
      const double across = (o.x - lane.ox) * lane.nx + (o.y - lane.oy) * lane.ny;
      if (along < lane.lo - lane.reach - s.engage_distance || along > lane.hi + lane.reach ||
          std::fabs(across) > lane.reach + s.margin + kBesideReach)
        continue;
      if (std::fabs(across) < nearest) {
        nearest = std::fabs(across);
        best = lane;
      }
    }
    return best;
  }

  // The share of the way's direction along a patroller's lane above which
  // the way runs along it (below: across it): cos 45 degrees, and cos 60
  // degrees for the lane the robot was beside at the last decision (a way
  // that wavers next to a lane along a channel does not make the robot
  // cross it towards the wall).
  double along_share(const MoverTracker::Track& t) const noexcept {
    if (beside_ && MoverTracker::same_line(beside_ax_, beside_ay_, beside_ox_, beside_oy_, t.axis_x,
                                           t.axis_y, t.anchor_x, t.anchor_y))
      return 0.5;
    return std::sqrt(0.5);
  }

  // A patroller's lane oriented with the way's direction (gx, gy); not
  // found when the lane does not run along it.
  static Lane oriented(const MoverTracker::Track& t, double gx, double gy, double robot_radius,
                       const MoverTrackerSettings& ms, double clearance,
                       double share = std::sqrt(0.5)) noexcept {
    Lane lane;
    const double dot = gx * t.axis_x + gy * t.axis_y;
    if (std::fabs(dot) <= share)
      return lane;
    const double sign = dot > 0.0 ? 1.0 : -1.0;
    lane.ax = sign * t.axis_x;
    lane.ay = sign * t.axis_y;
    lane.nx = -lane.ay;
    lane.ny = lane.ax;
    const double across = -(t.x - t.anchor_x) * t.axis_y + (t.y - t.anchor_y) * t.axis_x;
    lane.ox = t.anchor_x - across * t.axis_y;
    lane.oy = t.anchor_y + across * t.axis_x;
    lane.lo = sign > 0.0 ? t.along_lo : -t.along_hi;
    lane.hi = sign > 0.0 ? t.along_hi : -t.along_lo;
    lane.reach = robot_radius + ms.assumed_radius + clearance;
    lane.found = true;
    return lane;
  }

  // Whether (x, y) lies in the widened lane of a patroller going along the
  // way (a place to leave quickly, not to wait or come out at).
  static bool in_along_band(const NavigationObservation& o, double x, double y, double way_x,
                            double way_y, const MoverTracker& tracker,
                            const MoverTrackerSettings& ms,
                            const CrossingGateSettings& s) noexcept {
    double gx = 0.0;
    double gy = 0.0;
    if (!direction_to(o, way_x, way_y, gx, gy))
      return false;
    for (const MoverTracker::Track& t : tracker.tracks()) {
      if (!MoverTracker::patrols(t, ms))
        continue;
      const Lane lane = oriented(t, gx, gy, o.robot_radius, ms, s.clearance);
      if (!lane.found)
        continue;
      const double along = (x - lane.ox) * lane.ax + (y - lane.oy) * lane.ay;
      const double across = (x - lane.ox) * lane.nx + (y - lane.oy) * lane.ny;
      if (along >= lane.lo - lane.reach - 1.0 && along <= lane.hi + lane.reach &&
          std::fabs(across) < lane.reach + s.margin)
        return true;
    }
    return false;
  }

  // Beside a lane along the way: onto the side line (the lane's line
  // offset by its widened half width, on the side that keeps the static
  // clearance, the robot's own side first) and along it until past the
  // lane's far turn. Moving onto it is timed like a crossing; without a
  // clear move the robot holds (standing clear) or the learner chooses.
  GateChoice beside(const NavigationObservation& o, const Lane& lane, const MoverTracker& tracker,
                    const MoverTrackerSettings& ms, const Steering& g,
                    const CrossingGateSettings& s) const noexcept {
    GateChoice out;
    const double along = (o.x - lane.ox) * lane.ax + (o.y - lane.oy) * lane.ay;
    const double across = (o.x - lane.ox) * lane.nx + (o.y - lane.oy) * lane.ny;
    const double offset = lane.reach + s.margin;
    const double end = lane.hi + lane.reach + 0.3;
    const double own = across >= 0.0 ? 1.0 : -1.0;
    for (const double side : {own, -own}) {
      const double lateral = side * offset;
      // The side line from the robot's place along the lane to its end.
      const double start = std::fmax(along, lane.lo - lane.reach - s.engage_distance);
      const double sx0 = lane.ox + start * lane.ax + lateral * lane.nx;
      const double sy0 = lane.oy + start * lane.ay + lateral * lane.ny;
      const double sx1 = lane.ox + end * lane.ax + lateral * lane.nx;
      const double sy1 = lane.oy + end * lane.ay + lateral * lane.ny;
      if (!feasible_leg(o, sx0, sy0, sx1, sy1, s))
        continue;
      // Onto the side line, or along it: a point ahead on it.
      const double off_line = std::fabs(across - lateral);
      const double ahead = std::fmin(end, along + std::fmax(kBesideLead, 2.0 * off_line));
      const double tx = lane.ox + ahead * lane.ax + lateral * lane.nx;
      const double ty = lane.oy + ahead * lane.ay + lateral * lane.ny;
      double arrive = 0.0;
      if (!feasible_leg(o, o.x, o.y, tx, ty, s))
        continue;
      if (timed_clear(o, tracker, ms, o.x, o.y, o.heading, tx, ty, 0.0, tx, ty, g.max_speed,
                      g.turn_rate, s.clearance, arrive))
        return steer(o, tx, ty, g);
      if (standing_clear(o, tracker, ms)) {
        out.engaged = true;
        out.hold = true;
      }
      return out;
    }
    return out;
  }

  // Whether the way crosses a known lane ahead, the robot is within
  // unseen_approach before its widened lane, and no patroller of it is
  // tracked now (CrossingGateSettings::unseen_wait).
  static bool unseen_lane_ahead(const NavigationObservation& o, double way_x, double way_y,
                                const MoverTracker& tracker, const MoverTrackerSettings& ms,
                                const CrossingGateSettings& s) noexcept {
    double gx = 0.0;
    double gy = 0.0;
    if (!(s.unseen_wait > 0.0) || !ms.patrol || !direction_to(o, way_x, way_y, gx, gy))
      return false;
    const double reach = o.robot_radius + ms.assumed_radius + ms.clearance;
    for (const MoverTracker::KnownLane& known : tracker.known_lanes()) {
      if (!established(tracker, known, s))
        continue;
      const Meeting m = meeting(o, gx, gy, known.anchor_x, known.anchor_y, known.axis_x,
                                known.axis_y, std::sqrt(0.5));
      if (!m.across)
        continue;  // along the lane: beside()'s
      if (m.depth >= -reach || m.depth < -(reach + s.margin + s.unseen_approach))
        continue;  // in the lane, passed, or not yet near
      if (m.meet < known.along_lo - reach || m.meet > known.along_hi + reach)
        continue;
      bool seen = false;
      for (const MoverTracker::Track& t : tracker.tracks()) {
        if (MoverTracker::patrols(t, ms) &&
            MoverTracker::same_line(known.axis_x, known.axis_y, known.anchor_x, known.anchor_y,
                                    t.axis_x, t.axis_y, t.anchor_x, t.anchor_y)) {
          seen = true;
          break;
        }
      }
      if (!seen)
        return true;
    }
    return false;
  }

  // Whether a mover that may become a patroller crosses the robot's way
  // ahead (CrossingGateSettings::watch_time).
  static bool watches(const NavigationObservation& o, double way_x, double way_y,
                      const MoverTracker& tracker, const MoverTrackerSettings& ms,
                      const CrossingGateSettings& s) noexcept {
    double gx = 0.0;
    double gy = 0.0;
    if (!direction_to(o, way_x, way_y, gx, gy) || !(s.watch_time > 0.0))
      return false;
    const double reach = o.robot_radius + ms.assumed_radius + ms.clearance;
    for (const MoverTracker::Track& t : tracker.tracks()) {
      if (!MoverTracker::patrol_candidate(t, ms) || o.time - t.mover_since > s.watch_time)
        continue;
      const double speed = std::hypot(t.vx, t.vy);
      if (!(speed > 1e-6) || std::fabs((t.vx * gx + t.vy * gy) / speed) > std::sqrt(0.5))
        continue;  // along the way (or at the robot): the shield's
      const double elapsed = o.time - t.last_seen;
      const double cx = t.x + t.vx * elapsed;
      const double cy = t.y + t.vy * elapsed;
      const double ax = cx - t.vx * s.watch_travel;
      const double ay = cy - t.vy * s.watch_travel;
      const double bx = cx + t.vx * s.watch_travel;
      const double by = cy + t.vy * s.watch_travel;
      if (segment_distance(o.x, o.y, ax, ay, bx, by) < reach)
        continue;  // already in its way: the shield's escape
      const int steps = static_cast<int>(std::ceil(s.watch_step / 0.1));
      for (int i = 1; i <= steps; ++i) {
        const double d = s.watch_step * i / steps;
        if (segment_distance(o.x + d * gx, o.y + d * gy, ax, ay, bx, by) < reach)
          return true;
      }
    }
    return false;
  }

  // The readings that are not of a moving track (world hit points).
  void collect_static_points(const NavigationObservation& o, const MoverTracker& tracker,
                             const MoverTrackerSettings& ms) noexcept {
    points_ = 0;
    const std::size_t rays = o.rays < kMaxNavigationRays ? o.rays : kMaxNavigationRays;
    const double surface = ms.assumed_radius + ms.gate;
    for (std::size_t k = 0; k < rays; ++k) {
      if (!std::isfinite(o.range[k]) || !std::isfinite(o.angle[k]) ||
          !(o.range[k] < o.max_range - 1e-6))
        continue;
      const double reach = o.robot_radius + std::fmax(0.0, o.range[k]);
      const double hx = o.x + reach * std::cos(o.heading + o.angle[k]);
      const double hy = o.y + reach * std::sin(o.heading + o.angle[k]);
      bool of_mover = false;
      for (const MoverTracker::Track& t : tracker.tracks()) {
        if (!t.live || !t.mover)
          continue;
        const double elapsed = o.time - t.last_seen;
        of_mover = of_mover ||
                   std::hypot(hx - (t.x + t.vx * elapsed), hy - (t.y + t.vy * elapsed)) <= surface;
      }
      if (!of_mover) {
        px_[points_] = hx;
        py_[points_] = hy;
        ++points_;
      }
    }
  }

  // The straight leg from (x0, y0) to (x1, y1) keeps static_clearance.
  bool feasible_leg(const NavigationObservation& o, double x0, double y0, double x1, double y1,
                    const CrossingGateSettings& s) const noexcept {
    const double need = o.robot_radius + s.static_clearance;
    const double length = std::hypot(x1 - x0, y1 - y0);
    const int steps = static_cast<int>(std::ceil(length / 0.05));
    for (int i = 0; i <= steps; ++i) {
      const double u = steps > 0 ? static_cast<double>(i) / steps : 0.0;
      const double x = x0 + u * (x1 - x0);
      const double y = y0 + u * (y1 - y0);
      for (std::size_t k = 0; k < points_; ++k) {
        // The robot's own place may be nearer than that (it got there).
        if (std::hypot(px_[k] - x, py_[k] - y) < need && std::hypot(x - o.x, y - o.y) > 0.1)
          return false;
      }
    }
    return true;
  }

  // Whether the timed plan (turn to E, drive to it, wait, turn to X, drive
  // through) keeps clear of every mover; `exit` is when it leaves.
  static bool timed_clear(const NavigationObservation& o, const MoverTracker& tracker,
                          const MoverTrackerSettings& ms, double x, double y, double heading,
                          double ex, double ey, double wait, double xx, double xy, double max_speed,
                          double turn_rate, double clearance, double& exit) noexcept {
    double least = 0.0;
    return timed_plan(o, tracker, ms, x, y, heading, ex, ey, wait, xx, xy, max_speed, turn_rate,
                      clearance, false, exit, least);
  }

  // The least margin to the movers over the whole plan (timed_clear's).
  // `heading`: the direction the robot drives in (behind it when it
  // reverses), `speed` its speed.
  static double timed_least(const NavigationObservation& o, const MoverTracker& tracker,
                            const MoverTrackerSettings& ms, double heading, double tx, double ty,
                            double speed, double turn_rate, double clearance) noexcept {
    double exit = 0.0;
    double least = 0.0;
    timed_plan(o, tracker, ms, o.x, o.y, heading, tx, ty, 0.0, tx, ty, speed, turn_rate, clearance,
               true, exit, least);
    return least;
  }

  // Straight back at `speed` (the back-off primitive's share of the top
  // speed, navigation_encoding.hpp), without turning.
  static GateChoice reversing(double speed) noexcept {
    GateChoice out;
    out.engaged = true;
    out.command = {-speed, 0.0};
    return out;
  }

  // When a plan from (x, y, heading) that turns to E, drives to it, waits
  // `wait`, turns to X and drives through is out at X: timed_plan's exit,
  // summed in its order (the same number).
  static double plan_exit(double x, double y, double heading, double ex, double ey, double wait,
                          double xx, double xy, double max_speed, double turn_rate) noexcept {
    double t = 0.0;
    double h = heading;
    const double to_entry = std::hypot(ex - x, ey - y);
    if (to_entry > 1e-6) {
      const double face = std::atan2(ey - y, ex - x);
      t += turn_time(h, face, turn_rate);
      t += to_entry / max_speed;
      h = face;
    }
    if (std::hypot(xx - ex, xy - ey) > 1e-6 || wait > 0.0) {
      const double face = std::atan2(xy - ey, xx - ex);
      t += wait + turn_time(h, face, turn_rate);
      t += std::hypot(xx - ex, xy - ey) / max_speed;
    }
    return t;
  }

  static double turn_time(double from, double to, double turn_rate) noexcept {
    return std::fabs(wrap_to_pi(to - from)) / turn_rate;
  }

  // timed_clear's plan; `whole`: the least margin over all of it (else it
  // stops at the first place that is not clear).
  static bool timed_plan(const NavigationObservation& o, const MoverTracker& tracker,
                         const MoverTrackerSettings& ms, double x, double y, double heading,
                         double ex, double ey, double wait, double xx, double xy, double max_speed,
                         double turn_rate, double clearance, bool whole, double& exit,
                         double& least) noexcept {
    double t = 0.0;
    least = std::numeric_limits<double>::infinity();
    const auto clear_for = [&](double x0, double y0, double x1, double y1,
                               double duration) noexcept {
      const int steps = static_cast<int>(std::ceil(duration / 0.1));
      for (int i = 1; i <= steps; ++i) {
        const double u = static_cast<double>(i) / steps;
        const double ahead = t + u * duration;
        const double px = x0 + u * (x1 - x0);
        const double py = y0 + u * (y1 - y0);
        // Early or late by kSlack s (the steering is not the plan's).
        for (const double when : {ahead, ahead + kSlack, std::fmax(0.0, ahead - kSlack)}) {
          least = std::fmin(least, tracker.margin_at(px, py, when, o.robot_radius, ms, clearance));
          if (least < 0.0 && !whole)
            return false;
        }
      }
      t += duration;
      return true;
    };
    const double to_entry = std::hypot(ex - x, ey - y);
    double h = heading;
    if (to_entry > 1e-6) {
      const double face = std::atan2(ey - y, ex - x);
      if (!clear_for(x, y, x, y, turn_time(h, face, turn_rate)) ||
          !clear_for(x, y, ex, ey, to_entry / max_speed))
        return false;
      h = face;
    }
    if (std::hypot(xx - ex, xy - ey) > 1e-6 || wait > 0.0) {
      const double face = std::atan2(xy - ey, xx - ex);
      if (!clear_for(ex, ey, ex, ey, wait + turn_time(h, face, turn_rate)) ||
          !clear_for(ex, ey, xx, xy, std::hypot(xx - ex, xy - ey) / max_speed))
        return false;
    }
    exit = t;
    return least >= 0.0;
  }

  // Whether a patroller or a patrol candidate is within escape_near.
  static bool near_patroller(const NavigationObservation& o, const MoverTracker& tracker,
                             const MoverTrackerSettings& ms,
                             const CrossingGateSettings& s) noexcept {
    for (const MoverTracker::Track& t : tracker.tracks()) {
      if ((MoverTracker::patrols(t, ms) || MoverTracker::patrol_candidate(t, ms)) &&
          std::hypot(t.x - o.x, t.y - o.y) <= s.escape_near)
        return true;
    }
    return false;
  }

  // The escape (CrossingGateSettings::escape): of the places kEscapeReach
  // and twice that away in kEscapeDirections directions (whose straight
  // leg keeps static_clearance), and straight back in reverse, the one
  // whose drive (a turn on the spot onto it, then full speed) and a stand
  // of escape_stand s there keep the most margin to the movers, up to
  // kEscapeEnough; among those as good, the one nearest the way's point.
  // Not engaged when none keeps clear.
  GateChoice escape(const NavigationObservation& o, double way_x, double way_y,
                    const MoverTracker& tracker, const MoverTrackerSettings& ms, const Steering& g,
                    const CrossingGateSettings& s) const noexcept {
    double best = -std::numeric_limits<double>::infinity();
    double best_to_way = std::numeric_limits<double>::infinity();
    double best_x = o.x;
    double best_y = o.y;
    bool best_reverse = false;
    const auto consider = [&](double tx, double ty, double heading, double speed,
                              bool reverse) noexcept {
      if (!feasible_leg(o, o.x, o.y, tx, ty, s))
        return;
      double score = timed_least(o, tracker, ms, heading, tx, ty, speed, g.turn_rate, s.clearance);
      if (!(score >= 0.0))
        return;
      const double arrive =
          (reverse ? 0.0 : turn_time(o.heading, std::atan2(ty - o.y, tx - o.x), g.turn_rate)) +
          std::hypot(tx - o.x, ty - o.y) / speed;
      const int steps = static_cast<int>(std::ceil(s.escape_stand / 0.1));
      for (int i = 1; i <= steps && score >= 0.0; ++i) {
        score = std::fmin(score, tracker.margin_at(tx, ty, arrive + s.escape_stand * i / steps,
                                                   o.robot_radius, ms, s.clearance));
      }
      if (!(score >= 0.0))
        return;
      score = std::fmin(score, kEscapeEnough);
      const double to_way = std::hypot(way_x - tx, way_y - ty);
      if (score > best || (score == best && to_way < best_to_way)) {
        best = score;
        best_to_way = to_way;
        best_x = tx;
        best_y = ty;
        best_reverse = reverse;
      }
    };
    for (int d = 0; d < kEscapeDirections; ++d) {
      const double angle = 2.0 * std::numbers::pi * d / kEscapeDirections;
      for (const double reach : {kEscapeReach, 2.0 * kEscapeReach}) {
        consider(o.x + reach * std::cos(angle), o.y + reach * std::sin(angle), o.heading,
                 g.max_speed, false);
      }
    }
    const double reverse_speed = kReverseShare * g.max_speed;
    consider(o.x - kEscapeReach * std::cos(o.heading), o.y - kEscapeReach * std::sin(o.heading),
             o.heading + std::numbers::pi, reverse_speed, true);
    if (!std::isfinite(best))
      return GateChoice{};
    if (best_reverse)
      return reversing(reverse_speed);
    return steer(o, best_x, best_y, g);
  }

  static bool standing_clear(const NavigationObservation& o, const MoverTracker& tracker,
                             const MoverTrackerSettings& ms) noexcept {
    const int steps = static_cast<int>(std::ceil(ms.horizon / 0.1));
    for (int i = 1; i <= steps; ++i) {
      if (tracker.margin_at(o.x, o.y, ms.horizon * i / steps, o.robot_radius, ms, ms.clearance) <
          0.0)
        return false;
    }
    return true;
  }

  static constexpr double kFacing = 0.1;  // rad: facing the target

  // Towards (x, y): turning on the spot onto its bearing while off by more
  // than a quarter turn, else driving at full speed (the static shield
  // allowing forward) and steering onto it within one decision period;
  // not engaged when the shield allows no such motion.
  static GateChoice steer(const NavigationObservation& o, double x, double y,
                          const Steering& g) noexcept {
    const double error = bearing_to(o, x, y);
    const double omega = std::clamp(error / g.period, -g.turn_rate, g.turn_rate);
    GateChoice out;
    if (std::fabs(error) > 0.4) {
      out.engaged = true;
      out.command = {0.0, omega};
      return out;
    }
    const auto forward = std::uint64_t{1} << static_cast<unsigned>(MotionPrimitive::kForward);
    const auto slow = std::uint64_t{1} << static_cast<unsigned>(MotionPrimitive::kSlowForward);
    if ((g.safe & (forward | slow)) == 0)
      return out;
    out.engaged = true;
    // Slow (the slow forward's speed) where the shield allows only that.
    out.command = {(g.safe & forward) != 0 ? g.max_speed : 0.3 * g.max_speed, omega};
    return out;
  }

  static constexpr double kSlack = 0.3;
  static constexpr double kReverseShare = 0.3;   // of the top speed (command_for's kBackOff)
  static constexpr double kReverseFacing = 0.7;  // cos of the most heading off the lane's normal
  static constexpr double kPlaceStep = 0.15;     // m between crossing places
  static constexpr int kMostPlaces = 64;         // places looked at (a lane of 9 m)
  static constexpr double kWaitStep = 0.5;       // s between the waits a plan looks at
  static constexpr double kKeepPlan = 3.0;       // s sooner another place must leave
  static constexpr double kSamePlace = 0.12;     // m between entries of one place
  static constexpr double kBandPenalty = 10.0;  // s added to a plan that enters or leaves in a lane
  static constexpr double kBesideReach = 0.4;   // m beyond the widened lane that beside() acts
  static constexpr double kBesideLead = 0.8;    // m ahead on the side line
  static constexpr int kEscapeDirections = 16;  // escape places around the robot
  static constexpr double kEscapeReach = 0.35;  // m to the nearer escape places
  static constexpr double kEscapeEnough = 0.15;  // m of margin beyond which escapes are as good
  bool crossing_ = false;
  bool unseen_ = false;        // before a known lane without its patroller: since unseen_since_
  bool unseen_spent_ = false;  // waited unseen_wait there: the learner's until it leaves
  double unseen_since_ = 0.0;
  bool chosen_ = false;  // an entry was chosen at the last decision
  bool beside_ = false;  // beside a lane along the way at the last decision: its line
  double beside_ax_ = 1.0;
  double beside_ay_ = 0.0;
  double beside_ox_ = 0.0;
  double beside_oy_ = 0.0;
  double chosen_x_ = 0.0;
  double chosen_y_ = 0.0;
  std::array<double, kMaxNavigationRays> px_{};
  std::array<double, kMaxNavigationRays> py_{};
  std::size_t points_ = 0;
};

}  // namespace swarm::core
