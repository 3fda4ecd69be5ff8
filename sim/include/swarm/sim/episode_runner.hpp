// Runs one episode of a world with one controller per robot: each step every
// robot observes (range scan, pose, goal, neighbours' messages), its
// controller decides, and the world steps; the episode ends when every robot
// is at its goal or at the step limit. Each controller hears
// finish_episode once: when its robot reaches the goal, or at the end. It records each robot's
// outcome and, if asked, a trajectory trace. Buffers are sized at construction, so an episode
// allocates nothing (the controllers permitting).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "swarm/sim/controller.hpp"
#include "swarm/sim/world.hpp"

namespace swarm::sim {

struct RobotEpisodeResult {
  std::uint32_t steps = 0;  // steps driven (to the goal, or the step limit)
  bool reached_goal = false;
  std::uint32_t collisions = 0;
  double path_length = 0.0;                                       // m
  std::array<std::uint32_t, kContactKinds> collisions_by_kind{};  // see ContactKind
};

// One robot's pose at one step (t = step * time step).
struct TracePoint {
  std::uint32_t step = 0;
  std::uint32_t robot = 0;
  double x = 0.0;
  double y = 0.0;
  double theta = 0.0;
};

struct EpisodeRunSettings {
  std::uint32_t step_limit = 1000;
  std::size_t max_robots = kMaxRobots;  // most robots an episode will have
  bool record_trace = false;
  std::uint32_t trace_every = 1;     // record every n-th step (and the last)
  double communication_range = 0.0;  // m; 0: robots hear nobody
};

struct EpisodeOutcome {
  std::uint32_t steps = 0;  // steps of the episode
  bool all_reached = false;
  bool failed = false;  // a RemoteSwarm failed: the episode ended early
  std::span<const RobotEpisodeResult> robots;
  std::span<const TracePoint> trace;
};

class EpisodeRunner {
 public:
  explicit EpisodeRunner(const EpisodeRunSettings& settings);

  // Runs the world from its current state; controllers[i] drives robot i
  // (world.robot_count() controllers, at most max_robots). The outcome's
  // spans stay valid until the next run.
  EpisodeOutcome run(World& world, std::span<RobotController* const> controllers);

  // The same with every robot decided by a remote swarm (HIL).
  EpisodeOutcome run(World& world, RemoteSwarm& remote);

  const EpisodeRunSettings& settings() const noexcept { return settings_; }

 private:
  void record(const World& world, std::uint32_t step);
  // The trace after a step, the last point and the results of the run.
  void record_step(const World& world, std::uint32_t step, bool& last_recorded);
  EpisodeOutcome finish_run(const World& world, std::size_t robots, std::uint32_t step,
                            bool last_recorded, bool failed);

  EpisodeRunSettings settings_;
  std::vector<MotionCommand> commands_;
  std::vector<RobotEpisodeResult> results_;
  std::vector<TracePoint> trace_;
  std::array<NeighbourMessage, kMaxRobots> neighbours_{};
  std::array<bool, kMaxRobots> finished_{};  // finish_episode called
  Observation observation_;
  std::vector<Observation> observations_;  // one per robot, for a RemoteSwarm
};

}  // namespace swarm::sim
