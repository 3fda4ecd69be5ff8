// How a robot's situation becomes an XCS input, an XCS action becomes a
// motion command, and a step's outcome becomes a reward: pure functions and
// one small memory, no allocation, no I/O (used by the sim now and the
// firmware later).
//
// State encoding (kNavigationConditionBits = 22 bits, bit 0 first):
//   bits 0-15   obstacles, 8 sectors of 45 degrees around the heading
//               (sector 0 straight ahead, counter-clockwise): per sector two
//               bits, "near" (the shortest range reading in the sector is
//               below the safety radius R of eq. 11) and "close" (below the
//               caution distance). A sector without a ray copies the nearer
//               of its neighbours' readings.
//   bits 16-18  the bearing, relative to the heading, of the guidance point
//               (guidance_map.hpp: the way to the goal through the robot's
//               own map) or, without guidance, of the goal; 8 sectors of 45
//               degrees centred on straight ahead, Gray-coded (neighbouring
//               sectors differ in one bit, so '#' can cover two).
//   bit 19      the goal is within goal_near_distance.
//   bit 20      without guidance: escape mode: the robot made no progress
//               towards its goal for stall_time and follows the boundary in
//               its way (a Bug-like memory that makes traps such as the
//               U-shape learnable: inside the trap "goal ahead, wall ahead"
//               means "follow the wall" only in this mode).
//               With guidance: 0, or with the mover tracker on
//               (NavigatorSettings::movers, mover_tracker.hpp) whether a
//               tracked mover masks driving forward.
//   bit 21      without guidance: the side the boundary is kept on in
//               escape mode (1: left). With guidance: 0, or with the mover
//               tracker on whether a tracked mover is within its
//               near_distance.
//   With guidance the robot needs no escape memory: the way leads out of a
//   trap once the robot has seen it.
//
// Actions (motion primitives, kMotionPrimitives = 7): forward, forward-left
// arc, forward-right arc, turn left on the spot, turn right on the spot,
// slow forward, back off.
//
// Reward of a decision (payoff scale 0..1000), computed by the robot from
// its own observations:
//   goal reached                        1000, the trial ends
//   a contact during the decision          0, the trial ends
//   otherwise, guided                   200 + 400 * progress, progress the
//                                       distance driven towards the guidance
//                                       point of the decision less
//                                       drift_penalty (1) times the distance
//                                       driven across that direction, over
//                                       the most a decision can drive (in
//                                       [-1, 1]): driving 45 degrees off the
//                                       way earns nothing, so the robot turns
//                                       onto it instead of drifting beside it
//   otherwise, seeking the goal         200 + 400 * progress, progress the
//                                       decrease of the distance to the goal
//                                       over the most a decision can drive
//                                       (in [-1, 1])
//   otherwise, in escape mode           200 + 400 * advance when the boundary
//                                       is on the chosen side within the
//                                       caution distance (advance: distance
//                                       driven along the heading over the
//                                       most a decision can drive), else 300
//   unsafe (fit1 = -1, eq. 11)          at most 100 (the paper's safety
//                                       fitness as a penalty)
// The base of 200 keeps a step without progress worth less than the goal
// over the horizon (200 / (1 - gamma) = 690 < 1000 at gamma = 0.71); with
// 500 (1720) driving about outweighed reaching the goal.
//
// Safety shield (safe_actions): the primitives that would drive into a
// sector closer than shield_distance are masked out of action selection.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <numbers>

#include "swarm/core/swarm_fitness.hpp"
#include "swarm/core/ternary.hpp"

namespace swarm::core {

inline constexpr std::size_t kNavigationSectors = 8;
inline constexpr std::size_t kNavigationConditionBits = 22;
inline constexpr std::size_t kMaxNavigationRays = 32;

enum class MotionPrimitive : std::uint8_t {
  kForward,
  kForwardLeft,
  kForwardRight,
  kTurnLeft,
  kTurnRight,
  kSlowForward,
  kBackOff,
};
inline constexpr std::size_t kMotionPrimitives = 7;

struct VelocityCommand {
  double v = 0.0;      // m/s
  double omega = 0.0;  // rad/s
};

// The motion command of a primitive for a robot with these limits.
constexpr VelocityCommand command_for(MotionPrimitive primitive, double max_speed,
                                      double max_turn_rate) noexcept {
  switch (primitive) {
    case MotionPrimitive::kForward:
      return {max_speed, 0.0};
    case MotionPrimitive::kForwardLeft:
      return {0.6 * max_speed, 0.5 * max_turn_rate};
    case MotionPrimitive::kForwardRight:
      return {0.6 * max_speed, -0.5 * max_turn_rate};
    case MotionPrimitive::kTurnLeft:
      return {0.0, 0.75 * max_turn_rate};
    case MotionPrimitive::kTurnRight:
      return {0.0, -0.75 * max_turn_rate};
    case MotionPrimitive::kSlowForward:
      return {0.3 * max_speed, 0.0};
    case MotionPrimitive::kBackOff:
      return {-0.3 * max_speed, 0.0};
  }
  return {};
}

// What the robot knows at a decision: its range readings (with the rays'
// angles relative to the heading), its pose and its goal.
struct NavigationObservation {
  std::size_t rays = 0;
  std::array<double, kMaxNavigationRays> range{};  // m
  std::array<double, kMaxNavigationRays> angle{};  // rad, relative to the heading
  double max_range = 2.0;
  double x = 0.0;
  double y = 0.0;
  double heading = 0.0;  // rad
  double speed = 0.0;    // m/s, forward (for the arrival estimate, eq. 13)
  double goal_x = 0.0;
  double goal_y = 0.0;
  double time = 0.0;          // s
  double robot_radius = 0.2;  // m: ranges are measured from the rim
  bool contact = false;       // touched something since the last decision
  bool at_goal = false;       // within the goal radius
};

struct NavigationEncodingSettings {
  double safety_radius = 0.45;      // R of eq. (11), m from the robot's rim
  double caution_distance = 0.9;    // m
  double goal_near_distance = 1.5;  // m
  double stall_time = 8.0;          // s without progress before escape mode
  double progress_margin = 0.25;    // m that count as progress
  double escape_timeout = 60.0;     // s of escape mode before seeking again
  // Safety shield (safe_actions): the clearance, m from the robot's rim,
  // that a sector needs for the primitives driving into it.
  double shield_distance = 0.35;
};

inline double wrap_to_pi(double a) noexcept {
  a = std::remainder(a, 2.0 * std::numbers::pi);
  return a <= -std::numbers::pi ? a + 2.0 * std::numbers::pi : a;
}

// Distance from (x, y) to the segment from (ax, ay) to (bx, by).
inline double segment_distance(double x, double y, double ax, double ay, double bx,
                               double by) noexcept {
  const double dx = bx - ax;
  const double dy = by - ay;
  const double length2 = dx * dx + dy * dy;
  double u = length2 > 0.0 ? ((x - ax) * dx + (y - ay) * dy) / length2 : 0.0;
  u = std::clamp(u, 0.0, 1.0);
  return std::hypot(x - (ax + u * dx), y - (ay + u * dy));
}

// Sector (0..7) of a relative angle, sector 0 centred straight ahead.
inline std::size_t sector_of(double relative_angle) noexcept {
  const double a = wrap_to_pi(relative_angle) + std::numbers::pi / 8.0;  // shift by half a sector
  double turns = a / (2.0 * std::numbers::pi);
  turns -= std::floor(turns);
  const auto s = static_cast<std::size_t>(turns * static_cast<double>(kNavigationSectors));
  return s < kNavigationSectors ? s : kNavigationSectors - 1;
}

// Shortest reading per sector (a sector without a ray: the nearer of its
// neighbours').
inline std::array<double, kNavigationSectors> sector_ranges(
    const NavigationObservation& o) noexcept {
  constexpr double kNone = std::numeric_limits<double>::infinity();
  std::array<double, kNavigationSectors> ranges;
  ranges.fill(kNone);
  for (std::size_t k = 0; k < o.rays && k < kMaxNavigationRays; ++k) {
    double& r = ranges[sector_of(o.angle[k])];
    r = std::fmin(r, o.range[k]);
  }
  std::array<double, kNavigationSectors> filled = ranges;
  for (std::size_t s = 0; s < kNavigationSectors; ++s) {
    if (ranges[s] == kNone) {
      const double left = ranges[(s + 1) % kNavigationSectors];
      const double right = ranges[(s + kNavigationSectors - 1) % kNavigationSectors];
      filled[s] = std::fmin(std::fmin(left, right), o.max_range);
    }
  }
  return filled;
}

// The Bug-like escape memory behind bits 20 and 21.
class EscapeMemory {
 public:
  void reset(double distance_to_goal, double time) noexcept {
    escaping_ = false;
    keep_left_ = false;
    best_distance_ = distance_to_goal;
    best_time_ = time;
    entry_distance_ = distance_to_goal;
    entry_time_ = time;
  }

  // Updates the mode for this decision.
  void update(double distance_to_goal, double time, bool goal_way_blocked, double left_space,
              double right_space, const NavigationEncodingSettings& s) noexcept {
    if (distance_to_goal < best_distance_ - s.progress_margin) {
      best_distance_ = distance_to_goal;
      best_time_ = time;
    }
    if (!escaping_) {
      if (time - best_time_ > s.stall_time) {
        escaping_ = true;
        // Turn towards the freer side: the boundary then stays on the other.
        keep_left_ = right_space > left_space;
        entry_distance_ = best_distance_;
        entry_time_ = time;
      }
      return;
    }
    const bool closer = distance_to_goal < entry_distance_ - s.progress_margin;
    if ((closer && !goal_way_blocked) || time - entry_time_ > s.escape_timeout) {
      escaping_ = false;
      best_distance_ = distance_to_goal;
      best_time_ = time;
    }
  }

  bool escaping() const noexcept { return escaping_; }
  bool keep_left() const noexcept { return keep_left_; }

 private:
  bool escaping_ = false;
  bool keep_left_ = false;
  double best_distance_ = std::numeric_limits<double>::infinity();
  double best_time_ = 0.0;
  double entry_distance_ = 0.0;
  double entry_time_ = 0.0;
};

struct EncodedSituation {
  BitString<1> input;
  std::array<double, kNavigationSectors> sector_range{};
  double distance_to_goal = 0.0;
  std::size_t goal_sector = 0;
  double nearest_range = 0.0;  // shortest reading (fit1's d)
  // Guided (guidance_map.hpp): bits 16-18 give the bearing of the guidance
  // point, whose direction (world frame, rad) progress is measured along.
  bool guided = false;
  double guide_direction = 0.0;
};

inline constexpr std::array<std::uint8_t, kNavigationSectors> kGrayCode{0, 1, 3, 2, 6, 7, 5, 4};

// Bits 20 and 21: the escape memory's mode and side.
inline void set_escape_bits(EncodedSituation& e, const EscapeMemory& escape) noexcept {
  e.input.set_bit(20, escape.escaping());
  e.input.set_bit(21, escape.keep_left());
}

// The guidance point of a decision (guidance_map.hpp), world frame (m).
struct GuidancePoint {
  double x = 0.0;
  double y = 0.0;
};
// The 22-bit input of a decision (layout above). With a guidance point
// bits 16-18 give its bearing instead of the goal's.
inline EncodedSituation encode_situation(const NavigationObservation& o, const EscapeMemory& escape,
                                         const NavigationEncodingSettings& s,
                                         const GuidancePoint* guide = nullptr) noexcept {
  EncodedSituation e;
  e.sector_range = sector_ranges(o);
  e.nearest_range = o.max_range;
  for (std::size_t k = 0; k < o.rays && k < kMaxNavigationRays; ++k)
    e.nearest_range = std::fmin(e.nearest_range, o.range[k]);
  for (std::size_t sector = 0; sector < kNavigationSectors; ++sector) {
    e.input.set_bit(2 * sector, e.sector_range[sector] < s.safety_radius);
    e.input.set_bit(2 * sector + 1, e.sector_range[sector] < s.caution_distance);
  }
  const double dx = o.goal_x - o.x;
  const double dy = o.goal_y - o.y;
  e.distance_to_goal = std::hypot(dx, dy);
  double bearing = std::atan2(dy, dx);
  if (guide != nullptr && (guide->x != o.x || guide->y != o.y)) {
    bearing = std::atan2(guide->y - o.y, guide->x - o.x);
    e.guided = true;
    e.guide_direction = bearing;
  }
  e.goal_sector = sector_of(bearing - o.heading);
  const std::uint8_t gray = kGrayCode[e.goal_sector];
  for (std::size_t b = 0; b < 3; ++b)
    e.input.set_bit(16 + b, ((gray >> b) & 1U) != 0);
  e.input.set_bit(19, e.distance_to_goal < s.goal_near_distance);
  set_escape_bits(e, escape);
  return e;
}

// Safety shield: bit a set when primitive a may be chosen. A primitive that
// drives forward needs shield_distance of clearance ahead (sector 0) and, for
// an arc and full speed, on the side it turns to (sectors 1, 7); slow
// forward and back off need half of it ahead (sector 0) or behind (3-5).
// The turns on the spot cannot make a contact and are always allowed.
inline std::uint64_t safe_actions(const std::array<double, kNavigationSectors>& r,
                                  const NavigationEncodingSettings& s) noexcept {
  const double d = s.shield_distance;
  const bool ahead = r[0] >= d;
  const bool left = r[1] >= d;
  const bool right = r[7] >= d;
  const bool behind = std::fmin(r[4], std::fmin(r[3], r[5])) >= 0.5 * d;
  const auto bit = [](MotionPrimitive p, bool allowed) {
    return allowed ? std::uint64_t{1} << static_cast<unsigned>(p) : std::uint64_t{0};
  };
  return bit(MotionPrimitive::kForward, ahead && left && right) |
         bit(MotionPrimitive::kForwardLeft, ahead && left) |
         bit(MotionPrimitive::kForwardRight, ahead && right) |
         bit(MotionPrimitive::kTurnLeft, true) | bit(MotionPrimitive::kTurnRight, true) |
         bit(MotionPrimitive::kSlowForward, r[0] >= 0.5 * d) |
         bit(MotionPrimitive::kBackOff, behind);
}

inline std::uint64_t safe_actions(const EncodedSituation& e,
                                  const NavigationEncodingSettings& s) noexcept {
  return safe_actions(e.sector_range, s);
}

struct NavigationRewardSettings {
  double reached = 1000.0;
  double contact = 0.0;
  bool contact_ends_trial = true;
  double base = 200.0;
  double progress_gain = 400.0;
  double off_boundary = 300.0;  // escape mode without the boundary on the chosen side
  // Guided: what one metre driven across the guidance point's direction
  // takes off the progress (0: only the distance along it counts).
  double drift_penalty = 1.0;
  double unsafe_cap = 100.0;  // eq. (11) fit1 = -1
};

struct DecisionOutcome {
  double reward = 0.0;
  bool ends_trial = false;
};

// The reward of the decision that led from `before` to `now` (layout above);
// `reach` is the most a decision can drive (max speed times its duration).
inline DecisionOutcome decision_reward(const EncodedSituation& before,
                                       const NavigationObservation& before_pose,
                                       const EncodedSituation& now,
                                       const NavigationObservation& now_pose, bool was_escaping,
                                       bool keep_left, double reach,
                                       const NavigationEncodingSettings& s,
                                       const NavigationRewardSettings& r) noexcept {
  if (now_pose.at_goal)
    return {r.reached, true};
  if (now_pose.contact)
    return {r.contact, r.contact_ends_trial};
  const double scale = reach > 0.0 ? 1.0 / reach : 0.0;
  double reward = 0.0;
  if (before.guided) {
    // Progress along the way: the distance driven towards the guidance
    // point, less drift_penalty times the distance driven across that
    // direction (the cross-track error of path following).
    const double dx = now_pose.x - before_pose.x;
    const double dy = now_pose.y - before_pose.y;
    const double c = std::cos(before.guide_direction);
    const double sn = std::sin(before.guide_direction);
    const double along = (dx * c + dy * sn - r.drift_penalty * std::fabs(dy * c - dx * sn)) * scale;
    reward = r.base + r.progress_gain * std::fmax(-1.0, std::fmin(1.0, along));
  } else if (!was_escaping) {
    const double progress =
        std::fmax(-1.0, std::fmin(1.0, (before.distance_to_goal - now.distance_to_goal) * scale));
    reward = r.base + r.progress_gain * progress;
  } else {
    // The boundary on the kept side: sectors 1-2 (left) or 6-7 (right).
    const std::size_t a = keep_left ? 1 : 7;
    const std::size_t b = keep_left ? 2 : 6;
    const bool boundary = std::fmin(now.sector_range[a], now.sector_range[b]) < s.caution_distance;
    const double advance = ((now_pose.x - before_pose.x) * std::cos(before_pose.heading) +
                            (now_pose.y - before_pose.y) * std::sin(before_pose.heading)) *
                           scale;
    reward = boundary ? r.base + r.progress_gain * std::fmax(-1.0, std::fmin(1.0, advance))
                      : r.off_boundary;
  }
  if (safety_fitness(now.nearest_range, s.safety_radius) < 0.0)
    reward = std::fmin(reward, r.unsafe_cap);
  return {reward, false};
}

}  // namespace swarm::core
