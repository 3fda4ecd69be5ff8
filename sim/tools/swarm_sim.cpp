// swarm_sim: the headless 2-D multi-robot simulator.
//   swarm_sim run --scenario FILE --controller NAME --episodes E --seed S --out DIR
//                 [--seeds K] [--robots N] [--step-limit L] [--jobs J]
//                 [--trace all|first-last|last|none] [--trace-every N]
//                 [--comm-range M] [--plot] [--no-progress]
//   swarm_sim bench --scenario FILE [--robots N] [--seconds T] [--controller NAME]
//   swarm_sim controllers
// `run` writes DIR/episodes.csv, DIR/trajectories.csv, DIR/scenario.json and
// DIR/summary.json; the last stdout line is the summary as one JSON object.
// `bench` prints one JSON line. Bad flags or scenario files: a message and
// exit code 2; a failure while running or writing: exit code 1.
//
// Seeds: episode e of seed s draws its start jitter and spawned robots from
// a generator seeded from (s, e, 1) and its sensor noise from (s, e, 2), so
// an episode's result does not depend on --jobs or on the other episodes.
// Controllers that learn keep their state over the episodes of one seed;
// then --jobs runs seeds in parallel, otherwise single episodes.
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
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
#include "swarm/sim/scenario.hpp"
#include "swarm/sim/shared_rule_board.hpp"

extern char** environ;

namespace {

using swarm::sim::EpisodeOutcome;
using swarm::sim::EpisodeRunner;
using swarm::sim::EpisodeRunSettings;
using swarm::sim::RobotController;
using swarm::sim::RobotEpisodeResult;
using swarm::sim::RobotSetup;
using swarm::sim::Scenario;
using swarm::sim::World;

constexpr int kExitFailure = 1;
constexpr int kExitBadInput = 2;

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

enum class TraceChoice { kAll, kFirstAndLast, kLast, kNone };

struct RunOptions {
  std::string scenario_file;
  std::string controller;
  std::size_t episodes = 100;
  std::uint64_t seed = 1;
  std::size_t seeds = 1;
  std::string out;
  std::optional<std::size_t> robots;
  std::optional<std::uint32_t> step_limit;
  std::size_t jobs = 1;
  std::string trace = "all";
  std::uint32_t trace_every = 1;
  double comm_range = 0.0;
  std::string share = "on";
  std::string load;  // population file every robot starts from
  bool evaluation = false;
  bool save_populations = false;
  bool plot = false;
  bool progress = true;
};

struct BenchOptions {
  std::string scenario_file;
  std::optional<std::size_t> robots;
  double seconds = 2.0;
  std::string controller = "wander";
  std::uint64_t seed = 1;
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
};

struct UnitOutput {
  std::vector<EpisodeRow> rows;
  std::string episodes_csv;
  std::string trajectories_csv;
  std::string error;
};

// Everything the workers share, read-only.
struct RunContext {
  const Scenario* scenario = nullptr;
  swarm::sim::StaticScene scene;
  std::vector<swarm::sim::MovingObstacle> moving;
  std::string controller;
  bool share_rules = true;
  bool evaluation = false;
  std::vector<std::uint8_t> initial_population;
  std::string populations_dir;  // non-empty: save each robot's population at the end
  std::size_t robots = 0;
  std::size_t episodes = 0;
  EpisodeRunSettings runner_settings;
  TraceChoice trace = TraceChoice::kAll;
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
  auto board = std::make_unique<swarm::sim::SharedRuleBoard>();
  swarm::sim::ControllerContext controller_context;
  controller_context.board = board.get();
  controller_context.share_rules = context.share_rules && !context.evaluation;
  controller_context.evaluation = context.evaluation;
  controller_context.initial_population = context.initial_population;
  std::vector<std::unique_ptr<RobotController>> owned;
  std::vector<RobotController*> controllers;
  for (std::size_t i = 0; i < context.robots; ++i) {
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

  for (std::size_t e = unit.first_episode; e < unit.first_episode + unit.episode_count; ++e) {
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
    const EpisodeOutcome outcome = runner->run(*built.world, controllers);
    for (std::size_t r = 0; r < outcome.robots.size(); ++r) {
      const RobotEpisodeResult& result = outcome.robots[r];
      out.rows.push_back({unit.seed, e, r, result});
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
  if (!context.populations_dir.empty()) {
    for (std::size_t i = 0; i < owned.size(); ++i) {
      const std::vector<std::uint8_t> bytes = swarm::sim::population_of(*owned[i]);
      if (bytes.empty())
        continue;
      const std::string path = context.populations_dir + "/seed" + std::to_string(unit.seed) +
                               "_robot" + std::to_string(i) + ".swxcs";
      std::ofstream file(path, std::ios::binary);
      file.write(reinterpret_cast<const char*>(bytes.data()),
                 static_cast<std::streamsize>(bytes.size()));
      if (!file) {
        out.error = "cannot write " + path;
        return out;
      }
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
  double path = 0.0;
  const std::size_t last_from = o.episodes > 50 ? o.episodes - 50 : 0;
  for (const EpisodeRow& row : rows) {
    reached += row.result.reached_goal ? 1 : 0;
    const bool clean_run = row.result.reached_goal && row.result.collisions == 0;
    clean += clean_run ? 1 : 0;
    steps += row.result.steps;
    collisions += row.result.collisions;
    path += row.result.path_length;
    if (row.episode >= last_from) {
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
      {"evaluation", o.evaluation},
      {"loaded_population", o.load},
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
      {"mean_path_length", path / n},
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
int run_plot_script(const std::string& out_dir) {
  const char* python = std::getenv("SWARM_PYTHON");
  const char* script = std::getenv("SWARM_PLOT_SCRIPT");
  std::string python_path = python != nullptr ? python : "/usr/bin/python3";
  std::string script_path = script != nullptr ? script : SWARM_PLOT_SCRIPT;
  std::string out = out_dir;
  char* argv[] = {python_path.data(), script_path.data(), out.data(), nullptr};
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, STDERR_FILENO, STDOUT_FILENO);
  pid_t pid = 0;
  const int spawned = posix_spawn(&pid, python_path.c_str(), &actions, nullptr, argv, environ);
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

std::optional<Scenario> load_or_report(const std::string& file) {
  auto loaded = swarm::sim::load_scenario_file(file);
  if (!loaded.scenario) {
    std::fprintf(stderr, "%s\n", loaded.error.c_str());
    return std::nullopt;
  }
  return std::move(loaded.scenario);
}

int run_command(const RunOptions& o) {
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
  context.evaluation = o.evaluation;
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
  if (o.evaluation && !kind->learns) {
    std::fprintf(stderr, "swarm_sim: --eval needs a learning controller, not '%s'\n",
                 o.controller.c_str());
    return kExitBadInput;
  }
  context.robots = o.robots.value_or(scenario->robots.size());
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

  std::error_code fs_error;
  const std::filesystem::path out_dir(o.out);
  std::filesystem::create_directories(out_dir, fs_error);
  if (fs_error) {
    std::fprintf(stderr, "swarm_sim: cannot create %s: %s\n", o.out.c_str(),
                 fs_error.message().c_str());
    return kExitFailure;
  }
  if (o.save_populations) {
    context.populations_dir = (out_dir / "populations").string();
    std::filesystem::create_directories(context.populations_dir, fs_error);
    if (fs_error) {
      std::fprintf(stderr, "swarm_sim: cannot create %s: %s\n", context.populations_dir.c_str(),
                   fs_error.message().c_str());
      return kExitFailure;
    }
  }
  std::ofstream episodes_csv(out_dir / "episodes.csv", std::ios::binary);
  std::ofstream trajectories_csv(out_dir / "trajectories.csv", std::ios::binary);
  if (!episodes_csv || !trajectories_csv) {
    std::fprintf(stderr, "swarm_sim: cannot write into %s\n", o.out.c_str());
    return kExitFailure;
  }
  episodes_csv << "episode,robot,steps,reached,collisions,path_length,seed\n";
  trajectories_csv << "episode,t,robot,x,y,theta,seed\n";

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
    progress.update(episodes_done.load(std::memory_order_relaxed));
  }
  for (auto& worker : workers)
    worker.join();
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  episodes_csv.close();
  trajectories_csv.close();
  if (!error.empty()) {
    std::fprintf(stderr, "swarm_sim: %s\n", error.c_str());
    return kExitFailure;
  }
  if (!episodes_csv || !trajectories_csv) {
    std::fprintf(stderr, "swarm_sim: writing into %s failed\n", o.out.c_str());
    return kExitFailure;
  }

  const nlohmann::ordered_json summary =
      summarise(o, *scenario, context.robots, step_limit, rows, wall_s);
  std::string write_error;
  if (!write_file(out_dir / "scenario.json", scenario_json(*scenario, first.robots).dump(2) + "\n",
                  write_error) ||
      !write_file(out_dir / "summary.json", summary.dump(2) + "\n", write_error)) {
    std::fprintf(stderr, "swarm_sim: %s\n", write_error.c_str());
    return kExitFailure;
  }
  int exit_code = 0;
  if (o.plot) {
    const int plot_status = run_plot_script(o.out);
    if (plot_status != 0) {
      std::fprintf(stderr, "swarm_sim: the plot script failed (status %d)\n", plot_status);
      exit_code = kExitFailure;
    }
  }
  std::printf("%s\n", summary.dump().c_str());
  return exit_code;
}

int bench_command(const BenchOptions& o) {
  const auto scenario = load_or_report(o.scenario_file);
  if (!scenario)
    return kExitBadInput;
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

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"swarm_sim: headless 2-D multi-robot simulator"};
  app.require_subcommand(1);

  RunOptions run;
  auto* run_cmd = app.add_subcommand("run", "run episodes of a scenario with a controller");
  run_cmd->add_option("--scenario", run.scenario_file, "scenario YAML file")->required();
  run_cmd->add_option("--controller", run.controller, "controller name (see `controllers`)")
      ->required();
  run_cmd->add_option("--episodes", run.episodes, "episodes per seed")
      ->check(CLI::Range(std::size_t{1}, std::size_t{100000000}))
      ->capture_default_str();
  run_cmd->add_option("--seed", run.seed, "first seed")->capture_default_str();
  run_cmd->add_option("--seeds", run.seeds, "number of seeds (seed, seed+1, ...)")
      ->check(CLI::Range(std::size_t{1}, std::size_t{100000}))
      ->capture_default_str();
  run_cmd->add_option("--out", run.out, "output folder")->required();
  run_cmd->add_option("--robots", run.robots, "robot count (default: the scenario's)")
      ->check(CLI::Range(std::size_t{1}, swarm::sim::kMaxRobots));
  run_cmd->add_option("--step-limit", run.step_limit, "steps per episode (default: scenario's)")
      ->check(CLI::Range(std::uint32_t{1}, std::uint32_t{100000000}));
  run_cmd->add_option("--jobs", run.jobs, "parallel threads")
      ->check(CLI::Range(std::size_t{1}, std::size_t{256}))
      ->capture_default_str();
  run_cmd->add_option("--trace", run.trace, "episodes written to trajectories.csv")
      ->check(CLI::IsMember({"all", "first-last", "last", "none"}))
      ->capture_default_str();
  run_cmd->add_option("--trace-every", run.trace_every, "write every n-th step of a trace")
      ->check(CLI::Range(std::uint32_t{1}, std::uint32_t{1000000}))
      ->capture_default_str();
  run_cmd->add_option("--comm-range", run.comm_range, "m within which robots hear each other")
      ->check(CLI::Range(0.0, 1e6))
      ->capture_default_str();
  run_cmd->add_option("--share", run.share, "learning controllers share rules (public rule set)")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  run_cmd->add_option("--load", run.load, "population file every robot starts from");
  run_cmd->add_flag("--eval", run.evaluation, "evaluation: exploit only, no learning");
  run_cmd->add_flag("--save-populations", run.save_populations,
                    "write each robot's population to DIR/populations/ at the end");
  run_cmd->add_flag("--plot", run.plot, "draw figures with sim/tools/plot_run.py");
  run_cmd->add_flag("!--no-progress", run.progress, "no progress bar");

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
  return run_command(run);
}
