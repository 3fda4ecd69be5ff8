// The 2-D multi-robot world of the simulator: a walled rectangular arena,
// static obstacles (an indexed scene), moving circular obstacles on waypoint
// paths, and disc robots with unicycle kinematics and range sensors, all
// advanced by a fixed time step. Capacities are fixed; after construction a
// step allocates nothing. Randomness (sensor noise, dropout) comes from the
// world's own seeded generator.
//
// Rules of the world (documented for users of the simulator):
// - A contact is a robot's disc overlapping a wall, an obstacle or another
//   robot after a step. The robot is put back at its position before that
//   step with speed zero; the turn of that step is kept (turning on the
//   spot cannot make a disc touch anything), so a blocked robot can always
//   turn away. The contact is counted once per contact episode (a new count
//   only after a step without contact).
// - A robot whose centre is within its goal radius has reached its goal: it
//   stops and stays where it is, as an obstacle for the others.
// - Range sensors see walls, static and moving obstacles and other robots;
//   a reading beyond the maximum range is reported as the maximum range.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "swarm/core/random.hpp"
#include "swarm/sim/geometry.hpp"
#include "swarm/sim/kinematics.hpp"
#include "swarm/sim/scene_index.hpp"
#include "swarm/sim/waypoint_path.hpp"

namespace swarm::sim {

inline constexpr std::size_t kMaxRobots = 256;
inline constexpr std::size_t kMaxMovingObstacles = 64;
inline constexpr std::size_t kMaxRangeRays = 32;

struct RangeSensorModel {
  std::size_t rays = 8;
  // Ray angles relative to the heading (rad); the first `rays` are used.
  std::array<double, kMaxRangeRays> angles{};
  double max_range = 2.0;  // m
  double noise_std = 0.0;  // m, Gaussian noise added to each reading
  double dropout = 0.0;    // probability that a reading is lost (reported as max range)

  // `rays` evenly spaced angles starting straight ahead, counter-clockwise.
  static RangeSensorModel evenly_spaced(std::size_t rays, double max_range);
};

// One robot's range readings of a step (metres, max_range when nothing).
struct RangeScan {
  std::size_t rays = 0;
  std::array<double, kMaxRangeRays> distance{};
  std::array<bool, kMaxRangeRays> dropped{};
};

struct RobotSetup {
  UnicycleState start;
  double radius = 0.2;
  UnicycleLimits limits;
  Vec2 goal;
  double goal_radius = 0.3;
};

struct MovingObstacle {
  WaypointPath path = WaypointPath::fixed_at({});
  double radius = 0.3;
};

// What a robot touched when a contact began.
enum class ContactKind : std::uint8_t {
  kStatic,          // a wall or a static obstacle
  kMovingObstacle,  // a moving obstacle
  kRobot,           // another robot still driving
  kRobotAtGoal,     // another robot standing at its goal
};
inline constexpr std::size_t kContactKinds = 4;

// What happens to each robot, for the episode statistics.
struct RobotRecord {
  UnicycleState state;
  bool reached_goal = false;
  bool in_contact = false;
  std::uint32_t contacts = 0;
  // contacts by what the robot touched at the start of each contact streak
  std::array<std::uint32_t, kContactKinds> contacts_by_kind{};
  std::uint32_t steps = 0;  // steps driven before reaching the goal
  double path_length = 0.0;
};

struct WorldSetup {
  double width = 10.0;  // arena [0, width] x [0, height], walls on its border
  double height = 10.0;
  double time_step = 0.1;  // s
  RangeSensorModel sensor = RangeSensorModel::evenly_spaced(8, 2.0);
  std::uint64_t seed = 1;
};

struct WorldBuildResult;

class World {
 public:
  // Checks the setup and builds the static index (the only allocations).
  static WorldBuildResult build(const WorldSetup& setup, const StaticScene& obstacles,
                                std::span<const MovingObstacle> moving,
                                std::span<const RobotSetup> robots);

  // Advances every robot by one time step; commands[i] drives robot i
  // (ignored once it reached its goal). Moving obstacles follow their paths.
  void step(std::span<const MotionCommand> commands) noexcept;

  // Range readings of robot i at the current time.
  void sense(std::size_t robot, RangeScan& scan) noexcept;

  std::size_t robot_count() const noexcept { return robot_count_; }
  const RobotRecord& robot(std::size_t i) const noexcept { return records_[i]; }
  const RobotSetup& robot_setup(std::size_t i) const noexcept { return setups_[i]; }
  std::size_t moving_obstacle_count() const noexcept { return moving_count_; }
  Circle moving_obstacle(std::size_t i) const noexcept;
  bool all_at_goal() const noexcept;
  double time() const noexcept { return time_; }
  std::uint64_t step_count() const noexcept { return steps_; }
  const WorldSetup& setup() const noexcept { return setup_; }

 private:
  World(const WorldSetup& setup, SceneIndex index);
  // What the robot's disc at `state` touches (the first found: static
  // scene, then moving obstacles and robots), if anything.
  std::optional<ContactKind> touches_anything(std::size_t robot,
                                              const UnicycleState& state) noexcept;
  // Robots and moving obstacles whose disc comes within `reach` of
  // `centre` (robot `skip` left out), written to candidates_; returns how
  // many. Uses the dynamic grid when there are many of them.
  std::size_t dynamic_discs_near(Vec2 centre, double reach, std::size_t skip) noexcept;
  void index_dynamic_discs() noexcept;
  Circle dynamic_disc(std::size_t item) const noexcept;

  // Uniform grid over the arena of the robots and moving obstacles, by
  // centre, rebuilt once a step (after the obstacles moved, before the
  // robots do); queries widen by the most a robot moves in a step.
  struct DynamicGrid {
    bool enabled = false;
    double cell_size = 1.0;
    std::size_t columns = 1;
    std::size_t rows = 1;
    std::vector<std::uint32_t> cell_start;  // columns * rows + 1
    std::array<std::uint16_t, kMaxRobots + kMaxMovingObstacles> items{};
    std::array<std::uint32_t, kMaxRobots + kMaxMovingObstacles> cell_of{};
  };

  WorldSetup setup_;
  SceneIndex index_;
  SceneQueryScratch scratch_;
  core::Random rng_;
  std::array<MovingObstacle, kMaxMovingObstacles> moving_{};
  std::array<Vec2, kMaxMovingObstacles> moving_position_{};
  std::size_t moving_count_ = 0;
  std::array<RobotSetup, kMaxRobots> setups_{};
  std::array<RobotRecord, kMaxRobots> records_{};
  std::size_t robot_count_ = 0;
  DynamicGrid grid_;
  double largest_dynamic_radius_ = 0.0;
  double largest_robot_step_ = 0.0;  // m, max speed times the time step
  std::array<double, kMaxRangeRays> ray_cos_{};
  std::array<double, kMaxRangeRays> ray_sin_{};
  std::array<Circle, kMaxRobots + kMaxMovingObstacles> candidates_{};
  std::array<std::uint16_t, kMaxRobots + kMaxMovingObstacles> candidate_items_{};
  double time_ = 0.0;
  std::uint64_t steps_ = 0;
};

struct WorldBuildResult {
  std::optional<World> world;
  std::string error;  // names what is wrong otherwise
};

}  // namespace swarm::sim
