// The baselines in a U-shaped trap whose mouth faces the robot and whose
// back wall stands between it and the goal: the potential field is caught
// in the trap's local minimum, Bug2 follows the walls out and arrives.
#include "swarm/sim/baselines.hpp"

#include <gtest/gtest.h>

#include <vector>

namespace swarm::sim {
namespace {

struct EpisodeOutcome {
  bool reached = false;
  std::uint32_t contacts = 0;
  double final_x = 0.0;
};

EpisodeOutcome run_u_trap(RobotController& controller, int step_limit) {
  WorldSetup setup;
  setup.width = 12.0;
  setup.height = 8.0;
  setup.time_step = 0.1;
  setup.sensor = RangeSensorModel::evenly_spaced(8, 2.0);
  StaticScene scene;
  scene.add(Segment{{5.0, 2.5}, {7.0, 2.5}});  // lower arm
  scene.add(Segment{{7.0, 2.5}, {7.0, 5.5}});  // back wall
  scene.add(Segment{{5.0, 5.5}, {7.0, 5.5}});  // upper arm
  RobotSetup robot;
  robot.start = {2.0, 4.0, 0.0, 0.0, 0.0};
  robot.radius = 0.15;
  robot.goal = {10.0, 4.0};
  robot.goal_radius = 0.3;
  std::vector<RobotSetup> robots{robot};
  auto built = World::build(setup, scene, {}, robots);
  EXPECT_TRUE(built.world.has_value()) << built.error;
  World& world = *built.world;
  Observation observation;
  observe(world, 0, observation);
  controller.start_episode(observation);
  for (int step = 0; step < step_limit && !world.all_at_goal(); ++step) {
    observe(world, 0, observation);
    const MotionCommand command = controller.decide(observation);
    world.step(std::span(&command, 1));
  }
  return {world.robot(0).reached_goal, world.robot(0).contacts, world.robot(0).state.x};
}

TEST(Baselines, PotentialFieldIsCaughtInTheUTrap) {
  PotentialFieldController apf;
  const EpisodeOutcome outcome = run_u_trap(apf, 3000);
  EXPECT_FALSE(outcome.reached);
  EXPECT_LT(outcome.final_x, 7.0);  // still inside, before the back wall
}

TEST(Baselines, Bug2EscapesTheUTrapAndReachesTheGoal) {
  Bug2Controller bug2;
  const EpisodeOutcome outcome = run_u_trap(bug2, 3000);
  EXPECT_TRUE(outcome.reached);
  EXPECT_EQ(outcome.contacts, 0U);
}

TEST(Baselines, PotentialFieldReachesAGoalInTheOpen) {
  WorldSetup setup;
  RobotSetup robot;
  robot.start = {1.0, 1.0, 0.0, 0.0, 0.0};
  robot.goal = {8.0, 7.0};
  std::vector<RobotSetup> robots{robot};
  auto built = World::build(setup, {}, {}, robots);
  ASSERT_TRUE(built.world.has_value());
  PotentialFieldController apf;
  Observation o;
  observe(*built.world, 0, o);
  apf.start_episode(o);
  for (int step = 0; step < 1000 && !built.world->all_at_goal(); ++step) {
    observe(*built.world, 0, o);
    const MotionCommand c = apf.decide(o);
    built.world->step(std::span(&c, 1));
  }
  EXPECT_TRUE(built.world->robot(0).reached_goal);
  EXPECT_EQ(built.world->robot(0).contacts, 0U);
}

}  // namespace
}  // namespace swarm::sim
