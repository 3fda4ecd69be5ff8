// The swarm's leader estimate and plan feasibility (Shao, Lin and Zhang
// 2013, eqs. 13-15), fixed-size and allocation-free.
//
// eq. (13): a robot at p_i moving at its expected speed v_i along azimuth
// theta_i meets its target (at p_g, moving at v_g along theta_g) at the
// smallest t >= 0 with |(p_i + v_i t u(theta_i)) - (p_g + v_g t u(theta_g))|
// <= Sigma, Sigma the target's safety radius: a quadratic in t.
//
// Leader: among the robots heard within `stale_after` seconds that are not
// yet at their target and have a finite estimate, the one with the smallest
// estimated time, ties by the lowest id. When it falls silent (or arrives)
// the next one takes over at once: the election is a pure function of what
// each robot has heard, so robots that heard the same agree.
//
// eq. (14), as this project reads it: P_system is the share of the robots
// heard (not yet at their target) whose estimated meeting time t_i is finite
// and t_i <= horizon_factor * t_leader. The paper writes |t_i| <= t_leader;
// with the leader the fastest robot that would be the leader alone, so the
// horizon factor (default 2) says how much slower than the leader a robot
// may be for the plan to count as feasible. With nobody to lead (all
// arrived, or nothing heard) P_system is 1.
//
// eq. (15): fit3 = 1 when P_system >= 0.65 (swarm_fitness.hpp).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>

namespace swarm::core {

// Position, expected speed and azimuth of a robot or of its target.
struct MotionEstimate {
  Eigen::Vector2d position = Eigen::Vector2d::Zero();
  double speed = 0.0;    // m/s
  double azimuth = 0.0;  // rad
};

// eq. (13): the earliest t >= 0 at which the robot is within `safety_radius`
// of the target, both moving straight at constant speed; nullopt when never.
inline std::optional<double> predicted_meeting_time(const MotionEstimate& robot,
                                                    const MotionEstimate& target,
                                                    double safety_radius) noexcept {
  // Relative offset a and relative velocity b: |a + b t|^2 = Sigma^2.
  const Eigen::Vector2d a = robot.position - target.position;
  const Eigen::Vector2d b =
      robot.speed * Eigen::Vector2d(std::cos(robot.azimuth), std::sin(robot.azimuth)) -
      target.speed * Eigen::Vector2d(std::cos(target.azimuth), std::sin(target.azimuth));
  const double c = a.squaredNorm() - safety_radius * safety_radius;
  if (c <= 0.0)
    return 0.0;  // already within the safety radius
  const double bb = b.squaredNorm();
  const double ab = a.dot(b);
  if (bb == 0.0 || ab >= 0.0)
    return std::nullopt;  // not closing in
  const double discriminant = ab * ab - bb * c;
  if (discriminant < 0.0)
    return std::nullopt;  // passes by farther than the safety radius
  // Smaller root, written without cancellation: t = c / (-ab + sqrt(D)).
  return c / (-ab + std::sqrt(discriminant));
}

// What one robot says about itself (published by each robot; the leader's
// is the swarm's t_leader).
struct ArrivalEstimate {
  std::uint32_t robot = 0;
  double time_to_target = std::numeric_limits<double>::infinity();  // s; inf: never
  bool at_target = false;
  double heard_at = 0.0;  // s, the listener's clock when it was heard
};

// What a robot tells the swarm each decision (swarm/leader): its own
// motion, target and eq. (13) arrival estimate, and the leader and P_system
// it computes from what it hears (eqs. 14-15). A plain record; transport
// carries it, SwarmFeasibility takes its ArrivalEstimate.
struct SwarmEstimate {
  std::uint16_t robot = 0;
  std::uint64_t sequence_number = 0;
  double stamp = 0.0;  // s, the sender's monotonic clock
  MotionEstimate motion;
  Eigen::Vector2d target = Eigen::Vector2d::Zero();
  double time_to_target = std::numeric_limits<double>::infinity();  // s; inf: never
  bool at_target = false;
  std::uint16_t leader_robot = 0;
  double t_leader = 0.0;
  double p_system = 1.0;
  std::uint16_t swarm_size = 0;

  [[nodiscard]] ArrivalEstimate arrival(double heard_at) const noexcept {
    return {robot, time_to_target, at_target, heard_at};
  }
};

struct LeaderView {
  std::uint32_t robot = 0;
  double t_leader = 0.0;
};

struct FeasibilitySettings {
  double stale_after = 2.0;     // s: estimates older than this are forgotten
  double horizon_factor = 2.0;  // eq. (14) reading, see above
};

// What one robot knows of the swarm's estimates, for robot ids below
// kMaxRobots; allocation-free.
class SwarmFeasibility {
 public:
  static constexpr std::size_t kMaxRobots = 256;

  explicit SwarmFeasibility(const FeasibilitySettings& settings = {}) noexcept
      : settings_(settings) {}

  // Records an estimate (its own or a neighbour's); ids >= kMaxRobots and
  // non-finite times other than +inf are ignored (returns false).
  bool hear(const ArrivalEstimate& estimate) noexcept {
    if (estimate.robot >= kMaxRobots || std::isnan(estimate.time_to_target) ||
        estimate.time_to_target < 0.0 || !std::isfinite(estimate.heard_at))
      return false;
    Slot& slot = slots_[estimate.robot];
    slot.estimate = estimate;
    slot.known = true;
    return true;
  }

  // The leader at time `now`, if any robot qualifies.
  std::optional<LeaderView> leader(double now) const noexcept {
    std::optional<LeaderView> best;
    for (std::uint32_t id = 0; id < kMaxRobots; ++id) {
      const Slot& s = slots_[id];
      if (!fresh(s, now) || s.estimate.at_target || !std::isfinite(s.estimate.time_to_target))
        continue;
      if (!best || s.estimate.time_to_target < best->t_leader)
        best = LeaderView{id, s.estimate.time_to_target};
    }
    return best;
  }

  // eq. (14): the share of the robots heard (not at their target) that can
  // meet their target within horizon_factor * t_leader; 1 without a leader.
  double p_system(double now) const noexcept {
    const std::optional<LeaderView> lead = leader(now);
    std::size_t active = 0;
    std::size_t in_time = 0;
    for (const Slot& s : slots_) {
      if (!fresh(s, now) || s.estimate.at_target)
        continue;
      ++active;
      if (lead && s.estimate.time_to_target <= settings_.horizon_factor * lead->t_leader)
        ++in_time;
    }
    if (!lead || active == 0)
      return 1.0;
    return static_cast<double>(in_time) / static_cast<double>(active);
  }

  void clear() noexcept { slots_ = {}; }

 private:
  struct Slot {
    ArrivalEstimate estimate;
    bool known = false;
  };
  bool fresh(const Slot& s, double now) const noexcept {
    return s.known && now - s.estimate.heard_at <= settings_.stale_after;
  }

  FeasibilitySettings settings_;
  std::array<Slot, kMaxRobots> slots_{};
};

}  // namespace swarm::core
