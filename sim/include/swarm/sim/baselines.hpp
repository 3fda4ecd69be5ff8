// Non-learning baselines a robotics engineer would otherwise pick, both
// deterministic: an artificial potential field (attraction to the goal,
// repulsion from range readings; Khatib 1986) and a Bug2 goal seeker with
// wall following (Lumelsky and Stepanov 1987).
#pragma once

#include "swarm/sim/controller.hpp"

namespace swarm::sim {

struct PotentialFieldGains {
  double attraction = 1.0;    // pull towards the goal (unit vector times this)
  double repulsion = 0.3;     // push from each reading closer than `influence`
  double influence = 1.0;     // m
  double max_speed = 0.5;     // m/s
  double heading_gain = 3.0;  // omega = gain * heading error
};

class PotentialFieldController final : public RobotController {
 public:
  explicit PotentialFieldController(const PotentialFieldGains& gains = {}) : gains_(gains) {}
  void start_episode(const Observation&) override {}
  MotionCommand decide(const Observation& observation) override;

 private:
  PotentialFieldGains gains_;
};

struct Bug2Settings {
  double max_speed = 0.4;  // m/s
  double heading_gain = 3.0;
  double obstacle_ahead = 0.35;   // m: a front reading below this starts wall following
  double wall_distance = 0.3;     // m kept to the wall while following it
  double m_line_tolerance = 0.1;  // m: "on the M-line"
  // s of wall following after which the robot heads for the goal again on a
  // new M-line from where it is, if the way to the goal is free (boundaries
  // that never meet the M-line, for example after following one obstacle
  // onto another, would otherwise be followed for ever).
  double give_up_after = 40.0;
};

// Bug2: drive along the M-line (start to goal); on meeting an obstacle,
// follow its boundary (keeping it on the right) until the M-line is met
// again closer to the goal than where the obstacle was hit, or, after
// `give_up_after` seconds, start over with a new M-line from there.
class Bug2Controller final : public RobotController {
 public:
  explicit Bug2Controller(const Bug2Settings& settings = {}) : settings_(settings) {}
  void start_episode(const Observation& first) override;
  MotionCommand decide(const Observation& observation) override;
  bool following_wall() const noexcept { return following_; }

 private:
  double reading_towards(const Observation& o, double relative_angle) const noexcept;
  Bug2Settings settings_;
  Vec2 start_;
  bool following_ = false;
  double hit_distance_ = 0.0;  // distance to the goal where the wall was met
  double followed_for_ = 0.0;  // s of the current wall following
  double last_time_ = 0.0;
};

}  // namespace swarm::sim
