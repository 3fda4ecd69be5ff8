// swarm_sim: the headless 2-D multi-robot simulator.
//   swarm_sim run --scenario FILE --controller NAME --episodes E --seed S --out DIR
//                 [--seeds K] [--robots N] [--step-limit L] [--jobs J]
//                 [--trace all|first-last|last|none] [--trace-every N]
//                 [--comm-range M] [--plot] [--no-progress]
//   swarm_sim experiment --scenario FILE --controllers LIST --seeds K --episodes E
//                 --out DIR [--jobs J] [--share on|off] [--robots N] [--step-limit L]
//                 [--seed S] [--trace ...] [--trace-every N] [--no-plot] [--no-progress]
//   swarm_sim bench --scenario FILE [--robots N] [--seconds T] [--controller NAME] [--rays N]
//   swarm_sim controllers
//   swarm_sim hil ...   (swarm_sim_hil.cpp: `run` with firmware_app processes as the robots)
// `run` writes DIR/episodes.csv, DIR/trajectories.csv, DIR/scenario.json and
// DIR/summary.json; the last stdout line is the summary as one JSON object.
// `experiment` runs each controller (as `run`, into DIR/<controller>/) on
// the same seeds, writes DIR/comparison.md and DIR/comparison.json and the
// figures (convergence, a trajectory per controller) into DIR, and ends with
// one JSON line per controller. `bench` prints one JSON line. Bad flags or scenario files: a
// message and exit code 2; a failure while running or writing: exit code 1.
//
// Seeds: episode e of seed s draws its start jitter and spawned robots from
// a generator seeded from (s, e, 1) and its sensor noise from (s, e, 2), so
// an episode's result does not depend on --jobs or on the other episodes.
// Controllers that learn keep their state over the episodes of one seed;
// then --jobs runs seeds in parallel, otherwise single episodes.
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "progress_bar.hpp"
#include "swarm/core/random.hpp"
#include "swarm/sim/controller_catalogue.hpp"
#include "swarm/sim/episode_runner.hpp"
#include "swarm/sim/path_planner.hpp"
#include "swarm/sim/scenario.hpp"
#include "swarm/sim/shared_rule_board.hpp"
#include "swarm_sim_commands.hpp"
#ifdef SWARM_SIM_WITH_DDS
#include "swarm/sim/hil/dds_swarm_channel.hpp"
#endif

extern char** environ;

namespace swarm::tools::sim_cli {
namespace {

using swarm::sim::EpisodeOutcome;
using swarm::sim::EpisodeRunner;
using swarm::sim::RobotController;
using swarm::sim::RobotEpisodeResult;
using swarm::sim::World;

// Decorrelated seeds from (seed, episode, stream).
std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t episode, std::uint64_t stream) {
  using swarm::core::splitmix64_mix;
  return splitmix64_mix(splitmix64_mix(splitmix64_mix(seed) ^ episode) ^ stream);
}

void append_number(std::string& out, double value, int precision) {
  char buffer[64];
  const auto result =
      std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::fixed, precision);
  out.append(buffer, result.ptr);
}

void append_number(std::string& out, std::uint64_t value) {
  char buffer[24];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, result.ptr);
}

struct BenchOptions {
  std::string scenario_file;
  std::optional<std::size_t> robots;
  double seconds = 2.0;
  std::string controller = "wander";
  std::uint64_t seed = 1;
  std::optional<std::size_t> rays;  // override the scenario's ray count (evenly spaced)
};

// A piece of work for one thread: some episodes of one seed, in order.
struct WorkUnit {
  std::uint64_t seed;
  std::size_t first_episode;
  std::size_t episode_count;
};

struct EpisodeRow {
  std::uint64_t seed;
  std::size_t episode;
  std::size_t robot;
  RobotEpisodeResult result;
  double shortest_path = 0.0;  // planner's length from the start (m); NaN when none
};

// The shortest-path fields of the goals a unit has met (one per goal,
// robot radius and goal radius; built on first use).
class ShortestPathCache {
 public:
  ShortestPathCache(const swarm::sim::StaticScene& scene, double width, double height)
      : scene_(scene), width_(width), height_(height) {}

  double length(const RobotSetup& robot) {
    for (const Entry& e : entries_) {
      if (e.goal.x == robot.goal.x && e.goal.y == robot.goal.y && e.radius == robot.radius &&
          e.goal_radius == robot.goal_radius)
        return lookup(e, robot);
    }
    swarm::sim::PathFieldRequest request;
    request.arena_width = width_;
    request.arena_height = height_;
    request.robot_radius = robot.radius;
    request.goal = robot.goal;
    request.goal_radius = robot.goal_radius;
    auto built = swarm::sim::ShortestPathField::build(scene_, request);
    entries_.push_back({robot.goal, robot.radius, robot.goal_radius, std::move(built.field)});
    return lookup(entries_.back(), robot);
  }

 private:
  struct Entry {
    swarm::sim::Vec2 goal;
    double radius;
    double goal_radius;
    std::optional<swarm::sim::ShortestPathField> field;
  };
  static double lookup(const Entry& e, const RobotSetup& robot) {
    if (!e.field)
      return std::nan("");
    return e.field->length_from({robot.start.x, robot.start.y}).value_or(std::nan(""));
  }
  const swarm::sim::StaticScene& scene_;
  double width_;
  double height_;
  std::vector<Entry> entries_;
};

struct UnitOutput {
  std::vector<EpisodeRow> rows;
  swarm::sim::NavigatorCounts counts;  // summed over the unit's robots
  std::string episodes_csv;
  std::string trajectories_csv;
  std::string error;
};

bool traced(TraceChoice choice, std::size_t episode, std::size_t episodes) {
  switch (choice) {
    case TraceChoice::kAll:
      return true;
    case TraceChoice::kFirstAndLast:
      return episode == 0 || episode + 1 == episodes;
    case TraceChoice::kLast:
      return episode + 1 == episodes;
    case TraceChoice::kNone:
      return false;
  }
  return false;
}

UnitOutput run_unit(const RunContext& context, const WorkUnit& unit,
                    std::atomic<std::size_t>& episodes_done) {
  UnitOutput out;
  // The swarm's board (public rule set, arrival estimates): one per unit,
  // i.e. per seed for the controllers that learn (their episodes of a seed
  // run in one unit).
  std::unique_ptr<swarm::sim::SwarmChannel> board;
  if (context.remote != nullptr) {
    // The firmware processes share over their own DDS participants.
  } else if (context.dds) {
#ifdef SWARM_SIM_WITH_DDS
    // One partition per simulated swarm, so that parallel units (--jobs)
    // and other runs on the domain never hear each other.
    swarm::sim::DdsChannelSettings settings;
    settings.domain_id = context.dds_domain;
    settings.partition = "swarm_sim-" + std::to_string(::getpid()) + "-" +
                         std::to_string(unit.seed) + "-" + std::to_string(unit.first_episode);
    settings.profiles_file = context.dds_profiles;
    auto created = swarm::sim::DdsSwarmChannel::create(context.robots, settings);
    if (!created) {
      out.error = "seed " + std::to_string(unit.seed) + ": " + created.error;
      return out;
    }
    board = std::move(created.channel);
#endif
  } else {
    board = std::make_unique<swarm::sim::SharedRuleBoard>();
  }
  swarm::sim::ControllerContext controller_context;
  controller_context.board = board.get();
  controller_context.share_rules = context.share_rules && !context.evaluation;
  controller_context.map_guidance = context.map_guidance;
  controller_context.commit_motion = context.commit_motion;
  controller_context.stall_recovery = context.stall_recovery;
  controller_context.predict_movers = context.predict_movers;
  controller_context.crossing_gate = context.crossing_gate;
  controller_context.evaluation = context.evaluation;
  controller_context.initial_population = context.initial_population;
  std::vector<std::unique_ptr<RobotController>> owned;
  std::vector<RobotController*> controllers;
  for (std::size_t i = 0; context.remote == nullptr && i < context.robots; ++i) {
    if (!context.initial_maps.empty())
      controller_context.initial_map =
          context.initial_maps[context.initial_maps.size() == 1 ? 0 : i].get();
    owned.push_back(
        swarm::sim::make_controller(context.controller, unit.seed, i, controller_context));
    controllers.push_back(owned.back().get());
  }
  EpisodeRunSettings traced_settings = context.runner_settings;
  traced_settings.record_trace = true;
  EpisodeRunSettings untraced_settings = context.runner_settings;
  untraced_settings.record_trace = false;
  std::optional<EpisodeRunner> traced_runner;
  std::optional<EpisodeRunner> untraced_runner;
  const double dt = context.scenario->world.time_step;
  ShortestPathCache shortest(context.scene, context.scenario->world.width,
                             context.scenario->world.height);

  for (std::size_t e = unit.first_episode; e < unit.first_episode + unit.episode_count; ++e) {
    if (context.stop_before_episode && context.stop_before_episode())
      break;
    swarm::core::Random placement(derive_seed(unit.seed, e, 1));
    auto placed = swarm::sim::place_episode_robots(*context.scenario, context.robots, placement);
    if (!placed.error.empty()) {
      out.error = "seed " + std::to_string(unit.seed) + " episode " + std::to_string(e) + ": ";
      out.error += placed.error;
      return out;
    }
    swarm::sim::WorldSetup setup = context.scenario->world;
    setup.seed = derive_seed(unit.seed, e, 2);
    auto built = World::build(setup, context.scene, context.moving, placed.robots);
    if (!built.world) {
      out.error = "seed " + std::to_string(unit.seed) + " episode " + std::to_string(e) + ": ";
      out.error += built.error;
      return out;
    }
    if (board)
      board->clear_estimates();
    const bool trace = traced(context.trace, e, context.episodes);
    EpisodeRunner* runner = nullptr;
    if (trace) {
      if (!traced_runner)
        traced_runner.emplace(traced_settings);
      runner = &*traced_runner;
    } else {
      if (!untraced_runner)
        untraced_runner.emplace(untraced_settings);
      runner = &*untraced_runner;
    }
    const EpisodeOutcome outcome = context.remote != nullptr
                                       ? runner->run(*built.world, *context.remote)
                                       : runner->run(*built.world, controllers);
    if (outcome.failed) {
      out.error = "seed " + std::to_string(unit.seed) + " episode " + std::to_string(e) + ": ";
      out.error += context.remote->error();
      return out;
    }
    for (std::size_t r = 0; r < outcome.robots.size(); ++r) {
      const RobotEpisodeResult& result = outcome.robots[r];
      const double shortest_path = shortest.length(placed.robots[r]);
      out.rows.push_back({unit.seed, e, r, result, shortest_path});
      std::string& csv = out.episodes_csv;
      append_number(csv, e);
      csv += ',';
      append_number(csv, r);
      csv += ',';
      append_number(csv, result.steps);
      csv += result.reached_goal ? ",1," : ",0,";
      append_number(csv, result.collisions);
      csv += ',';
      append_number(csv, result.path_length, 4);
      csv += ',';
      append_number(csv, unit.seed);
      csv += ',';
      if (std::isfinite(shortest_path))
        append_number(csv, shortest_path, 4);
      csv += '\n';
    }
    for (const swarm::sim::TracePoint& p : outcome.trace) {
      std::string& csv = out.trajectories_csv;
      append_number(csv, e);
      csv += ',';
      append_number(csv, static_cast<double>(p.step) * dt, 3);
      csv += ',';
      append_number(csv, p.robot);
      csv += ',';
      append_number(csv, p.x, 4);
      csv += ',';
      append_number(csv, p.y, 4);
      csv += ',';
      append_number(csv, p.theta, 4);
      csv += ',';
      append_number(csv, unit.seed);
      csv += '\n';
    }
    episodes_done.fetch_add(1, std::memory_order_relaxed);
  }
  for (const auto& controller : owned) {
    const swarm::sim::NavigatorCounts c = swarm::sim::navigator_counts_of(*controller);
    out.counts.decisions += c.decisions;
    out.counts.committed_motions += c.committed_motions;
    out.counts.stall_recoveries += c.stall_recoveries;
    out.counts.gated_decisions += c.gated_decisions;
  }
  if (!context.populations_dir.empty()) {
    // Each robot's population (XCS kinds) and map (learning kinds, what a
    // new episode would keep) as seedS_robotR.swxcs and .swmap.
    for (std::size_t i = 0; i < owned.size(); ++i) {
      const std::string stem = context.populations_dir + "/seed" + std::to_string(unit.seed) +
                               "_robot" + std::to_string(i);
      const auto write = [&out](const std::vector<std::uint8_t>& bytes, const std::string& path) {
        if (bytes.empty())
          return true;
        std::ofstream file(path, std::ios::binary);
        file.write(reinterpret_cast<const char*>(bytes.data()),
                   static_cast<std::streamsize>(bytes.size()));
        if (!file)
          out.error = "cannot write " + path;
        return static_cast<bool>(file);
      };
      if (!write(swarm::sim::population_of(*owned[i]), stem + ".swxcs") ||
          !write(swarm::sim::map_of(*owned[i]), stem + ".swmap"))
        return out;
    }
  }
  return out;
}

nlohmann::ordered_json point_json(swarm::sim::Vec2 p) {
  return nlohmann::ordered_json::array({p.x, p.y});
}

// The geometry for the plots (DIR/scenario.json), with the robots of the
// first episode of the first seed.
nlohmann::ordered_json scenario_json(const Scenario& s, const std::vector<RobotSetup>& robots) {
  nlohmann::ordered_json j;
  j["name"] = s.name;
  j["description"] = s.description;
  j["arena"] = {{"width", s.world.width}, {"height", s.world.height}};
  j["time_step"] = s.world.time_step;
  j["step_limit"] = s.step_limit;
  j["obstacles"] = nlohmann::ordered_json::array();
  for (const auto& shape : s.obstacles) {
    nlohmann::ordered_json o;
    if (const auto* c = std::get_if<swarm::sim::Circle>(&shape)) {
      o = {{"type", "circle"}, {"center", point_json(c->center)}, {"radius", c->radius}};
    } else if (const auto* w = std::get_if<swarm::sim::Segment>(&shape)) {
      o = {{"type", "segment"}, {"points", {point_json(w->a), point_json(w->b)}}};
    } else {
      const auto& polygon = std::get<swarm::sim::Polygon>(shape);
      o = {{"type", "polygon"}, {"points", nlohmann::ordered_json::array()}};
      for (const auto& v : polygon.points())
        o["points"].push_back(point_json(v));
    }
    j["obstacles"].push_back(o);
  }
  j["moving_obstacles"] = nlohmann::ordered_json::array();
  for (const auto& m : s.moving_obstacles) {
    const auto& path = m.obstacle.path;
    nlohmann::ordered_json o{
        {"name", m.name},
        {"radius", m.obstacle.radius},
        {"speed", path.speed()},
        {"mode", path.mode() == swarm::sim::PathMode::kLoop ? "loop" : "back_and_forth"},
        {"path", nlohmann::ordered_json::array()}};
    for (std::size_t k = 0; k < path.waypoint_count(); ++k)
      o["path"].push_back({path.waypoint(k).x, path.waypoint(k).y});
    j["moving_obstacles"].push_back(o);
  }
  j["robots"] = nlohmann::ordered_json::array();
  for (std::size_t i = 0; i < robots.size(); ++i) {
    const RobotSetup& r = robots[i];
    const std::string name = i < s.robots.size() ? s.robots[i].name : "R" + std::to_string(i + 1);
    j["robots"].push_back({{"name", name},
                           {"start", {r.start.x, r.start.y, r.start.theta}},
                           {"radius", r.radius},
                           {"goal", point_json(r.goal)},
                           {"goal_radius", r.goal_radius}});
  }
  return j;
}

nlohmann::ordered_json summarise(const RunOptions& o, const Scenario& s, std::size_t robots,
                                 std::uint32_t step_limit, const std::vector<EpisodeRow>& rows,
                                 double wall_s) {
  std::size_t reached = 0;
  std::size_t clean = 0;  // reached without any contact
  std::size_t clean_last = 0;
  std::size_t reached_last = 0;
  std::size_t count_last = 0;
  std::uint64_t steps = 0;
  std::uint64_t collisions = 0;
  std::array<std::uint64_t, swarm::sim::kContactKinds> collisions_by_kind{};
  double path = 0.0;
  double ratio_sum = 0.0;  // path / shortest over the robot-episodes that reached the goal
  std::size_t ratio_count = 0;
  double ratio_sum_last = 0.0;
  std::size_t ratio_count_last = 0;
  const std::size_t last_from = o.episodes > 50 ? o.episodes - 50 : 0;
  for (const EpisodeRow& row : rows) {
    reached += row.result.reached_goal ? 1 : 0;
    const bool clean_run = row.result.reached_goal && row.result.collisions == 0;
    clean += clean_run ? 1 : 0;
    steps += row.result.steps;
    collisions += row.result.collisions;
    for (std::size_t k = 0; k < swarm::sim::kContactKinds; ++k)
      collisions_by_kind[k] += row.result.collisions_by_kind[k];
    path += row.result.path_length;
    const bool has_ratio =
        row.result.reached_goal && std::isfinite(row.shortest_path) && row.shortest_path > 0.0;
    const double ratio = has_ratio ? row.result.path_length / row.shortest_path : 0.0;
    ratio_sum += ratio;
    ratio_count += has_ratio ? 1 : 0;
    if (row.episode >= last_from) {
      ratio_sum_last += ratio;
      ratio_count_last += has_ratio ? 1 : 0;
      ++count_last;
      reached_last += row.result.reached_goal ? 1 : 0;
      clean_last += clean_run ? 1 : 0;
    }
  }
  const double n = rows.empty() ? 1.0 : static_cast<double>(rows.size());
  nlohmann::ordered_json seeds = nlohmann::ordered_json::array();
  for (std::size_t k = 0; k < o.seeds; ++k)
    seeds.push_back(o.seed + k);
  return {
      {"scenario", s.name},
      {"scenario_file", o.scenario_file},
      {"controller", o.controller},
      {"episodes", o.episodes},
      {"robots", robots},
      {"seeds", seeds},
      {"step_limit", step_limit},
      {"share", o.share},
      {"guidance", o.guidance},
      {"commit_motion", o.commit_motion},
      {"stall_recovery", o.stall_recovery},
      {"movers", o.movers},
      {"crossing_gate", o.crossing_gate},
      {"transport", o.transport},
      {"evaluation", o.evaluation},
      {"loaded_population", o.load},
      {"loaded_map", o.load_map},
      {"robot_episodes", rows.size()},
      {"success_rate", static_cast<double>(reached) / n},
      {"success_rate_last50",
       count_last == 0 ? 0.0 : static_cast<double>(reached_last) / static_cast<double>(count_last)},
      {"success_without_contact_rate", static_cast<double>(clean) / n},
      {"success_without_contact_rate_last50",
       count_last == 0 ? 0.0 : static_cast<double>(clean_last) / static_cast<double>(count_last)},
      {"mean_steps", static_cast<double>(steps) / n},
      {"collisions", collisions},
      {"collisions_per_robot_episode", static_cast<double>(collisions) / n},
      {"collisions_by_kind",
       {{"static", collisions_by_kind[0]},
        {"moving_obstacle", collisions_by_kind[1]},
        {"robot", collisions_by_kind[2]},
        {"robot_at_goal", collisions_by_kind[3]}}},
      {"mean_path_length", path / n},
      {"mean_path_ratio",
       ratio_count == 0 ? nlohmann::ordered_json()
                        : nlohmann::ordered_json(ratio_sum / static_cast<double>(ratio_count))},
      {"mean_path_ratio_last50",
       ratio_count_last == 0
           ? nlohmann::ordered_json()
           : nlohmann::ordered_json(ratio_sum_last / static_cast<double>(ratio_count_last))},
      {"jobs", o.jobs},
      {"wall_time_s", wall_s}};
}

bool write_file(const std::filesystem::path& path, const std::string& text, std::string& error) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  out.close();
  if (!out) {
    error = "cannot write " + path.string();
    return false;
  }
  return true;
}

// Runs the plot script on the run folder; its output goes to stderr so that
// the summary stays the last line of stdout.
int run_plot_script(std::vector<std::string> arguments) {
  const char* python = std::getenv("SWARM_PYTHON");
  const char* script = std::getenv("SWARM_PLOT_SCRIPT");
  std::string python_path = python != nullptr ? python : "/usr/bin/python3";
  std::string script_path = script != nullptr ? script : SWARM_PLOT_SCRIPT;
  std::vector<char*> argv{python_path.data(), script_path.data()};
  for (std::string& a : arguments)
    argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, STDERR_FILENO, STDOUT_FILENO);
  pid_t pid = 0;
  const int spawned =
      posix_spawn(&pid, python_path.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) {
    std::fprintf(stderr, "swarm_sim: cannot start %s: %s\n", python_path.c_str(),
                 std::strerror(spawned));
    return -1;
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR)
      return -1;
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// The items of a comma-separated list (an empty item stays empty: the
// caller names it).
std::vector<std::string> split_list(const std::string& list) {
  std::vector<std::string> items;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = list.find(',', start);
    items.push_back(
        list.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos)
      return items;
    start = comma + 1;
  }
}

// A whole file's bytes (C stdio), nullopt when it cannot be read.
std::optional<std::vector<std::uint8_t>> read_file_bytes(const std::string& path) {
  std::FILE* file = std::fopen(path.c_str(), "rb");
  if (file == nullptr)
    return std::nullopt;
  std::vector<std::uint8_t> bytes;
  std::uint8_t chunk[65536];
  std::size_t got = 0;
  while ((got = std::fread(chunk, 1, sizeof chunk, file)) > 0)
    bytes.insert(bytes.end(), chunk, chunk + got);
  const bool failed = std::ferror(file) != 0;
  std::fclose(file);
  if (failed)
    return std::nullopt;
  return bytes;
}

// Creates a folder (and its parents); false, with a message, when it cannot.
bool make_folder(const std::filesystem::path& folder) {
  std::error_code error;
  std::filesystem::create_directories(folder, error);
  if (error) {
    std::fprintf(stderr, "swarm_sim: cannot create %s: %s\n", folder.string().c_str(),
                 error.message().c_str());
    return false;
  }
  return true;
}

}  // namespace

std::optional<Scenario> load_or_report(const std::string& file) {
  auto loaded = swarm::sim::load_scenario_file(file);
  if (!loaded.scenario) {
    std::fprintf(stderr, "%s\n", loaded.error.c_str());
    return std::nullopt;
  }
  return std::move(loaded.scenario);
}

namespace {

// What a run leaves for the caller besides its files.
struct RunReport {
  std::vector<EpisodeRow> rows;
  nlohmann::ordered_json summary;
};

// A run without the plot and the summary line: writes DIR's files and fills
// `report`; returns the exit code.
int execute_run(const RunOptions& o, RunReport& report, const RemoteRunHooks* remote = nullptr) {
  const auto scenario = load_or_report(o.scenario_file);
  if (!scenario)
    return kExitBadInput;
  const auto* kind = swarm::sim::find_controller_kind(o.controller);
  if (kind == nullptr) {
    std::string known;
    for (const auto& k : swarm::sim::controller_kinds()) {
      known += ' ';
      known += k.name;
    }
    std::fprintf(stderr, "swarm_sim: unknown controller '%s' (known:%s)\n", o.controller.c_str(),
                 known.c_str());
    return kExitBadInput;
  }
  TraceChoice trace = TraceChoice::kAll;
  if (o.trace == "first-last")
    trace = TraceChoice::kFirstAndLast;
  else if (o.trace == "last")
    trace = TraceChoice::kLast;
  else if (o.trace == "none")
    trace = TraceChoice::kNone;

  RunContext context;
  context.scenario = &*scenario;
  context.scene = swarm::sim::static_scene_of(*scenario);
  for (const auto& m : scenario->moving_obstacles)
    context.moving.push_back(m.obstacle);
  context.controller = o.controller;
  context.share_rules = o.share == "on";
  context.map_guidance = o.guidance == "map";
  context.commit_motion = o.commit_motion == "on";
  context.stall_recovery = o.stall_recovery == "on";
  context.predict_movers = o.movers == "on";
  context.crossing_gate = o.crossing_gate == "on";
  context.evaluation = o.evaluation;
  context.dds = o.transport == "dds";
  context.dds_domain = o.dds_domain;
  context.dds_profiles = o.dds_profiles;
#ifndef SWARM_SIM_WITH_DDS
  if (context.dds) {
    std::fprintf(stderr,
                 "swarm_sim: --transport dds: this build has no DDS (SWARM_WITH_DDS=OFF)\n");
    return kExitBadInput;
  }
#endif
  if (!o.load.empty()) {
    std::optional<std::vector<std::uint8_t>> bytes = read_file_bytes(o.load);
    if (!bytes) {
      std::fprintf(stderr, "swarm_sim: --load %s: cannot read the file\n", o.load.c_str());
      return kExitBadInput;
    }
    context.initial_population = std::move(*bytes);
    const std::string problem =
        swarm::sim::check_population_for(o.controller, context.initial_population);
    if (!problem.empty()) {
      std::fprintf(stderr, "swarm_sim: --load %s: %s\n", o.load.c_str(), problem.c_str());
      return kExitBadInput;
    }
  }
  if (context.crossing_gate &&
      (!kind->learns || !context.predict_movers || !context.map_guidance)) {
    std::fprintf(stderr, "swarm_sim: --crossing-gate on: %s\n",
                 kind->learns ? "needs --movers on and --guidance map (it acts on the tracked "
                                "movers' lanes across the map's way)"
                              : ("controller '" + o.controller + "' does not learn").c_str());
    return kExitBadInput;
  }
  if (!o.load_map.empty()) {
    if (!kind->learns || !context.map_guidance) {
      std::fprintf(stderr, "swarm_sim: --load-map: %s\n",
                   kind->learns ? "--guidance goal steers without a map"
                                : ("controller '" + o.controller + "' keeps no map").c_str());
      return kExitBadInput;
    }
    // One file for every robot, or one per robot (comma-separated).
    for (const std::string& path : split_list(o.load_map)) {
      if (path.empty()) {
        std::fprintf(stderr, "swarm_sim: --load-map '%s': empty name in the list\n",
                     o.load_map.c_str());
        return kExitBadInput;
      }
      std::optional<std::vector<std::uint8_t>> bytes = read_file_bytes(path);
      if (!bytes) {
        std::fprintf(stderr, "swarm_sim: --load-map %s: cannot read the file\n", path.c_str());
        return kExitBadInput;
      }
      auto kept = std::make_unique<swarm::core::KeptMap<>>();
      const std::string problem = swarm::sim::read_saved_map(*bytes, *kept);
      if (!problem.empty()) {
        std::fprintf(stderr, "swarm_sim: --load-map %s: %s\n", path.c_str(), problem.c_str());
        return kExitBadInput;
      }
      context.initial_maps.push_back(std::move(kept));
      context.initial_map_files.push_back(path);
    }
  }
  if (o.evaluation && !kind->learns) {
    std::fprintf(stderr, "swarm_sim: --eval needs a learning controller, not '%s'\n",
                 o.controller.c_str());
    return kExitBadInput;
  }
  context.robots = o.robots.value_or(scenario->robots.size());
  if (context.initial_maps.size() > 1 && context.initial_maps.size() != context.robots) {
    std::fprintf(stderr,
                 "swarm_sim: --load-map: %zu maps for %zu robots (give one, or one a robot)\n",
                 context.initial_maps.size(), context.robots);
    return kExitBadInput;
  }
  context.episodes = o.episodes;
  context.trace = trace;
  const std::uint32_t step_limit = o.step_limit.value_or(scenario->step_limit);
  context.runner_settings.step_limit = step_limit;
  context.runner_settings.max_robots = context.robots;
  context.runner_settings.trace_every = o.trace_every;
  context.runner_settings.communication_range = o.comm_range;

  // Check the first episode's placement up front: a bad --robots is bad input.
  swarm::core::Random first_placement(derive_seed(o.seed, 0, 1));
  auto first = swarm::sim::place_episode_robots(*scenario, context.robots, first_placement);
  if (!first.error.empty()) {
    std::fprintf(stderr, "swarm_sim: %s\n", first.error.c_str());
    return kExitBadInput;
  }
  // A loaded map a robot's first episode would drop (another robot radius,
  // its start or goal off the map) is bad input, not a silent empty map.
  // Every seed's first episode is placed as run_unit places it.
  for (std::size_t k = 0; !context.initial_maps.empty() && k < o.seeds; ++k) {
    const std::uint64_t seed = o.seed + k;
    swarm::core::Random placement(derive_seed(seed, 0, 1));
    const auto placed = swarm::sim::place_episode_robots(*scenario, context.robots, placement);
    for (std::size_t i = 0; i < placed.robots.size(); ++i) {
      const std::size_t m = context.initial_maps.size() == 1 ? 0 : i;
      const RobotSetup& r = placed.robots[i];
      const std::string misfit = swarm::sim::saved_map_misfit(*context.initial_maps[m], r.radius,
                                                              {r.start.x, r.start.y}, r.goal);
      if (!misfit.empty()) {
        std::fprintf(stderr, "swarm_sim: --load-map %s: robot %zu (seed %llu): %s\n",
                     context.initial_map_files[m].c_str(), i, static_cast<unsigned long long>(seed),
                     misfit.c_str());
        return kExitBadInput;
      }
    }
  }

  const std::filesystem::path out_dir(o.out);
  if (!make_folder(out_dir))
    return kExitFailure;
  if (o.save_populations) {
    context.populations_dir = (out_dir / "populations").string();
    if (!make_folder(context.populations_dir))
      return kExitFailure;
  }
  std::ofstream episodes_csv(out_dir / "episodes.csv", std::ios::binary);
  std::ofstream trajectories_csv(out_dir / "trajectories.csv", std::ios::binary);
  if (!episodes_csv || !trajectories_csv) {
    std::fprintf(stderr, "swarm_sim: cannot write into %s\n", o.out.c_str());
    return kExitFailure;
  }
  episodes_csv << "episode,robot,steps,reached,collisions,path_length,seed,shortest_path\n";
  trajectories_csv << "episode,t,robot,x,y,theta,seed\n";

  if (remote != nullptr) {
    const int prepared = remote->prepare(context, first.robots);
    if (prepared != 0)
      return prepared;
  }

  std::vector<WorkUnit> units;
  for (std::size_t k = 0; k < o.seeds; ++k) {
    if (kind->learns) {
      units.push_back({o.seed + k, 0, o.episodes});
    } else {
      for (std::size_t e = 0; e < o.episodes; ++e)
        units.push_back({o.seed + k, e, 1});
    }
  }

  const auto start = std::chrono::steady_clock::now();
  std::vector<std::optional<UnitOutput>> outputs(units.size());
  std::mutex mutex;
  std::condition_variable ready;
  std::atomic<std::size_t> next_unit{0};
  std::atomic<std::size_t> episodes_done{0};
  auto work = [&] {
    for (std::size_t u = next_unit.fetch_add(1); u < units.size(); u = next_unit.fetch_add(1)) {
      UnitOutput output = run_unit(context, units[u], episodes_done);
      {
        const std::lock_guard lock(mutex);
        outputs[u] = std::move(output);
      }
      ready.notify_one();
    }
  };
  const std::size_t threads = std::min(o.jobs, units.size());
  std::vector<std::thread> workers;
  for (std::size_t t = 0; t < threads; ++t)
    workers.emplace_back(work);

  swarm::tools::TerminalProgressBar progress(o.progress, o.episodes * o.seeds);
  std::vector<EpisodeRow> rows;
  swarm::sim::NavigatorCounts counts;
  std::string error;
  for (std::size_t u = 0; u < units.size(); ++u) {
    UnitOutput output;
    {
      std::unique_lock lock(mutex);
      while (!outputs[u]) {
        ready.wait_for(lock, std::chrono::milliseconds(200));
        progress.update(episodes_done.load(std::memory_order_relaxed));
      }
      output = std::move(*outputs[u]);
      outputs[u].reset();
    }
    if (!output.error.empty() && error.empty())
      error = output.error;
    episodes_csv << output.episodes_csv;
    trajectories_csv << output.trajectories_csv;
    rows.insert(rows.end(), output.rows.begin(), output.rows.end());
    counts.decisions += output.counts.decisions;
    counts.committed_motions += output.counts.committed_motions;
    counts.stall_recoveries += output.counts.stall_recoveries;
    counts.gated_decisions += output.counts.gated_decisions;
    progress.update(episodes_done.load(std::memory_order_relaxed));
  }
  for (auto& worker : workers)
    worker.join();
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  episodes_csv.close();
  trajectories_csv.close();
  nlohmann::ordered_json remote_report;
  if (remote != nullptr) {
    const std::string finished = remote->finish(remote_report);
    if (!finished.empty() && error.empty())
      error = finished;
  }
  if (!error.empty()) {
    std::fprintf(stderr, "swarm_sim: %s\n", error.c_str());
    return kExitFailure;
  }
  if (!episodes_csv || !trajectories_csv) {
    std::fprintf(stderr, "swarm_sim: writing into %s failed\n", o.out.c_str());
    return kExitFailure;
  }

  // A HIL run with --duration may end before its last episode.
  RunOptions ran = o;
  if (remote != nullptr && context.robots > 0)
    ran.episodes = rows.size() / context.robots;
  nlohmann::ordered_json summary =
      summarise(ran, *scenario, context.robots, step_limit, rows, wall_s);
  if (remote == nullptr) {
    // The learning robots' decisions, and those evaluation's reflexes took
    // over from the learner (0 while learning). HIL: the firmwares' stats.
    summary["decisions"] = counts.decisions;
    summary["committed_motions"] = counts.committed_motions;
    summary["stall_recoveries"] = counts.stall_recoveries;
    summary["gated_decisions"] = counts.gated_decisions;
  }
  if (remote != nullptr)
    summary["hil"] = std::move(remote_report);
  std::string write_error;
  if (!write_file(out_dir / "scenario.json", scenario_json(*scenario, first.robots).dump(2) + "\n",
                  write_error) ||
      !write_file(out_dir / "summary.json", summary.dump(2) + "\n", write_error)) {
    std::fprintf(stderr, "swarm_sim: %s\n", write_error.c_str());
    return kExitFailure;
  }
  report.rows = std::move(rows);
  report.summary = summary;
  return 0;
}

}  // namespace

int run_command(const RunOptions& o, const RemoteRunHooks* remote) {
  RunReport report;
  const int code = execute_run(o, report, remote);
  if (code != 0)
    return code;
  int exit_code = 0;
  if (o.plot) {
    const int plot_status = run_plot_script({o.out});
    if (plot_status != 0) {
      std::fprintf(stderr, "swarm_sim: the plot script failed (status %d)\n", plot_status);
      exit_code = kExitFailure;
    }
  }
  std::printf("%s\n", report.summary.dump().c_str());
  return exit_code;
}

namespace {

// ---- experiment: every controller on every seed, one comparison table ----

struct ExperimentOptions {
  std::string scenario_file;
  std::string controllers = "xcsgd,xcs,lcs,qlearn";
  std::size_t seeds = 10;
  std::uint64_t seed = 1;
  std::size_t episodes = 300;
  std::string out;
  std::size_t jobs = 1;
  std::string share = "on";
  std::string guidance = "map";
  std::string commit_motion = "on";
  std::string stall_recovery = "on";
  std::string movers = "off";
  std::string crossing_gate = "off";
  std::string transport = "inprocess";
  std::uint32_t dds_domain = 0;
  std::string dds_profiles = kDefaultDdsProfiles;
  std::optional<std::size_t> robots;
  std::optional<std::uint32_t> step_limit;
  std::string trace = "first-last";
  std::uint32_t trace_every = 2;
  bool plot = true;
  bool progress = true;
};

// The window of the "last episodes" figures and of the convergence test.
constexpr std::size_t kConvergenceWindow = 50;
// Window of the moving average whose spread says whether steps settled.
constexpr std::size_t kStepsAverageWindow = 10;
constexpr std::array<double, 3> kSuccessTargets{0.5, 0.8, 0.95};

struct SeedMetrics {
  // Episodes (counted from 1) after which the success rate over the last
  // kConvergenceWindow episodes first reached each target; nullopt: never.
  std::array<std::optional<std::size_t>, kSuccessTargets.size()> episodes_to{};
  double success_last = 0.0;  // success without contact, last window
  double steps_last = 0.0;    // mean steps per robot-episode, last window
  double steps_spread = 0.0;  // (max - min) / mean of the steps' moving average, last window
};

double median_of(std::vector<double> v) {
  if (v.empty())
    return std::nan("");
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::vector<SeedMetrics> seed_metrics(const std::vector<EpisodeRow>& rows, std::size_t episodes) {
  std::vector<std::uint64_t> seeds;
  for (const EpisodeRow& r : rows) {
    if (std::find(seeds.begin(), seeds.end(), r.seed) == seeds.end())
      seeds.push_back(r.seed);
  }
  std::vector<SeedMetrics> out;
  const std::size_t window = std::min(kConvergenceWindow, episodes);
  for (const std::uint64_t seed : seeds) {
    std::vector<double> clean(episodes, 0.0);
    std::vector<double> steps(episodes, 0.0);
    std::vector<double> robots(episodes, 0.0);
    for (const EpisodeRow& r : rows) {
      if (r.seed != seed || r.episode >= episodes)
        continue;
      clean[r.episode] += r.result.reached_goal && r.result.collisions == 0 ? 1.0 : 0.0;
      steps[r.episode] += static_cast<double>(r.result.steps);
      robots[r.episode] += 1.0;
    }
    for (std::size_t e = 0; e < episodes; ++e) {
      if (robots[e] > 0.0) {
        clean[e] /= robots[e];
        steps[e] /= robots[e];
      }
    }
    SeedMetrics m;
    double sum = 0.0;
    for (std::size_t e = 0; e < episodes; ++e) {
      sum += clean[e];
      if (e >= window)
        sum -= clean[e - window];
      if (e + 1 < window)
        continue;
      const double rate = sum / static_cast<double>(window);
      for (std::size_t t = 0; t < kSuccessTargets.size(); ++t) {
        if (!m.episodes_to[t] && rate >= kSuccessTargets[t] - 1e-12)
          m.episodes_to[t] = e + 1;
      }
    }
    double steps_sum = 0.0;
    for (std::size_t e = episodes - window; e < episodes; ++e) {
      m.success_last += clean[e] / static_cast<double>(window);
      steps_sum += steps[e];
    }
    m.steps_last = steps_sum / static_cast<double>(window);
    // Moving average of the steps over kStepsAverageWindow episodes, at
    // each of the last `window` episodes.
    double lo = 1e300;
    double hi = -1e300;
    double total = 0.0;
    std::size_t count = 0;
    for (std::size_t e = episodes - window; e < episodes; ++e) {
      if (e + 1 < kStepsAverageWindow)
        continue;
      double avg = 0.0;
      for (std::size_t k = e + 1 - kStepsAverageWindow; k <= e; ++k)
        avg += steps[k] / static_cast<double>(kStepsAverageWindow);
      lo = std::min(lo, avg);
      hi = std::max(hi, avg);
      total += avg;
      ++count;
    }
    m.steps_spread =
        count > 0 && total > 0.0 ? (hi - lo) / (total / static_cast<double>(count)) : 0.0;
    out.push_back(m);
  }
  return out;
}

std::string percent_label(double target) {
  return std::to_string(static_cast<int>(std::lround(target * 100.0)));
}

nlohmann::ordered_json json_number_or_null(double v) {
  return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json();
}

// One controller's line of the comparison.
nlohmann::ordered_json comparison_entry(const std::string& controller, const std::string& share,
                                        const RunReport& report, std::size_t episodes,
                                        const std::string& run_dir) {
  const std::vector<SeedMetrics> per_seed = seed_metrics(report.rows, episodes);
  nlohmann::ordered_json j;
  j["controller"] = controller;
  j["share"] = share;
  j["seeds"] = per_seed.size();
  j["episodes"] = episodes;
  j["robots"] = report.summary["robots"];
  for (std::size_t t = 0; t < kSuccessTargets.size(); ++t) {
    std::vector<double> values;
    std::size_t reached = 0;
    for (const SeedMetrics& m : per_seed) {
      values.push_back(m.episodes_to[t] ? static_cast<double>(*m.episodes_to[t])
                                        : std::numeric_limits<double>::infinity());
      reached += m.episodes_to[t] ? 1U : 0U;
    }
    const std::string p = percent_label(kSuccessTargets[t]);
    j["episodes_to_" + p + "pct_median"] = json_number_or_null(median_of(values));
    j["seeds_reaching_" + p + "pct"] = reached;
  }
  std::vector<double> success;
  std::vector<double> steps;
  std::vector<double> spread;
  for (const SeedMetrics& m : per_seed) {
    success.push_back(m.success_last);
    steps.push_back(m.steps_last);
    spread.push_back(m.steps_spread);
  }
  j["success_last50_median"] = json_number_or_null(median_of(success));
  j["success_last50_min"] =
      success.empty() ? nlohmann::ordered_json()
                      : nlohmann::ordered_json(*std::min_element(success.begin(), success.end()));
  j["success_last50_max"] =
      success.empty() ? nlohmann::ordered_json()
                      : nlohmann::ordered_json(*std::max_element(success.begin(), success.end()));
  j["mean_steps_last50_median"] = json_number_or_null(median_of(steps));
  j["steps_spread_last50_median"] = json_number_or_null(median_of(spread));
  j["path_ratio_last50"] = report.summary["mean_path_ratio_last50"];
  j["collisions_per_robot_episode"] = report.summary["collisions_per_robot_episode"];
  j["wall_time_s"] = report.summary["wall_time_s"];
  j["run_dir"] = run_dir;
  return j;
}

std::string fixed(const nlohmann::ordered_json& v, int precision, double scale = 1.0) {
  if (!v.is_number())
    return "-";
  std::string out;
  append_number(out, v.get<double>() * scale, precision);
  return out;
}

std::string comparison_markdown(const nlohmann::ordered_json& table) {
  std::string md = "# " + table["scenario"].get<std::string>() + ": " +
                   std::to_string(table["seeds"].get<std::size_t>()) + " seeds x " +
                   std::to_string(table["episodes"].get<std::size_t>()) + " episodes, " +
                   std::to_string(table["robots"].get<std::size_t>()) + " robots\n\n";
  md +=
      "Success: the robot reached its goal without any contact. Episodes to X%: the "
      "first episode after which the success rate over the last 50 episodes is >= X% "
      "(median over seeds; '-' when fewer than half the seeds got there; in brackets "
      "how many seeds did). Steps spread: (max - min) / mean of the 10-episode moving "
      "average of the steps over the last 50 episodes. Path ratio: path length over "
      "the planner's shortest collision-free path, robot-episodes at the goal in the "
      "last 50 episodes.\n\n";
  md +=
      "| controller | share | episodes to 50% | episodes to 80% | episodes to 95% | success "
      "last 50 (median, min-max) | mean steps last 50 | steps spread | path ratio | "
      "contacts per robot-episode |\n";
  md += "|---|---|---|---|---|---|---|---|---|---|\n";
  const std::size_t seeds = table["seeds"].get<std::size_t>();
  for (const auto& c : table["controllers"]) {
    md += "| " + c["controller"].get<std::string>() + " | " + c["share"].get<std::string>() + " | ";
    for (const double target : kSuccessTargets) {
      const std::string p = percent_label(target);
      md += fixed(c["episodes_to_" + p + "pct_median"], 0) + " (" +
            std::to_string(c["seeds_reaching_" + p + "pct"].get<std::size_t>()) + "/" +
            std::to_string(seeds) + ") | ";
    }
    md += fixed(c["success_last50_median"], 1, 100.0) + "% (" +
          fixed(c["success_last50_min"], 1, 100.0) + "-" +
          fixed(c["success_last50_max"], 1, 100.0) + ") | ";
    md += fixed(c["mean_steps_last50_median"], 0) + " | " +
          fixed(c["steps_spread_last50_median"], 1, 100.0) + "% | " +
          fixed(c["path_ratio_last50"], 2) + " | " + fixed(c["collisions_per_robot_episode"], 3) +
          " |\n";
  }
  md += "\nCommand: `" + table["command"].get<std::string>() + "`\n";
  return md;
}

int experiment_command(const ExperimentOptions& o, const std::string& command_line) {
  std::vector<std::string> names;
  for (const std::string& name : split_list(o.controllers)) {
    if (name.empty()) {
      std::fprintf(stderr, "swarm_sim: --controllers '%s': empty name in the list\n",
                   o.controllers.c_str());
      return kExitBadInput;
    }
    const auto* kind = swarm::sim::find_controller_kind(name);
    if (kind == nullptr) {
      std::fprintf(stderr, "swarm_sim: --controllers: unknown controller '%s'\n", name.c_str());
      return kExitBadInput;
    }
    const std::string canonical(kind->name);
    if (std::find(names.begin(), names.end(), canonical) != names.end()) {
      std::fprintf(stderr, "swarm_sim: --controllers: '%s' is listed twice\n", name.c_str());
      return kExitBadInput;
    }
    names.push_back(canonical);
  }
  const auto scenario = load_or_report(o.scenario_file);
  if (!scenario)
    return kExitBadInput;
  const std::filesystem::path out_dir(o.out);
  if (!make_folder(out_dir))
    return kExitFailure;

  nlohmann::ordered_json table;
  table["scenario"] = scenario->name;
  table["scenario_file"] = o.scenario_file;
  table["seeds"] = o.seeds;
  table["first_seed"] = o.seed;
  table["episodes"] = o.episodes;
  table["robots"] = o.robots.value_or(scenario->robots.size());
  table["command"] = command_line;
  table["guidance"] = o.guidance;
  table["controllers"] = nlohmann::ordered_json::array();
  std::vector<std::string> run_dirs;
  for (const std::string& name : names) {
    const auto* kind = swarm::sim::find_controller_kind(name);
    RunOptions run;
    run.scenario_file = o.scenario_file;
    run.controller = name;
    run.episodes = o.episodes;
    run.seed = o.seed;
    run.seeds = o.seeds;
    run.out = (out_dir / name).string();
    run.robots = o.robots;
    run.step_limit = o.step_limit;
    run.jobs = o.jobs;
    run.trace = o.trace;
    run.trace_every = o.trace_every;
    run.share = kind->shares_rules ? o.share : "off";
    run.guidance = o.guidance;
    run.commit_motion = o.commit_motion;
    run.stall_recovery = o.stall_recovery;
    run.movers = o.movers;
    run.crossing_gate = o.crossing_gate;
    run.transport = o.transport;
    run.dds_domain = o.dds_domain;
    run.dds_profiles = o.dds_profiles;
    run.progress = o.progress;
    std::fprintf(stderr, "swarm_sim experiment: %s\n", name.c_str());
    RunReport report;
    const int code = execute_run(run, report);
    if (code != 0)
      return code;
    const std::string share = kind->shares_rules ? o.share : "n/a";
    table["controllers"].push_back(comparison_entry(name, share, report, o.episodes, run.out));
    run_dirs.push_back(run.out);
  }
  std::string write_error;
  if (!write_file(out_dir / "comparison.json", table.dump(2) + "\n", write_error) ||
      !write_file(out_dir / "comparison.md", comparison_markdown(table), write_error)) {
    std::fprintf(stderr, "swarm_sim: %s\n", write_error.c_str());
    return kExitFailure;
  }
  int exit_code = 0;
  if (o.plot) {
    std::vector<std::string> arguments = run_dirs;
    arguments.emplace_back("--out");
    arguments.push_back(o.out);
    const int plot_status = run_plot_script(arguments);
    if (plot_status != 0) {
      std::fprintf(stderr, "swarm_sim: the plot script failed (status %d)\n", plot_status);
      exit_code = kExitFailure;
    }
  }
  for (const auto& c : table["controllers"])
    std::printf("%s\n", c.dump().c_str());
  return exit_code;
}

int bench_command(const BenchOptions& o) {
  auto scenario = load_or_report(o.scenario_file);
  if (!scenario)
    return kExitBadInput;
  if (o.rays) {
    const swarm::sim::RangeSensorModel& was = scenario->world.sensor;
    swarm::sim::RangeSensorModel sensor =
        swarm::sim::RangeSensorModel::evenly_spaced(*o.rays, was.max_range);
    sensor.noise_std = was.noise_std;
    sensor.dropout = was.dropout;
    scenario->world.sensor = sensor;
  }
  if (swarm::sim::find_controller_kind(o.controller) == nullptr) {
    std::fprintf(stderr, "swarm_sim: unknown controller '%s'\n", o.controller.c_str());
    return kExitBadInput;
  }
  const std::size_t robots = o.robots.value_or(scenario->robots.size());
  const swarm::sim::StaticScene scene = swarm::sim::static_scene_of(*scenario);
  std::vector<swarm::sim::MovingObstacle> moving;
  for (const auto& m : scenario->moving_obstacles)
    moving.push_back(m.obstacle);
  std::vector<std::unique_ptr<RobotController>> owned;
  for (std::size_t i = 0; i < robots; ++i)
    owned.push_back(swarm::sim::make_controller(o.controller, o.seed, i));

  std::uint64_t episode = 0;
  auto build_episode = [&]() -> std::optional<World> {
    swarm::core::Random placement(derive_seed(o.seed, episode, 1));
    auto placed = swarm::sim::place_episode_robots(*scenario, robots, placement);
    if (!placed.error.empty()) {
      std::fprintf(stderr, "swarm_sim: %s\n", placed.error.c_str());
      return std::nullopt;
    }
    swarm::sim::WorldSetup setup = scenario->world;
    setup.seed = derive_seed(o.seed, episode, 2);
    auto built = World::build(setup, scene, moving, placed.robots);
    if (!built.world)
      std::fprintf(stderr, "swarm_sim: %s\n", built.error.c_str());
    ++episode;
    return std::move(built.world);
  };
  auto world = build_episode();
  if (!world)
    return kExitBadInput;

  // The measured loop: observe (sensing), decide (the controller), step
  // (kinematics, moving obstacles, contacts), robots at their goal skipped.
  swarm::sim::Observation observation;
  std::vector<swarm::sim::MotionCommand> commands(robots);
  std::uint64_t robot_steps = 0;
  std::uint64_t steps = 0;
  std::uint32_t episode_steps = 0;
  double measured_s = 0.0;
  using Clock = std::chrono::steady_clock;
  while (measured_s < o.seconds) {
    const auto chunk_start = Clock::now();
    for (int k = 0; k < 256; ++k) {
      for (std::size_t i = 0; i < robots; ++i) {
        if (world->robot(i).reached_goal) {
          commands[i] = {};
          continue;
        }
        swarm::sim::observe(*world, i, observation);
        commands[i] = owned[i]->decide(observation);
        ++robot_steps;
      }
      world->step(commands);
      ++steps;
      ++episode_steps;
      if (world->all_at_goal() || episode_steps >= scenario->step_limit)
        break;
    }
    measured_s += std::chrono::duration<double>(Clock::now() - chunk_start).count();
    if (world->all_at_goal() || episode_steps >= scenario->step_limit) {
      world = build_episode();  // not timed
      if (!world)
        return kExitFailure;
      episode_steps = 0;
    }
  }
  const nlohmann::ordered_json result{
      {"scenario", scenario->name},
      {"controller", o.controller},
      {"robots", robots},
      {"obstacles", scenario->obstacles.size() + scenario->moving_obstacles.size()},
      {"static_obstacles", scenario->obstacles.size()},
      {"moving_obstacles", scenario->moving_obstacles.size()},
      {"rays", scenario->world.sensor.rays},
      {"steps", steps},
      {"robot_steps", robot_steps},
      {"seconds", measured_s},
      {"robot_steps_per_s", static_cast<double>(robot_steps) / measured_s}};
  std::printf("%s\n", result.dump().c_str());
  return 0;
}

// The options `run` and `experiment` share (the same fields in both).
template <class Options>
void add_episode_options(CLI::App* command, Options& o) {
  command->add_option("--scenario", o.scenario_file, "scenario YAML file")->required();
  command->add_option("--episodes", o.episodes, "episodes per seed")
      ->check(CLI::Range(std::size_t{1}, std::size_t{100000000}))
      ->capture_default_str();
  command->add_option("--seed", o.seed, "first seed")->capture_default_str();
  command->add_option("--seeds", o.seeds, "number of seeds (seed, seed+1, ...)")
      ->check(CLI::Range(std::size_t{1}, std::size_t{100000}))
      ->capture_default_str();
  command->add_option("--out", o.out, "output folder")->required();
  command->add_option("--robots", o.robots, "robot count (default: the scenario's)")
      ->check(CLI::Range(std::size_t{1}, swarm::sim::kMaxRobots));
  command->add_option("--step-limit", o.step_limit, "steps per episode (default: scenario's)")
      ->check(CLI::Range(std::uint32_t{1}, std::uint32_t{100000000}));
  command->add_option("--jobs", o.jobs, "parallel threads")
      ->check(CLI::Range(std::size_t{1}, std::size_t{256}))
      ->capture_default_str();
  command->add_option("--trace", o.trace, "episodes written to trajectories.csv")
      ->check(CLI::IsMember({"all", "first-last", "last", "none"}))
      ->capture_default_str();
  command->add_option("--trace-every", o.trace_every, "write every n-th step of a trace")
      ->check(CLI::Range(std::uint32_t{1}, std::uint32_t{1000000}))
      ->capture_default_str();
  command->add_option("--share", o.share, "learning controllers share rules (public rule set)")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  command
      ->add_option("--guidance", o.guidance,
                   "learning controllers steer by: map (the way to the goal through the robot's "
                   "own map of the episode) or goal (the goal's bearing, with a Bug-like escape "
                   "memory)")
      ->check(CLI::IsMember({"map", "goal"}))
      ->capture_default_str();
  command
      ->add_option("--commit-motion", o.commit_motion,
                   "learning controllers in evaluation (--eval): a motion is not reversed at "
                   "the next decision (left-right on the spot, back-forth: breaks limit cycles)")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  command
      ->add_option("--stall-recovery", o.stall_recovery,
                   "learning controllers in evaluation (--eval), steering by the map: a robot "
                   "that came no nearer its goal for 10 s moves towards its guidance point "
                   "(breaks forward / back-off cycles)")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  command
      ->add_option("--movers", o.movers,
                   "learning controllers: track moving obstacles and robots in the scan and mask "
                   "the motions that would meet one within 2 s (NavigatorSettings::movers)")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  command
      ->add_option("--crossing-gate", o.crossing_gate,
                   "learning controllers with --movers on, steering by the map: learn the lanes "
                   "of movers that go to and fro, and time the crossing of such a lane (wait "
                   "before it, drive through when it is clear) instead of the learner "
                   "(NavigatorSettings::crossing_gate)")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  command
      ->add_option("--transport", o.transport,
                   "how robots share rules and estimates: inprocess (deterministic) or dds "
                   "(each robot a Fast DDS node, as on the robots; not bit-reproducible)")
      ->check(CLI::IsMember({"inprocess", "dds"}))
      ->capture_default_str();
  command->add_option("--dds-domain", o.dds_domain, "--transport dds: DDS domain id")
      ->check(CLI::Range(std::uint32_t{0}, std::uint32_t{232}))
      ->capture_default_str();
  command->add_option("--dds-profiles", o.dds_profiles, "--transport dds: Fast DDS XML profiles")
      ->capture_default_str();
  command->add_flag("!--no-progress", o.progress, "no progress bar");
}

}  // namespace
}  // namespace swarm::tools::sim_cli

int main(int argc, char** argv) {
  using namespace swarm::tools::sim_cli;
  CLI::App app{"swarm_sim: headless 2-D multi-robot simulator"};
  app.require_subcommand(1);

  RunOptions run;
  auto* run_cmd = app.add_subcommand("run", "run episodes of a scenario with a controller");
  add_episode_options(run_cmd, run);
  run_cmd->add_option("--controller", run.controller, "controller name (see `controllers`)")
      ->required();
  run_cmd->add_option("--comm-range", run.comm_range, "m within which robots hear each other")
      ->check(CLI::Range(0.0, 1e6))
      ->capture_default_str();
  run_cmd->add_option("--load", run.load, "population file every robot starts from");
  run_cmd->add_option("--load-map", run.load_map,
                      "map file (a .swmap of --save-populations) every robot's map starts from, "
                      "or one a robot: FILE0,FILE1,...");
  run_cmd->add_flag("--eval", run.evaluation, "evaluation: exploit only, no learning");
  run_cmd->add_flag("--save-populations", run.save_populations,
                    "write each robot's population and map to DIR/populations/ at the end");
  run_cmd->add_flag("--plot", run.plot, "draw figures with sim/tools/plot_run.py");

  BenchOptions bench;
  auto* bench_cmd = app.add_subcommand("bench", "time the world step of a scenario");
  bench_cmd->add_option("--scenario", bench.scenario_file, "scenario YAML file")->required();
  bench_cmd->add_option("--robots", bench.robots, "robot count (default: the scenario's)")
      ->check(CLI::Range(std::size_t{1}, swarm::sim::kMaxRobots));
  bench_cmd->add_option("--seconds", bench.seconds, "measured time")
      ->check(CLI::Range(0.01, 3600.0))
      ->capture_default_str();
  bench_cmd->add_option("--controller", bench.controller, "controller")->capture_default_str();
  bench_cmd->add_option("--seed", bench.seed, "seed")->capture_default_str();
  bench_cmd->add_option("--rays", bench.rays, "range rays, evenly spaced (default: the scenario's)")
      ->check(CLI::Range(std::size_t{1}, swarm::sim::kMaxRangeRays));

  ExperimentOptions experiment;
  auto* experiment_cmd = app.add_subcommand(
      "experiment", "run several controllers on the same seeds and compare them");
  add_episode_options(experiment_cmd, experiment);
  experiment_cmd
      ->add_option("--controllers", experiment.controllers, "comma-separated controller names")
      ->capture_default_str();
  experiment_cmd->add_flag("!--no-plot", experiment.plot, "no figures");

  HilOptions hil;
  auto* hil_cmd = add_hil_command(app, hil);

  auto* list_cmd = app.add_subcommand("controllers", "list the controllers");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : kExitBadInput;
  }
  if (*list_cmd) {
    for (const auto& k : swarm::sim::controller_kinds())
      std::printf("%-16s %s%s\n", std::string(k.name).c_str(), std::string(k.description).c_str(),
                  k.learns ? " [learns]" : "");
    return 0;
  }
  // Aliases (potential_field) report under the controller's name (apf).
  for (std::string* name : {&run.controller, &bench.controller}) {
    if (const auto* kind = swarm::sim::find_controller_kind(*name))
      *name = std::string(kind->name);
  }
  if (*bench_cmd)
    return bench_command(bench);
  if (*hil_cmd)
    return hil_command(hil);
  if (*experiment_cmd) {
    std::string command_line = "swarm_sim";
    for (int i = 1; i < argc; ++i) {
      command_line += ' ';
      command_line += argv[i];
    }
    return experiment_command(experiment, command_line);
  }
  return run_command(run);
}
