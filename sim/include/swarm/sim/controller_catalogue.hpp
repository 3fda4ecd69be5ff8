// The controllers swarm_sim (and HIL) can run, by name. A kind that learns
// keeps its state from one episode to the next, so the episodes of one seed
// run in order; the others are independent per episode and can run in
// parallel.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "swarm/core/guidance_map.hpp"
#include "swarm/sim/controller.hpp"

namespace swarm::sim {

struct ControllerKind {
  std::string_view name;
  std::string_view description;
  bool learns = false;
  bool shares_rules = false;      // takes part in the public rule set (--share)
  bool saves_population = false;  // --save-populations / --load
};

class SwarmChannel;

// What a run gives the controllers it makes.
struct ControllerContext {
  // The swarm's board: learning kinds publish and hear arrival estimates
  // (the leader estimate) on it, and, with share_rules, the XCS kinds share
  // rules through it (swarm_sim --share on). Null: every robot is alone.
  SwarmChannel* board = nullptr;
  bool share_rules = true;
  // Learning kinds: steer by the way through the robot's own map
  // (core/guidance_map.hpp); false: by the goal's bearing.
  bool map_guidance = true;
  // Evaluation: a motion is not reversed at the next decision (core
  // NavigatorSettings::commit_motion).
  bool commit_motion = true;
  // Evaluation, guided: a robot that makes no progress for 10 s moves
  // towards its guidance point (core NavigatorSettings::stall_recovery).
  bool stall_recovery = true;
  // Learning kinds: track movers and mask the motions that would meet one
  // (core NavigatorSettings::movers).
  bool predict_movers = false;
  // Learning kinds, with predict_movers and map guidance: the crossing gate
  // (core NavigatorSettings::crossing_gate, core::enable_crossing_gate).
  bool crossing_gate = false;
  bool evaluation = false;  // learning kinds: exploit only, no learning
  // Learning kinds: a saved population (core/population_codec.hpp) every
  // robot starts from; empty: start empty. Checked with
  // check_population_for before use.
  std::span<const std::uint8_t> initial_population;
  // Learning kinds: the map (read_saved_map) the robot's map starts from;
  // null: an empty map.
  const core::KeptMap<>* initial_map = nullptr;
};

// Empty when `bytes` is a population the controller can load (the XCS
// kinds), otherwise what is wrong with it.
std::string check_population_for(std::string_view controller, std::span<const std::uint8_t> bytes);
// The saved population of an XCS controller (empty for the others).
std::vector<std::uint8_t> population_of(RobotController& controller);
// Reads a saved map (core/map_codec.hpp) for the learning controllers into
// `kept` (validated with their guidance settings); empty, or what is wrong
// with it (`kept` unchanged then).
std::string read_saved_map(std::span<const std::uint8_t> bytes, core::KeptMap<>& kept);
// Why a learning controller's first episode would drop `kept` (read with
// read_saved_map) for a robot of `radius` m starting at `start` with its
// goal at `goal`: another robot radius, or the start or the goal off the
// map or within half the guidance margin of its edge. Empty: it keeps it.
std::string saved_map_misfit(const core::KeptMap<>& kept, double radius, Vec2 start, Vec2 goal);
// The saved map of a learning controller (empty for the others, and for
// one that never started an episode).
std::vector<std::uint8_t> map_of(RobotController& controller);
// A learning controller's decisions, and those at which evaluation's
// commit_motion or stall_recovery, or the crossing gate, chose instead of
// the learner (core NavigatorSettings); all 0 for the other kinds.
struct NavigatorCounts {
  std::uint64_t decisions = 0;
  std::uint64_t committed_motions = 0;
  std::uint64_t stall_recoveries = 0;
  std::uint64_t gated_decisions = 0;
};
NavigatorCounts navigator_counts_of(RobotController& controller);

std::span<const ControllerKind> controller_kinds() noexcept;
const ControllerKind* find_controller_kind(std::string_view name) noexcept;

// A controller of the named kind for robot `robot` of a run with `seed`
// (learning kinds seed their generators from both); nullptr when the name
// is unknown.
std::unique_ptr<RobotController> make_controller(std::string_view name, std::uint64_t seed,
                                                 std::size_t robot,
                                                 const ControllerContext& context = {});

}  // namespace swarm::sim
