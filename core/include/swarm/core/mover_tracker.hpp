// Moving things in the range scan, tracked with their velocities, and the
// motion primitives that keep clear of where they are going: the predictive
// part of the safety shield. Fixed memory, allocation-free.
//
// Detection: a reading of now is of something that moved in when its hit
// point lies where, `lag_steps` scans ago, both rays on either side of its
// direction (seen from where the robot was then) reached at least
// `free_margin` farther: that space was free. A straight static surface
// between two rays is no nearer than the nearer of their hit points, except
// where the rays straddle its normal: there it is nearer by at most
// d (1 / cos(spacing) - 1), 0.07 m at d = 2 m for 24 rays, under the
// margin. Convex corners between two rays can show; a track is kept only
// when it moves (below). Sideways movers show this at their leading edge,
// movers coming at the robot over their whole face; movers going away do
// not show it, and are no danger.
//
// Tracks (at most kMaxTracks): each update a track goes on with every hit
// within `assumed_radius` + `gate` of its predicted centre; the centre
// measured is the mean of those hits each pushed `assumed_radius` on along
// its ray (the robot sees the near side), smoothed half and half with the
// prediction. A group of neighbouring moved-in hits (closer than `join`)
// that no track took starts a track. A track's velocity is the
// least-squares slope of its centres over the last `velocity_window`
// seconds (capped at `max_mover_speed`); once at least `min_speed` the
// track is a mover until it ends: not seen for `forget_after` seconds, or
// never a mover within 2 velocity windows (a corner that showed once).
//
// Prediction (clear_actions): for each primitive, the robot drives it for
// the decision period and then stands, or drives it for the whole horizon
// (either is a plan the robot can keep deciding); every mover keeps its
// speed along its line of motion but may turn back at any time (a mover
// going to and fro, a robot that gives way): at time t it may be anywhere
// within speed * t of where it was seen along that line. A primitive is
// clear when one of the two plans keeps the robot's centre `clearance`
// beyond the robot's and the mover's radii from every mover at every tenth
// of a second of `horizon`. When no safe primitive is clear, those whose
// closest approach is within 0.05 m of the best one are kept (the best
// escape there is).
//
// Patrol model (settings.patrol; crossing_gate.hpp builds on it): a mover's
// smoothed centre is sampled every kPatrolPeriod s (kPatrolSamples kept,
// 16 s). Its line is the samples' principal axis through their mean; walking
// the samples in time order, a reversal along that line by more than 0.1 m
// is a turn. A mover with a turn at each end at least patrol_min_extent
// apart, whose samples stay within patrol_width across the line, is a
// patroller: at time t ahead it is predicted on its line where going to and
// fro between the outermost turns at its speed between them (the end-to-end
// distance over the time between the last two turns) brings it, within
// patrol_margin + patrol_growth * t, instead of anywhere within speed * t
// of where it was seen. A patroller's lane is kept (KnownLane, merged with a
// known one on the same line that it overlaps: the union of the extents)
// from episode to episode, and a mover seen on a known lane (within
// kLaneMatch of its line and ends, moving along it within kLaneSpeedMatch
// of its speed) whose patroller was seen in `adopt_episodes` episodes is
// that lane's patroller at once, its place and direction its own. With 16 s of
// samples only movers that turn at both ends within 16 s (a lane of about
// 2 m at 0.25 m/s) become patrollers; the others keep the "may turn back at
// any time" prediction.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <numbers>
#include <optional>
#include <string>

#include "swarm/core/navigation_encoding.hpp"

namespace swarm::core {

struct MoverTrackerSettings {
  bool enabled = false;          // NavigatorSettings::movers: measured in the README (issue 5)
  std::size_t lag_steps = 10;    // compare with the scan this many updates ago (< kHistory)
  double free_margin = 0.12;     // m the old rays reached beyond a moved-in hit
  double join = 0.4;             // m between moved-in hits of one mover
  double assumed_radius = 0.3;   // m: a mover's radius (its far side is not seen)
  double gate = 0.25;            // m beyond assumed_radius: hits this near a track's centre are its
  double max_mover_speed = 0.6;  // m/s: a track's speed is capped here
  double velocity_window = 0.8;  // s over which a track's velocity is measured
  double forget_after = 1.5;     // s without a sighting before a track ends
  double min_speed = 0.08;       // m/s: slower tracks are not movers (the static shield's)
  double horizon = 2.0;          // s of prediction
  double clearance = 0.1;        // m beyond both radii
  double near_distance = 1.5;    // m: a mover this close sets the encoding's "mover near" bit
  // The three below are off by default; NavigatorSettings's crossing gate
  // turns them on (crossing_gate.hpp; measured in the README, issue 5).
  // Guided: the hits of moving tracks stay out of the robot's map (their
  // cells count traffic when they clear, guidance_map.hpp), so a mover
  // does not close a passage in the plan. With the patrol model only those
  // of patrollers and patrol candidates: other robots' and other movers'
  // hits stay in (kept out, they cost the scenes without patrollers
  // longer paths and slower learning; README, session 20).
  bool map_out = false;
  // Guided, with map_out and the patrol model: the hits of the other moving
  // tracks (not patrollers or candidates) stay in the map but never settle
  // there (guidance_map.hpp's young cells: dear, not walls), so a mover
  // the patrol model does not know yet does not close a passage in the
  // plan. Off: with the crossing gate it turned narrow_channel's time-outs
  // into contacts (README, session 22).
  bool map_young = false;
  // Guided: hits on the map's lasting walls are not the tracker's (a wall
  // next to a mover otherwise pulls its track along the wall).
  bool wall_filter = false;
  // Patrol model (file comment): a mover seen turning back at both ends of
  // one line is predicted to go to and fro between them at its speed,
  // within patrol_margin + patrol_growth * t along the line, instead of
  // "anywhere it could reach"; one whose centres leave that line by more
  // than patrol_width is not a patroller (a loop, a robot).
  bool patrol = false;
  double patrol_margin = 0.05;     // m
  double patrol_growth = 0.03;     // m/s
  double patrol_width = 0.3;       // m
  double patrol_min_extent = 0.3;  // m between the turns
  // A patrol candidate (patrol_candidate): seen turning back at one end of
  // a line, its samples within patrol_width across it and within this
  // along it. Other robots and movers on long lanes or loops seldom are.
  double patrol_candidate_extent = 2.0;  // m
  // Guided, with the patrol model: the ends of the known lanes and of the
  // patrollers' lines are pulled in to where a mover's centre is more than
  // this (m) from the map's lasting walls (LearningNavigator, via
  // keep_lanes_off). A centre pulled towards a wall next to it otherwise
  // makes the line's end a turn beyond the wall, which the known lane then
  // keeps (in narrow_channel the lanes across the channel were 1.9 m long
  // for 1.0 m; README, session 22). 0: off.
  double lane_wall_clearance = 0.0;
  // With the patrol model: a patroller not seen is kept this long (s), at
  // the place its patrol brings it (reach_of), instead of forget_after; the
  // hits near that place are its again. A patroller at a lane's end next to
  // a wall, or hidden by another robot, is otherwise lost, and a new track
  // there (slow at the turn) takes seconds to become a mover and find its
  // known lane: in narrow_channel the patrollers within 1.5 m of a robot
  // were tracked at half of its decisions (README, session 23). 0: off.
  double patrol_coast = 0.0;
  // A mover seen on a known lane at its speed is its patroller at once
  // (adopt_lane) only when the lane's patroller was seen in this many
  // episodes (KnownLane::episodes): a true patroller's lane is seen again
  // in the next episode, and one that another robot's to and fro made
  // once does not make the next robot there a patroller (in `static`,
  // which has no movers, the crossing gate chose at twice as many
  // decisions once the lanes were kept one to a slot; README, session 25).
  std::uint32_t adopt_episodes = 1;
};

// nullopt when the settings are usable; otherwise what is wrong.
inline std::optional<std::string> validate_movers(const MoverTrackerSettings& s) {
  for (const double v :
       {s.free_margin, s.join, s.assumed_radius, s.gate, s.max_mover_speed, s.velocity_window,
        s.forget_after, s.min_speed, s.horizon, s.clearance, s.near_distance, s.patrol_margin,
        s.patrol_growth, s.patrol_width, s.patrol_min_extent, s.patrol_candidate_extent,
        s.lane_wall_clearance, s.patrol_coast}) {
    if (!std::isfinite(v) || !(v >= 0.0))
      return std::string("movers: every distance, speed and time must be a finite number >= 0");
  }
  if (!(s.horizon > 0.0) || !(s.velocity_window > 0.0))
    return std::string("movers.horizon and movers.velocity_window must be > 0");
  return std::nullopt;
}

class MoverTracker {
 public:
  static constexpr std::size_t kHistory = 16;
  static constexpr std::size_t kMaxTracks = 8;
  static constexpr std::size_t kTrail = 16;  // smoothed centres kept per track
  static constexpr std::size_t kPatrolSamples = 64;
  static constexpr std::size_t kMedianReach = 2;  // patrol samples on either side of the median
  static constexpr double kPatrolPeriod = 0.25;   // s between patrol samples (16 s kept)
  static constexpr double kLaneMatch = 0.25;      // m off a known lane's line (or ends)
  static constexpr double kLaneSpeedMatch = 0.2;  // m/s from a known lane's speed
  static constexpr double kLaneGrow = 0.2;        // of a longer fit's end, per update (learn_lane)

  struct Track {
    bool live = false;
    bool mover = false;  // was fast enough once (then it stays one until it ends)
    double x = 0.0;      // smoothed centre, m (world)
    double y = 0.0;
    double vx = 0.0;  // m/s
    double vy = 0.0;
    double first_seen = 0.0;
    double last_seen = 0.0;
    std::array<double, kTrail> trail_t{};
    std::array<double, kTrail> trail_x{};
    std::array<double, kTrail> trail_y{};
    std::size_t trail_next = 0;
    std::size_t trail_count = 0;
    // Patrol model (settings.patrol): centres sampled every kPatrolPeriod
    // s; from them the line (the samples' principal axis through their
    // mean), the spread across it, the last turn at each end and the speed
    // between turns.
    std::array<double, kPatrolSamples> patrol_t{};
    std::array<double, kPatrolSamples> patrol_x{};
    std::array<double, kPatrolSamples> patrol_y{};
    std::size_t patrol_next = 0;
    std::size_t patrol_count = 0;
    double axis_x = 1.0;
    double axis_y = 0.0;
    double anchor_x = 0.0;  // the samples' mean: along = across = 0
    double anchor_y = 0.0;
    double along_lo = 0.0;  // the turns, along the axis
    double along_hi = 0.0;
    double across_lo = 0.0;
    double across_hi = 0.0;
    double seen_lo = 0.0;  // the samples' extent along the axis
    double seen_hi = 0.0;
    int direction = 1;  // +1: towards along_hi
    bool turned_lo = false;
    bool turned_hi = false;
    double patrol_speed = 0.0;  // m/s along the line
    double mover_since = 0.0;   // s: when the track became a mover
  };

  // Whether `t` is a patroller (settings.patrol's model applies).
  static bool patrols(const Track& t, const MoverTrackerSettings& s) noexcept {
    return t.live && t.mover && t.turned_lo && t.turned_hi &&
           t.along_hi - t.along_lo >= s.patrol_min_extent &&
           t.across_hi - t.across_lo <= s.patrol_width && t.patrol_speed > 0.0;
  }

  // Whether `t` may become a patroller (a patrol candidate): a mover seen
  // turning back at one end of a line (not yet at both), its samples within
  // patrol_width across the line and within patrol_candidate_extent along
  // it (crossing_gate.hpp watches these; map_out keeps them out of the map).
  static bool patrol_candidate(const Track& t, const MoverTrackerSettings& s) noexcept {
    return s.patrol && t.live && t.mover && t.turned_lo != t.turned_hi &&
           t.across_hi - t.across_lo <= s.patrol_width &&
           t.seen_hi - t.seen_lo <= s.patrol_candidate_extent;
  }

  // Where a moving track may be `ahead` s after `time`: the segment from
  // (ax, ay) to (bx, by). A patroller (with settings.patrol): its place on
  // its line going to and fro, within the patrol margin; any other: anywhere
  // on its line of motion within its travel since it was seen (it may turn
  // back at any time).
  static void reach_of(const Track& t, double time, double ahead, const MoverTrackerSettings& s,
                       double& ax, double& ay, double& bx, double& by) noexcept {
    const double since = ahead + (time - t.last_seen);
    if (s.patrol && patrols(t, s)) {
      const double lo = t.along_lo;
      const double hi = t.along_hi;
      const double length = hi - lo;
      const double now =
          std::clamp((t.x - t.anchor_x) * t.axis_x + (t.y - t.anchor_y) * t.axis_y, lo, hi);
      const double across = -(t.x - t.anchor_x) * t.axis_y + (t.y - t.anchor_y) * t.axis_x;
      // Unfolded onto a circle of 2 * length: going up, then down.
      double phase = t.direction > 0 ? now - lo : 2.0 * length - (now - lo);
      phase = std::fmod(phase + t.patrol_speed * since, 2.0 * length);
      const double along = lo + (phase <= length ? phase : 2.0 * length - phase);
      const double spread = s.patrol_margin + s.patrol_growth * since;
      const double px = t.anchor_x - across * t.axis_y;
      const double py = t.anchor_y + across * t.axis_x;
      ax = px + (along - spread) * t.axis_x;
      ay = py + (along - spread) * t.axis_y;
      bx = px + (along + spread) * t.axis_x;
      by = py + (along + spread) * t.axis_y;
      return;
    }
    ax = t.x - t.vx * since;
    ay = t.y - t.vy * since;
    bx = t.x + t.vx * since;
    by = t.y + t.vy * since;
  }

  // The least, over the moving tracks, of the distance between a robot of
  // `robot_radius` at (x, y) `ahead` s after the last update and where the
  // track may be then, less both radii and the clearance; +inf without
  // moving tracks. Tracks that are not patrollers count only within the
  // horizon (beyond it nothing is known of them).
  double margin_at(double x, double y, double ahead, double robot_radius,
                   const MoverTrackerSettings& s, double clearance) const noexcept {
    double least = std::numeric_limits<double>::infinity();
    const double reach = robot_radius + s.assumed_radius + clearance;
    for (const Track& t : tracks_) {
      if (!t.live || !t.mover)
        continue;
      if (ahead > s.horizon + 1e-9 && !(s.patrol && patrols(t, s)))
        continue;
      double ax = 0.0;
      double ay = 0.0;
      double bx = 0.0;
      double by = 0.0;
      reach_of(t, last_time_, ahead, s, ax, ay, bx, by);
      least = std::fmin(least, segment_distance(x, y, ax, ay, bx, by) - reach);
    }
    return least;
  }

  // A lane a patroller was seen going to and fro on (patrol model); kept
  // from episode to episode (reset() keeps them, forget_lanes() does not):
  // a mover seen on a known lane at its speed is a patroller at once.
  struct KnownLane {
    bool used = false;
    double anchor_x = 0.0;
    double anchor_y = 0.0;
    double axis_x = 1.0;
    double axis_y = 0.0;
    double along_lo = 0.0;
    double along_hi = 0.0;
    double speed = 0.0;
    double learned = 0.0;  // s (the tracker's time in last_episode) of the last sighting
    // Episodes (reset() to reset()) in which its patroller was seen: a
    // lane of a true patroller is seen in every episode that passes it;
    // one that another robot's to and fro made, seldom again.
    std::uint32_t episodes = 0;
    std::uint64_t last_episode = 0;  // the tracker's episode of the last count
  };
  static constexpr std::size_t kMaxLanes = 8;
  const std::array<KnownLane, kMaxLanes>& known_lanes() const noexcept { return lanes_; }
  // Episodes so far (reset() calls): KnownLane::last_episode's clock.
  std::uint64_t episode() const noexcept { return episode_; }
  void forget_lanes() noexcept {
    for (KnownLane& lane : lanes_)
      lane.used = false;
  }

  // Pulls the ends of the known lanes and of the patrollers' lines in to
  // where a mover's centre can be: `blocked(x, y)` says a wall is too near a
  // centre at (x, y). Each end is walked to from the line's middle in steps
  // of `step` m and set at the last free point before a blocked one; a line
  // whose middle is blocked (or whose ends are not numbers) is left as it
  // is. A known lane pulled in to less than patrol_min_extent is forgotten.
  // No allocation.
  template <class Blocked>
  void keep_lanes_off(const Blocked& blocked, double step, const MoverTrackerSettings& s) noexcept {
    if (!(step > 0.0))
      return;
    const auto pull_in = [&blocked, step](double ax, double ay, double ux, double uy, double& lo,
                                          double& hi) {
      const double middle = 0.5 * (lo + hi);
      if (!std::isfinite(lo) || !std::isfinite(hi) || blocked(ax + middle * ux, ay + middle * uy))
        return;
      // The farthest point from the middle towards `end` before a blocked one.
      const auto free_to = [&](double end) {
        const double length = std::fabs(end - middle);
        const double sign = end >= middle ? 1.0 : -1.0;
        double last = middle;
        for (double walked = step;; walked += step) {
          const double d = walked >= length ? end : middle + sign * walked;
          if (blocked(ax + d * ux, ay + d * uy))
            return last;
          if (walked >= length)
            return end;
          last = d;
        }
      };
      const double new_lo = free_to(lo);
      const double new_hi = free_to(hi);
      lo = new_lo;
      hi = new_hi;
    };
    for (KnownLane& lane : lanes_) {
      if (!lane.used)
        continue;
      pull_in(lane.anchor_x, lane.anchor_y, lane.axis_x, lane.axis_y, lane.along_lo, lane.along_hi);
      // Between walls closer than a patroller's shortest lane: not one
      // (the fit of something beside a wall, whose hits were the wall's).
      if (lane.along_hi - lane.along_lo < s.patrol_min_extent)
        lane.used = false;
    }
    for (Track& t : tracks_) {
      if (patrols(t, s))
        pull_in(t.anchor_x, t.anchor_y, t.axis_x, t.axis_y, t.along_lo, t.along_hi);
    }
  }

  // A new episode: the tracks end (the known lanes stay).
  void reset() noexcept {
    ++episode_;
    count_ = 0;
    next_ = 0;
    moved_in_rays_ = 0;
    last_time_ = -1e300;
    for (Track& t : tracks_)
      t.live = false;
  }

  // Feeds the scan of one control step (a second call with the same time is
  // ignored); returns the rays (bit k: ray k) whose hit moved in.
  // `static_rays` (bit k: ray k): hits the caller knows are of something
  // that stays (a wall in the robot's map): neither moved in nor a track's.
  // Whether update() has seen `time` already (a second update at the same
  // time changes nothing).
  bool updated_at(double time) const noexcept { return time == last_time_; }

  std::uint32_t update(const NavigationObservation& o, const MoverTrackerSettings& s,
                       std::uint32_t static_rays = 0) noexcept {
    if (o.time == last_time_)
      return moved_in_rays_;
    last_time_ = o.time;
    if (!std::isfinite(o.x) || !std::isfinite(o.y) || !std::isfinite(o.heading) ||
        !std::isfinite(o.time)) {
      moved_in_rays_ = 0;
      return 0;
    }
    Scan& now = ring_[next_];
    store(o, now, static_rays);
    moved_in_rays_ = 0;
    const std::size_t lag = s.lag_steps < kHistory ? s.lag_steps : kHistory - 1;
    if (count_ >= lag && lag > 0)
      moved_in_rays_ = moved_in(now, ring_[(next_ + kHistory - lag) % kHistory], s);
    next_ = (next_ + 1) % kHistory;
    if (count_ < kHistory)
      ++count_;
    associate(now, o.time, s);
    return moved_in_rays_;
  }

  // The primitives of `safe` that keep clear of the moving tracks (see the
  // file comment), for a robot at `o` with these limits.
  std::uint64_t clear_actions(std::uint64_t safe, const NavigationObservation& o, double max_speed,
                              double max_turn_rate, double decision_period,
                              const MoverTrackerSettings& s) const noexcept {
    bool any = false;
    for (const Track& t : tracks_)
      any = any || (t.live && t.mover);
    if (!any || safe == 0)
      return safe;
    std::array<double, kMotionPrimitives> margin{};
    double best = -std::numeric_limits<double>::infinity();
    for (std::size_t p = 0; p < kMotionPrimitives; ++p) {
      if (((safe >> p) & 1U) == 0)
        continue;
      const VelocityCommand c =
          command_for(static_cast<MotionPrimitive>(p), max_speed, max_turn_rate);
      margin[p] = plan_margin(o, c, decision_period, s);
      best = std::fmax(best, margin[p]);
    }
    std::uint64_t clear = 0;
    for (std::size_t p = 0; p < kMotionPrimitives; ++p) {
      if (((safe >> p) & 1U) != 0 && (best >= 0.0 ? margin[p] >= 0.0 : margin[p] >= best - 0.05))
        clear |= std::uint64_t{1} << p;
    }
    return clear;
  }

  // The distance (m) from (x, y) to the nearest moving track's centre; +inf
  // when there is none.
  double nearest_mover(double x, double y) const noexcept {
    double nearest = std::numeric_limits<double>::infinity();
    for (const Track& t : tracks_) {
      if (t.live && t.mover)
        nearest = std::fmin(nearest, std::hypot(t.x - x, t.y - y));
    }
    return nearest;
  }

  // The rays of `o` whose hit is of a moving track (within assumed_radius
  // + gate of its centre predicted to o.time; bit k: ray k); with
  // `patrol_only`, of a patroller or a patrol candidate only.
  std::uint32_t mover_rays(const NavigationObservation& o, const MoverTrackerSettings& s,
                           bool patrol_only = false) const noexcept {
    std::uint32_t rays = 0;
    const double surface = s.assumed_radius + s.gate;
    const std::size_t count = o.rays < kMaxNavigationRays ? o.rays : kMaxNavigationRays;
    for (const Track& t : tracks_) {
      if (!t.live || !t.mover || (patrol_only && !patrols(t, s) && !patrol_candidate(t, s)))
        continue;
      const double elapsed = o.time - t.last_seen;
      const double px = t.x + t.vx * elapsed;
      const double py = t.y + t.vy * elapsed;
      for (std::size_t k = 0; k < count; ++k) {
        if (!std::isfinite(o.range[k]) || !(o.range[k] < o.max_range - 1e-6))
          continue;
        const double direction = o.heading + o.angle[k];
        const double reach = o.robot_radius + std::fmax(0.0, o.range[k]);
        const double hx = o.x + reach * std::cos(direction);
        const double hy = o.y + reach * std::sin(direction);
        if (std::hypot(hx - px, hy - py) <= surface)
          rays |= std::uint32_t{1} << k;
      }
    }
    return rays;
  }

  // Whether the line through (bx, by) along (bax, bay) is the line through
  // (ax, ay) along (aax, aay) (unit axes): within 0.25 rad of it and
  // kLaneMatch off it there (two fits of one lane; learn_lane,
  // crossing_gate.hpp).
  static bool same_line(double aax, double aay, double ax, double ay, double bax, double bay,
                        double bx, double by) noexcept {
    return std::fabs(aax * bax + aay * bay) > std::cos(0.25) &&
           std::fabs(-(bx - ax) * aay + (by - ay) * aax) < kLaneMatch;
  }

  // The rays whose hit moved in at the last update (bit k: ray k).
  std::uint32_t moved_in_rays() const noexcept { return moved_in_rays_; }
  const std::array<Track, kMaxTracks>& tracks() const noexcept { return tracks_; }

 private:
  struct Scan {
    std::size_t rays = 0;
    double ox = 0.0;  // the robot's centre
    double oy = 0.0;
    double heading = 0.0;
    std::array<double, kMaxNavigationRays> angle{};  // relative to the heading
    std::array<double, kMaxNavigationRays> reach{};  // from the centre (max range when no hit)
    std::array<double, kMaxNavigationRays> x{};      // hit point (world)
    std::array<double, kMaxNavigationRays> y{};
    std::array<bool, kMaxNavigationRays> hit{};
  };

  // A ray of `static_rays` keeps its reach (the space before it was free)
  // but not its hit.
  static void store(const NavigationObservation& o, Scan& scan,
                    std::uint32_t static_rays) noexcept {
    scan.rays = o.rays < kMaxNavigationRays ? o.rays : kMaxNavigationRays;
    scan.ox = o.x;
    scan.oy = o.y;
    scan.heading = o.heading;
    for (std::size_t k = 0; k < scan.rays; ++k) {
      const double range = o.range[k];
      const bool valid = std::isfinite(range) && std::isfinite(o.angle[k]);
      scan.angle[k] = valid ? o.angle[k] : 0.0;
      scan.hit[k] = valid && range < o.max_range - 1e-6 && ((static_rays >> k) & 1U) == 0;
      const double length = valid ? std::fmin(o.max_range, std::fmax(0.0, range)) : 0.0;
      scan.reach[k] = valid ? o.robot_radius + length : -1.0;  // -1: saw nothing
      const double direction = o.heading + scan.angle[k];
      scan.x[k] = o.x + scan.reach[k] * std::cos(direction);
      scan.y[k] = o.y + scan.reach[k] * std::sin(direction);
    }
  }

  // Rays of `now` whose hit lies where both old rays around it reached farther.
  static std::uint32_t moved_in(const Scan& now, const Scan& old,
                                const MoverTrackerSettings& s) noexcept {
    std::uint32_t rays = 0;
    for (std::size_t k = 0; k < now.rays; ++k) {
      if (!now.hit[k])
        continue;
      const double dx = now.x[k] - old.ox;
      const double dy = now.y[k] - old.oy;
      const double distance = std::hypot(dx, dy);
      const double bearing = std::atan2(dy, dx) - old.heading;
      // The nearest old ray on each side of the bearing (within a quarter turn).
      double left_gap = std::numbers::pi / 2.0;
      double right_gap = std::numbers::pi / 2.0;
      double left_reach = -1.0;
      double right_reach = -1.0;
      for (std::size_t j = 0; j < old.rays; ++j) {
        const double d = wrap_to_pi(old.angle[j] - bearing);
        if (d >= 0.0 && d < left_gap) {
          left_gap = d;
          left_reach = old.reach[j];
        }
        if (d <= 0.0 && -d < right_gap) {
          right_gap = -d;
          right_reach = old.reach[j];
        }
      }
      const double needed = distance + s.free_margin;
      if (left_reach >= needed && right_reach >= needed)
        rays |= std::uint32_t{1} << k;
    }
    return rays;
  }

  // Continues the tracks with the hits around them, then starts tracks for
  // the groups of moved-in hits that no track explains.
  void associate(const Scan& now, double time, const MoverTrackerSettings& s) noexcept {
    const double surface = s.assumed_radius + s.gate;  // hits this close to a centre are its
    for (Track& t : tracks_) {
      if (!t.live)
        continue;
      double px = 0.0;
      double py = 0.0;
      predicted_centre(t, time, s, px, py);
      std::uint32_t hits = 0;
      for (std::size_t k = 0; k < now.rays; ++k) {
        if (now.hit[k] && std::hypot(now.x[k] - px, now.y[k] - py) <= surface)
          hits |= std::uint32_t{1} << k;
      }
      if (hits == 0)
        continue;
      double cx = px;
      double cy = py;
      fit_centre(now, hits, s.assumed_radius, cx, cy);
      update_track(t, cx, cy, time, s);
    }
    // Groups of neighbouring moved-in hits (the rays are in angle order,
    // the last next to the first): start at a ray that does not continue a
    // group from the ray before it.
    std::size_t start = 0;
    for (std::size_t i = 0; now.rays > 1 && i < now.rays; ++i) {
      if (!joined(now, (i + now.rays - 1) % now.rays, i, s)) {
        start = i;
        break;
      }
    }
    std::size_t k = 0;
    while (k < now.rays) {
      const std::size_t first = (start + k) % now.rays;
      ++k;
      if (((moved_in_rays_ >> first) & 1U) == 0)
        continue;
      std::uint32_t group = std::uint32_t{1} << first;
      double sx = now.x[first];
      double sy = now.y[first];
      double n = 1.0;
      std::size_t last = first;
      while (k < now.rays) {
        const std::size_t next = (start + k) % now.rays;
        if (!joined(now, last, next, s))
          break;
        group |= std::uint32_t{1} << next;
        sx += now.x[next];
        sy += now.y[next];
        n += 1.0;
        last = next;
        ++k;
      }
      bool explained = false;
      for (const Track& t : tracks_) {
        explained = explained || (t.live && t.last_seen == time &&
                                  std::hypot(sx / n - t.x, sy / n - t.y) <= surface);
      }
      if (explained)
        continue;
      double cx = sx / n;
      double cy = sy / n;
      fit_centre(now, group, s.assumed_radius, cx, cy);
      start_track(cx, cy, time);
    }
    for (Track& t : tracks_) {
      // Ended: not seen for forget_after, or seen but never moving (a
      // corner that showed once).
      const double keep = s.patrol && s.patrol_coast > s.forget_after && patrols(t, s)
                              ? s.patrol_coast
                              : s.forget_after;
      if (t.live && (time - t.last_seen > keep ||
                     (!t.mover && time - t.first_seen > 2.0 * s.velocity_window)))
        t.live = false;
    }
  }

  static bool joined(const Scan& now, std::size_t a, std::size_t b,
                     const MoverTrackerSettings& s) noexcept {
    return now.hit[a] && now.hit[b] &&
           std::hypot(now.x[b] - now.x[a], now.y[b] - now.y[a]) < s.join;
  }

  // The centre of a disc of `radius` behind the hits (bit k: ray k): the
  // mean of the hits each pushed `radius` on along its ray (the robot sees
  // the near side; the pushes' sideways errors cancel across the disc).
  static void fit_centre(const Scan& now, std::uint32_t hits, double radius, double& cx,
                         double& cy) noexcept {
    double sx = 0.0;
    double sy = 0.0;
    double n = 0.0;
    for (std::size_t k = 0; k < now.rays; ++k) {
      if (((hits >> k) & 1U) == 0)
        continue;
      const double dx = now.x[k] - now.ox;
      const double dy = now.y[k] - now.oy;
      const double d = std::hypot(dx, dy);
      if (!(d > 1e-9))
        continue;
      sx += now.x[k] + radius * dx / d;
      sy += now.y[k] + radius * dy / d;
      n += 1.0;
    }
    if (n > 0.0) {
      cx = sx / n;
      cy = sy / n;
    }
  }

  void start_track(double cx, double cy, double time) noexcept {
    // A free slot, or the one seen longest ago.
    std::size_t slot = 0;
    for (std::size_t i = 0; i < kMaxTracks; ++i) {
      if (!tracks_[i].live) {
        slot = i;
        break;
      }
      if (tracks_[i].last_seen < tracks_[slot].last_seen)
        slot = i;
    }
    Track& t = tracks_[slot];
    t = Track{};
    t.live = true;
    t.x = cx;
    t.y = cy;
    t.first_seen = time;
    t.last_seen = time;
    push_trail(t, time);
  }

  // Where track `t` is at `time`: a patroller (with the patrol model) where
  // its patrol brings it (reach_of's middle), any other on at its velocity.
  static void predicted_centre(const Track& t, double time, const MoverTrackerSettings& s,
                               double& px, double& py) noexcept {
    if (s.patrol && patrols(t, s)) {
      double ax = 0.0;
      double ay = 0.0;
      double bx = 0.0;
      double by = 0.0;
      reach_of(t, time, 0.0, s, ax, ay, bx, by);
      px = 0.5 * (ax + bx);
      py = 0.5 * (ay + by);
      return;
    }
    const double elapsed = time - t.last_seen;
    px = t.x + t.vx * elapsed;
    py = t.y + t.vy * elapsed;
  }

  void update_track(Track& t, double cx, double cy, double time,
                    const MoverTrackerSettings& s) noexcept {
    double px = 0.0;
    double py = 0.0;
    predicted_centre(t, time, s, px, py);
    t.x = 0.5 * px + 0.5 * cx;
    t.y = 0.5 * py + 0.5 * cy;
    t.last_seen = time;
    push_trail(t, time);
    // Velocity: the least-squares slope of the centres within the window.
    double n = 0.0;
    double mt = 0.0;
    double mx = 0.0;
    double my = 0.0;
    for (std::size_t i = 0; i < t.trail_count; ++i) {
      const std::size_t at = (t.trail_next + kTrail - 1 - i) % kTrail;
      if (time - t.trail_t[at] > s.velocity_window)
        break;
      n += 1.0;
      mt += t.trail_t[at];
      mx += t.trail_x[at];
      my += t.trail_y[at];
    }
    if (n < 2.0)
      return;
    mt /= n;
    mx /= n;
    my /= n;
    double stt = 0.0;
    double stx = 0.0;
    double sty = 0.0;
    for (std::size_t i = 0; i < static_cast<std::size_t>(n); ++i) {
      const std::size_t at = (t.trail_next + kTrail - 1 - i) % kTrail;
      const double dt = t.trail_t[at] - mt;
      stt += dt * dt;
      stx += dt * (t.trail_x[at] - mx);
      sty += dt * (t.trail_y[at] - my);
    }
    if (!(stt > 0.0))
      return;
    t.vx = stx / stt;
    t.vy = sty / stt;
    const double speed = std::hypot(t.vx, t.vy);
    if (speed > s.max_mover_speed) {
      t.vx *= s.max_mover_speed / speed;
      t.vy *= s.max_mover_speed / speed;
    }
    if (t.trail_count >= 2 && time - t.first_seen >= 0.5 * s.velocity_window &&
        speed >= s.min_speed && !t.mover) {
      t.mover = true;
      t.mover_since = time;
    }
    if (t.mover && s.patrol) {
      follow_patrol(t, time);
      if (patrols(t, s))
        learn_lane(t, time);
      else
        adopt_lane(t, s);
    }
  }

  // Whether lane `a` was last seen before lane `b`: the tracker's time
  // restarts with each episode (reset()), so the episode comes first.
  static bool last_seen_before(const KnownLane& a, const KnownLane& b) noexcept {
    return a.last_episode != b.last_episode ? a.last_episode < b.last_episode
                                            : a.learned < b.learned;
  }

  // The ends of track t's line (its turns) along a known lane's axis.
  static void along_lane(const KnownLane& lane, const Track& t, double& lo, double& hi) noexcept {
    const double sign = lane.axis_x * t.axis_x + lane.axis_y * t.axis_y >= 0.0 ? 1.0 : -1.0;
    const double shift =
        (t.anchor_x - lane.anchor_x) * lane.axis_x + (t.anchor_y - lane.anchor_y) * lane.axis_y;
    const double a = shift + sign * t.along_lo;
    const double b = shift + sign * t.along_hi;
    lo = std::fmin(a, b);
    hi = std::fmax(a, b);
  }

  // Records a patroller's lane (merged with a known one on the same line);
  // with every slot taken, the lane last seen longest ago gives way.
  void learn_lane(const Track& t, double time) noexcept {
    std::size_t slot = kMaxLanes;
    std::size_t oldest = 0;
    bool merge = false;
    for (std::size_t i = 0; i < kMaxLanes; ++i) {
      const KnownLane& lane = lanes_[i];
      if (!lane.used) {
        if (slot == kMaxLanes)
          slot = i;
        continue;
      }
      if (!lanes_[oldest].used || last_seen_before(lane, lanes_[oldest]))
        oldest = i;
      // On the same line and overlapping it (not only with the track's
      // middle on it: the known lane's ends were pulled in off the walls,
      // keep_lanes_off, and a fit whose middle lies beyond them took a slot
      // of its own at each update, until copies filled every slot).
      double lo = 0.0;
      double hi = 0.0;
      along_lane(lane, t, lo, hi);
      if (same_line(lane.axis_x, lane.axis_y, lane.anchor_x, lane.anchor_y, t.axis_x, t.axis_y,
                    t.anchor_x, t.anchor_y) &&
          hi > lane.along_lo - kLaneMatch && lo < lane.along_hi + kLaneMatch) {
        slot = i;
        merge = true;
        break;
      }
    }
    if (slot == kMaxLanes)
      slot = oldest;
    KnownLane& lane = lanes_[slot];
    if (lane.used && merge) {
      // The same lane seen again, on the known lane's line: an end moves
      // out towards a longer fit's by kLaneGrow of the difference at each
      // update, and never in (a fit of a partly hidden patroller is short:
      // moving in, measured in the README, session 21, cost `dynamic`'s
      // long lanes more than it gave `narrow_channel`).
      double lo = 0.0;
      double hi = 0.0;
      along_lane(lane, t, lo, hi);
      if (lo < lane.along_lo)
        lane.along_lo += kLaneGrow * (lo - lane.along_lo);
      if (hi > lane.along_hi)
        lane.along_hi += kLaneGrow * (hi - lane.along_hi);
    } else {
      lane.used = true;
      lane.anchor_x = t.anchor_x;
      lane.anchor_y = t.anchor_y;
      lane.axis_x = t.axis_x;
      lane.axis_y = t.axis_y;
      lane.along_lo = t.along_lo;
      lane.along_hi = t.along_hi;
    }
    lane.speed = t.patrol_speed;
    lane.learned = time;
    if (!merge) {
      lane.episodes = 1;
      lane.last_episode = episode_;
    } else if (lane.last_episode != episode_) {
      ++lane.episodes;
      lane.last_episode = episode_;
    }
  }

  // A mover not (yet) seen turning at both ends, on a known lane at its
  // speed: that lane's patroller (its place and direction its own).
  void adopt_lane(Track& t, const MoverTrackerSettings& s) const noexcept {
    const double speed = std::hypot(t.vx, t.vy);
    if (!(speed >= s.min_speed))
      return;
    for (const KnownLane& lane : lanes_) {
      if (!lane.used || lane.episodes < s.adopt_episodes)
        continue;
      const double dx = t.x - lane.anchor_x;
      const double dy = t.y - lane.anchor_y;
      const double along = dx * lane.axis_x + dy * lane.axis_y;
      const double across = -dx * lane.axis_y + dy * lane.axis_x;
      const double v = t.vx * lane.axis_x + t.vy * lane.axis_y;
      if (std::fabs(across) > kLaneMatch || along < lane.along_lo - kLaneMatch ||
          along > lane.along_hi + kLaneMatch || std::fabs(v) < std::cos(0.8) * speed ||
          std::fabs(speed - lane.speed) > kLaneSpeedMatch)
        continue;
      t.axis_x = lane.axis_x;
      t.axis_y = lane.axis_y;
      t.anchor_x = lane.anchor_x;
      t.anchor_y = lane.anchor_y;
      t.along_lo = lane.along_lo;
      t.along_hi = lane.along_hi;
      t.across_lo = 0.0;
      t.across_hi = 0.0;
      t.turned_lo = true;
      t.turned_hi = true;
      t.patrol_speed = lane.speed;
      t.direction = v > 0.0 ? 1 : -1;
      return;
    }
  }

  // The patrol model's fit (Track) after a new sample.
  static void follow_patrol(Track& t, double time) noexcept {
    if (t.patrol_count > 0 &&
        time - t.patrol_t[(t.patrol_next + kPatrolSamples - 1) % kPatrolSamples] <
            kPatrolPeriod - 1e-9)
      return;
    t.patrol_t[t.patrol_next] = time;
    t.patrol_x[t.patrol_next] = t.x;
    t.patrol_y[t.patrol_next] = t.y;
    t.patrol_next = (t.patrol_next + 1) % kPatrolSamples;
    if (t.patrol_count < kPatrolSamples)
      ++t.patrol_count;
    t.turned_lo = false;
    t.turned_hi = false;
    t.seen_lo = 0.0;
    t.seen_hi = 0.0;
    const std::size_t n = t.patrol_count;
    if (n < 8)
      return;
    const std::size_t first = (t.patrol_next + kPatrolSamples - n) % kPatrolSamples;
    double mx = 0.0;
    double my = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      mx += t.patrol_x[(first + i) % kPatrolSamples];
      my += t.patrol_y[(first + i) % kPatrolSamples];
    }
    mx /= static_cast<double>(n);
    my /= static_cast<double>(n);
    double sxx = 0.0;
    double syy = 0.0;
    double sxy = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const double dx = t.patrol_x[(first + i) % kPatrolSamples] - mx;
      const double dy = t.patrol_y[(first + i) % kPatrolSamples] - my;
      sxx += dx * dx;
      syy += dy * dy;
      sxy += dx * dy;
    }
    const double angle = 0.5 * std::atan2(2.0 * sxy, sxx - syy);
    t.axis_x = std::cos(angle);
    t.axis_y = std::sin(angle);
    t.anchor_x = mx;
    t.anchor_y = my;
    // Each sample's place along and across the axis; the turns are found
    // and the width measured on the median of each and its kMedianReach
    // neighbours on either side: a centre that a wall next to the mover
    // pulled off for a sample or two (its hits taken for the mover's) makes
    // no turn and does not widen the line (so the patroller stays one).
    std::array<double, kPatrolSamples> along_of{};
    std::array<double, kPatrolSamples> across_of{};
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t at = (first + i) % kPatrolSamples;
      const double dx = t.patrol_x[at] - mx;
      const double dy = t.patrol_y[at] - my;
      along_of[i] = dx * t.axis_x + dy * t.axis_y;
      across_of[i] = -dx * t.axis_y + dy * t.axis_x;
    }
    // Turns: reversals of the position along the axis by more than the
    // hysteresis, walked in time order.
    constexpr double kHysteresis = 0.1;
    t.across_lo = 0.0;
    t.across_hi = 0.0;
    int direction = 0;
    double extreme = 0.0;
    double extreme_t = 0.0;
    std::size_t extreme_i = 0;
    double lo_t = 0.0;
    double hi_t = 0.0;
    // A turn's place and time: the sample farthest out, as it was (not its
    // median: where few rays fall on the mover, the centre estimate reaches
    // an end for a sample or two), from kMedianReach before the medians'
    // extreme to where the medians came back.
    const auto turn_at = [&](std::size_t extreme_at, std::size_t back_at, int side,
                             double& when) noexcept {
      const std::size_t from = extreme_at >= kMedianReach ? extreme_at - kMedianReach : 0;
      const std::size_t to = back_at;
      double out = along_of[extreme_at];
      when = t.patrol_t[(first + extreme_at) % kPatrolSamples];
      for (std::size_t j = from; j <= to; ++j) {
        if (side * (along_of[j] - out) > 0.0) {
          out = along_of[j];
          when = t.patrol_t[(first + j) % kPatrolSamples];
        }
      }
      return out;
    };
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t at = (first + i) % kPatrolSamples;
      // The last kMedianReach samples as they are: their median would lag
      // (no later neighbours), and they tell where the mover goes now.
      const bool latest = i + kMedianReach >= n;
      const double along = latest ? along_of[i] : median_around(along_of, n, i);
      const double across = latest ? across_of[i] : median_around(across_of, n, i);
      t.across_lo = std::fmin(t.across_lo, across);
      t.across_hi = std::fmax(t.across_hi, across);
      t.seen_lo = i == 0 ? along_of[i] : std::fmin(t.seen_lo, along_of[i]);
      t.seen_hi = i == 0 ? along_of[i] : std::fmax(t.seen_hi, along_of[i]);
      const double when = t.patrol_t[at];
      if (i == 0 || (direction != 0 && direction * (along - extreme) > 0.0)) {
        extreme = along;  // the first, or still going the same way
        extreme_t = when;
        extreme_i = i;
      } else if (direction == 0) {
        if (std::fabs(along - extreme) > kHysteresis) {
          direction = along > extreme ? 1 : -1;
          extreme = along;
          extreme_t = when;
          extreme_i = i;
        }
      } else if (direction * (extreme - along) > kHysteresis) {
        double turn_t = extreme_t;
        const double turn = turn_at(extreme_i, i, direction, turn_t);
        if (direction > 0) {  // came back from the top end
          t.along_hi = t.turned_hi ? std::fmax(t.along_hi, turn) : turn;
          t.turned_hi = true;
          hi_t = turn_t;
        } else {
          t.along_lo = t.turned_lo ? std::fmin(t.along_lo, turn) : turn;
          t.turned_lo = true;
          lo_t = turn_t;
        }
        direction = -direction;
        extreme = along;
        extreme_t = when;
        extreme_i = i;
      }
    }
    t.direction = direction >= 0 ? 1 : -1;
    if (t.turned_lo && t.turned_hi && std::fabs(hi_t - lo_t) > kPatrolPeriod)
      t.patrol_speed = (t.along_hi - t.along_lo) / std::fabs(hi_t - lo_t);
    else
      t.patrol_speed = std::fabs(t.vx * t.axis_x + t.vy * t.axis_y);
  }

  // The median of values[i - kMedianReach .. i + kMedianReach] (those of
  // the first n that exist; of an even count, the mean of the middle two).
  static double median_around(const std::array<double, kPatrolSamples>& values, std::size_t n,
                              std::size_t i) noexcept {
    std::array<double, 2 * kMedianReach + 1> window{};
    std::size_t count = 0;
    const std::size_t from = i >= kMedianReach ? i - kMedianReach : 0;
    const std::size_t to = i + kMedianReach < n ? i + kMedianReach : n - 1;
    for (std::size_t j = from; j <= to; ++j) {
      // Insertion into the sorted window.
      std::size_t k = count++;
      while (k > 0 && window[k - 1] > values[j]) {
        window[k] = window[k - 1];
        --k;
      }
      window[k] = values[j];
    }
    return count % 2 == 1 ? window[count / 2] : 0.5 * (window[count / 2 - 1] + window[count / 2]);
  }

  static void push_trail(Track& t, double time) noexcept {
    t.trail_t[t.trail_next] = time;
    t.trail_x[t.trail_next] = t.x;
    t.trail_y[t.trail_next] = t.y;
    t.trail_next = (t.trail_next + 1) % kTrail;
    if (t.trail_count < kTrail)
      ++t.trail_count;
  }

  // The better of the two plans of a primitive (file comment): the least,
  // over the horizon, of the distance between the robot's centre and a
  // moving track's less both radii and the clearance, for a robot that
  // drives `c` for `drive` seconds and then stands, and for one that drives
  // it all the horizon; one pass over the horizon for both.
  double plan_margin(const NavigationObservation& o, const VelocityCommand& c, double drive,
                     const MoverTrackerSettings& s) const noexcept {
    constexpr double kStep = 0.1;
    struct Pose {
      double x;
      double y;
      double heading;
      double least;
      void advance(const VelocityCommand& command) noexcept {
        heading += command.omega * kStep;
        x += command.v * kStep * std::cos(heading);
        y += command.v * kStep * std::sin(heading);
      }
    };
    const int steps = static_cast<int>(std::ceil(s.horizon / kStep));
    constexpr double kNone = std::numeric_limits<double>::infinity();
    Pose stopping{o.x, o.y, o.heading, kNone};
    Pose holding{o.x, o.y, o.heading, kNone};
    const double reach = o.robot_radius + s.assumed_radius + s.clearance;
    for (int i = 1; i <= steps; ++i) {
      const double t = kStep * static_cast<double>(i);
      if (t <= drive + 1e-9)
        stopping.advance(c);
      if (t <= s.horizon + 1e-9)
        holding.advance(c);
      for (const Track& track : tracks_) {
        if (!track.live || !track.mover)
          continue;
        double ax = 0.0;
        double ay = 0.0;
        double bx = 0.0;
        double by = 0.0;
        reach_of(track, o.time, t, s, ax, ay, bx, by);
        stopping.least = std::fmin(
            stopping.least, segment_distance(stopping.x, stopping.y, ax, ay, bx, by) - reach);
        holding.least = std::fmin(holding.least,
                                  segment_distance(holding.x, holding.y, ax, ay, bx, by) - reach);
      }
    }
    return std::fmax(stopping.least, holding.least);
  }

  std::array<Scan, kHistory> ring_{};
  std::size_t count_ = 0;
  std::size_t next_ = 0;
  std::array<Track, kMaxTracks> tracks_{};
  std::array<KnownLane, kMaxLanes> lanes_{};
  std::uint64_t episode_ = 0;  // reset() calls: KnownLane::episodes
  std::uint32_t moved_in_rays_ = 0;
  double last_time_ = -1e300;
};

}  // namespace swarm::core
