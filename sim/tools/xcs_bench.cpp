// xcs_bench: learns a benchmark environment with the core's XCS-GD and
// reports accuracy (or steps) and speed. The last stdout line is one JSON
// object; a progress bar goes to stderr when it is a terminal.
//   xcs_bench mux --bits 6|11|20|37 [--pop N] [--problems P] [--seed S] ...
//   xcs_bench maze FILE [--bits 2|3] [--trials T] [--max-steps S] ...
// Protocol (Wilson 1995; Butz and Wilson 2001): explore and exploit problems
// (trials) alternate; accuracy (steps to food) is the moving average of the
// last --window exploit ones; rates are over the whole run's wall time,
// exploit work included. The maze subcommand has its own defaults (N 2000,
// XCS-GD maze settings, --exploit-learning on; see main). Bad flags or
// grids: a message and exit code 2.
#include <sys/resource.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "progress_bar.hpp"
#include "swarm/core/ternary_condition_store.hpp"
#include "swarm/core/xcs.hpp"
#include "swarm/sim/maze.hpp"
#include "swarm/sim/multiplexer.hpp"

namespace {

using swarm::core::XcsMode;
using swarm::core::XcsParameters;

// Population capacity of the benchmark instances: N up to this, minus the
// room the GA needs for its two children.
constexpr std::size_t kBenchCapacity = 16384;

// Problem, trial, step and window counts.
const CLI::Range kCountRange(std::size_t{1}, std::size_t{1000000000});

struct BenchOptions {
  XcsParameters xcs;
  std::size_t bits = 6;
  std::size_t problems = 10000;
  std::size_t trials = 10000;
  std::size_t window = 1000;
  std::string maze_file;
  int sensor_bits = 2;
  std::size_t max_steps = 50;
  bool progress = true;
  std::string gradient = "on";
  std::string selection = "roulette";
  std::string crossover = "two-point";
  std::string explore = "random";
  std::string ga_subsumption = "on";
  std::string as_subsumption = "on";
  std::string mam = "on";
  std::string exploit_learning = "off";
};

long peak_rss_kb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss;
}

// Moving average of the last `window` 0/1 outcomes, in a buffer sized once.
class MovingAverage {
 public:
  explicit MovingAverage(std::size_t window) : values_(window, 0.0) {}
  void add(double value) {
    sum_ += value - values_[next_];
    values_[next_] = value;
    next_ = (next_ + 1) % values_.size();
    if (count_ < values_.size())
      ++count_;
  }
  double mean() const { return count_ == 0 ? 0.0 : sum_ / static_cast<double>(count_); }
  bool full() const { return count_ == values_.size(); }

 private:
  std::vector<double> values_;
  std::size_t next_ = 0;
  std::size_t count_ = 0;
  double sum_ = 0.0;
};

// Fields every run reports: the learner's set-up and its counters.
void add_run_fields(nlohmann::json& result, const XcsParameters& parameters,
                    const BenchOptions& options, const swarm::core::XcsCounters& counters) {
  result["seed"] = parameters.seed;
  result["N"] = parameters.population_size;
  result["window"] = options.window;
  result["gradient"] = parameters.gradient_descent;
  result["selection"] = options.selection;
  result["exploit_learning"] = parameters.learn_in_exploit;
  result["macro_classifiers"] = counters.macro_classifiers;
  result["micro_classifiers"] = counters.micro_classifiers;
  result["coverings"] = counters.coverings;
  result["ga_runs"] = counters.ga_runs;
  result["subsumptions"] = counters.subsumptions;
  result["deletions"] = counters.deletions;
}

template <std::size_t Words>
int run_mux(const BenchOptions& options) {
  using Store = swarm::core::TernaryConditionStore<Words, kBenchCapacity>;
  using Learner = swarm::core::Xcs<Store>;
  XcsParameters parameters = options.xcs;
  parameters.condition_length = options.bits;
  parameters.number_of_actions = 2;
  if (auto error = Learner::validate(parameters)) {
    std::fprintf(stderr, "xcs_bench: %s\n", error->c_str());
    return 2;
  }
  auto environment = swarm::sim::Multiplexer::with_bits(options.bits, parameters.seed ^ 0x5eedULL);
  auto learner = std::make_unique<Learner>(parameters);
  MovingAverage accuracy(options.window);
  swarm::tools::TerminalProgressBar progress(options.progress, options.problems);
  std::optional<std::size_t> problems_to_full_accuracy;

  typename Learner::Input input{};
  const auto start = std::chrono::steady_clock::now();
  for (std::size_t problem = 1; problem <= options.problems; ++problem) {
    const auto& explore_input = environment->next_problem();
    for (std::size_t w = 0; w < Words; ++w)
      input.words[w] = explore_input.words[w];
    const int explore_action = learner->decide(input, XcsMode::kExplore);
    learner->reward(environment->reward(explore_action));

    const auto& exploit_input = environment->next_problem();
    for (std::size_t w = 0; w < Words; ++w)
      input.words[w] = exploit_input.words[w];
    const int exploit_action = learner->decide(input, XcsMode::kExploit);
    accuracy.add(exploit_action == environment->correct_action(exploit_input) ? 1.0 : 0.0);
    if (!problems_to_full_accuracy && accuracy.full() && accuracy.mean() == 1.0) {
      problems_to_full_accuracy = problem;
    }
    if ((problem & 1023U) == 0 || problem == options.problems) {
      if (progress.enabled()) {
        char detail[32];
        std::snprintf(detail, sizeof detail, "accuracy %.3f", accuracy.mean());
        progress.update(problem, detail);
      }
    }
  }
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const auto counters = learner->counters();

  nlohmann::json result;
  result["env"] = "mux" + std::to_string(options.bits);
  add_run_fields(result, parameters, options, counters);
  result["problems"] = options.problems;
  result["final_accuracy"] = accuracy.mean();
  result["problems_to_full_accuracy"] =
      problems_to_full_accuracy ? nlohmann::json(*problems_to_full_accuracy) : nlohmann::json();
  result["explore_problems_per_s"] = static_cast<double>(options.problems) / wall_s;
  result["wall_s"] = wall_s;
  result["peak_rss_kb"] = peak_rss_kb();
  std::printf("%s\n", result.dump().c_str());
  return 0;
}

int run_maze(const BenchOptions& options) {
  using Store = swarm::core::TernaryConditionStore<1, kBenchCapacity>;
  using Learner = swarm::core::Xcs<Store>;
  auto loaded = swarm::sim::Maze::load(options.maze_file);
  if (!loaded.maze) {
    std::fprintf(stderr, "xcs_bench: %s\n", loaded.error.c_str());
    return 2;
  }
  const swarm::sim::Maze& maze = *loaded.maze;
  swarm::sim::MazeEnvironment environment(maze, options.sensor_bits, options.xcs.seed ^ 0x5eedULL);
  XcsParameters parameters = options.xcs;
  parameters.condition_length = environment.input_bits();
  parameters.number_of_actions = swarm::sim::MazeEnvironment::actions();
  if (auto error = Learner::validate(parameters)) {
    std::fprintf(stderr, "xcs_bench: %s\n", error->c_str());
    return 2;
  }
  auto learner = std::make_unique<Learner>(parameters);
  MovingAverage steps_average(options.window);
  swarm::tools::TerminalProgressBar progress(options.progress, options.trials);
  std::size_t env_steps = 0;

  const auto start = std::chrono::steady_clock::now();
  for (std::size_t trial = 1; trial <= options.trials; ++trial) {
    environment.start_trial();
    for (std::size_t step = 1; step <= options.max_steps; ++step) {
      const int action = learner->decide(environment.sense(), XcsMode::kExplore);
      const auto outcome = environment.step(action);
      ++env_steps;
      learner->reinforce(outcome.reward, outcome.reached_food);
      if (outcome.reached_food)
        break;
    }
    learner->end_trial();

    environment.start_trial();
    std::size_t steps = 0;
    for (std::size_t step = 1; step <= options.max_steps; ++step) {
      const int action = learner->decide(environment.sense(), XcsMode::kExploit);
      const auto outcome = environment.step(action);
      ++env_steps;
      learner->reinforce(outcome.reward, outcome.reached_food);  // no-op unless learn_in_exploit
      steps = step;
      if (outcome.reached_food)
        break;
    }
    learner->end_trial();
    steps_average.add(static_cast<double>(steps));
    if (((trial & 63U) == 0 || trial == options.trials) && progress.enabled()) {
      char detail[32];
      std::snprintf(detail, sizeof detail, "steps %.3f", steps_average.mean());
      progress.update(trial, detail);
    }
  }
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const auto counters = learner->counters();

  std::string name = options.maze_file;
  if (const auto slash = name.find_last_of('/'); slash != std::string::npos)
    name.erase(0, slash + 1);
  if (const auto dot = name.find_last_of('.'); dot != std::string::npos)
    name.erase(dot);
  nlohmann::json result;
  result["env"] = name;
  result["file"] = options.maze_file;
  result["sensor_bits"] = options.sensor_bits;
  add_run_fields(result, parameters, options, counters);
  result["trials"] = options.trials;
  result["max_steps"] = options.max_steps;
  result["final_steps"] = steps_average.mean();
  result["optimal_steps"] = maze.optimal_average_steps();
  result["env_steps"] = env_steps;
  result["env_steps_per_s"] = static_cast<double>(env_steps) / wall_s;
  result["wall_s"] = wall_s;
  result["peak_rss_kb"] = peak_rss_kb();
  std::printf("%s\n", result.dump().c_str());
  return 0;
}

bool on_off(const std::string& text) {
  return text == "on";
}

void add_xcs_flags(CLI::App& command, BenchOptions& o) {
  auto& x = o.xcs;
  command.add_option("--seed", x.seed, "random seed")->capture_default_str();
  command.add_option("--pop", x.population_size, "N, bound on micro-classifiers")
      ->check(CLI::Range(std::size_t{1}, kBenchCapacity - 2))
      ->capture_default_str();
  command.add_option("--gradient", o.gradient, "XCS-GD prediction update")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  command.add_option("--selection", o.selection, "GA selection")
      ->check(CLI::IsMember({"tournament", "roulette"}))
      ->capture_default_str();
  command.add_option("--crossover", o.crossover, "GA crossover")
      ->check(CLI::IsMember({"one-point", "two-point", "uniform"}))
      ->capture_default_str();
  command.add_option("--explore", o.explore, "explore action choice")
      ->check(CLI::IsMember({"random", "epsilon-greedy"}))
      ->capture_default_str();
  command.add_option("--p-hash", x.p_hash, "P#, don't-care probability in covering")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  command.add_option("--beta", x.beta, "learning rate")->check(CLI::Range(0.0, 1.0));
  command.add_option("--alpha", x.alpha, "accuracy fall-off")->check(CLI::Range(0.0, 1.0));
  command.add_option("--epsilon0", x.epsilon0, "error threshold")->check(CLI::PositiveNumber);
  command.add_option("--nu", x.nu, "accuracy exponent")->check(CLI::PositiveNumber);
  command.add_option("--gamma", x.gamma, "discount")->check(CLI::Range(0.0, 1.0));
  command.add_option("--theta-ga", x.theta_ga, "GA threshold")->check(CLI::NonNegativeNumber);
  command.add_option("--chi", x.chi, "crossover probability")->check(CLI::Range(0.0, 1.0));
  command.add_option("--mu", x.mu, "mutation probability")->check(CLI::Range(0.0, 1.0));
  command.add_option("--theta-del", x.theta_del, "deletion experience threshold");
  command.add_option("--delta", x.delta, "deletion fitness fraction")->check(CLI::Range(0.0, 1.0));
  command.add_option("--theta-sub", x.theta_sub, "subsumption experience threshold");
  command.add_option("--theta-mna", x.theta_mna, "minimal actions in [M] (0: all)");
  command.add_option("--tau", x.tau, "tournament size fraction")->check(CLI::Range(0.0, 1.0));
  command.add_option("--p-explr", x.p_explr, "epsilon-greedy exploration")
      ->check(CLI::Range(0.0, 1.0));
  command.add_option("--ga-subsumption", o.ga_subsumption)->check(CLI::IsMember({"on", "off"}));
  command.add_option("--as-subsumption", o.as_subsumption)->check(CLI::IsMember({"on", "off"}));
  command.add_option("--mam", o.mam)->check(CLI::IsMember({"on", "off"}));
  command.add_option("--p-initial", x.p_initial, "p_I, prediction of new classifiers");
  command.add_option("--epsilon-initial", x.epsilon_initial, "eps_I, error of new classifiers")
      ->check(CLI::NonNegativeNumber);
  command.add_option("--fitness-initial", x.fitness_initial, "F_I, fitness of new classifiers")
      ->check(CLI::PositiveNumber);
  command.add_flag("!--no-progress", o.progress, "no progress bar");
}

void apply_choices(BenchOptions& o) {
  using swarm::core::CrossoverKind;
  using swarm::core::ExploreStrategy;
  using swarm::core::SelectionKind;
  o.xcs.gradient_descent = on_off(o.gradient);
  o.xcs.selection =
      o.selection == "tournament" ? SelectionKind::kTournament : SelectionKind::kRouletteWheel;
  o.xcs.crossover = o.crossover == "one-point" ? CrossoverKind::kOnePoint
                    : o.crossover == "uniform" ? CrossoverKind::kUniform
                                               : CrossoverKind::kTwoPoint;
  o.xcs.explore_strategy =
      o.explore == "epsilon-greedy" ? ExploreStrategy::kEpsilonGreedy : ExploreStrategy::kRandom;
  o.xcs.do_ga_subsumption = on_off(o.ga_subsumption);
  o.xcs.do_action_set_subsumption = on_off(o.as_subsumption);
  o.xcs.mam = on_off(o.mam);
  o.xcs.learn_in_exploit = on_off(o.exploit_learning);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"xcs_bench: XCS-GD on benchmark environments"};
  app.require_subcommand(1);
  BenchOptions mux;
  auto* mux_command = app.add_subcommand("mux", "Boolean multiplexer, reward 1000 or 0");
  mux_command->add_option("--bits", mux.bits, "multiplexer length")
      ->check(CLI::IsMember({6, 11, 20, 37, 70}))
      ->capture_default_str();
  mux_command->add_option("--problems", mux.problems, "explore problems")
      ->check(kCountRange)
      ->capture_default_str();
  mux_command->add_option("--window", mux.window, "exploit moving-average window")
      ->check(kCountRange)
      ->capture_default_str();
  add_xcs_flags(*mux_command, mux);

  BenchOptions maze;
  maze.window = 500;
  // Maze defaults: the XCS-GD multistep settings of Butz, Goldberg and Lanzi
  // (2005) (epsilon0 1, alpha 1, mu 0.01, P# 0.3, tournament tau 0.4, no
  // action-set subsumption; beta 0.2, gamma 0.71, theta_GA 25 unchanged)
  // with XCSJava's learning in exploit trials (predictions only, no GA).
  // Measured with these defaults (N 2000, 10000 explore trials, --max-steps
  // 50, window 500), seeds 1..10, median [min, max] of final_steps:
  //   maze      optimum  XCS-GD                  plain XCS (--gradient off)
  //   woods1    1.6875   1.687 [1.662, 1.712]    1.687 [1.662, 1.712]
  //   woods2    1.6875   1.680 [1.658, 1.708]    1.680 [1.658, 1.708]
  //   maze4     3.5      3.501 [3.408, 3.588]    3.501 [3.408, 3.592]
  //   maze5     4.611    4.699 [4.568, 4.764]    4.689 [4.578, 4.984]
  //   maze6     5.194    5.220 [5.104, 5.476]    5.365 [5.156, 42.204] (3 of 10 fail)
  //   woods14   9.5      10.620 [9.890, 11.160]  42.373 [10.646, 45.230] (8 of 10 fail)
  // With --exploit-learning off, XCS-GD reaches 8.97 [5.96, 13.68] on Maze5
  // and 5.67 [5.31, 8.69] on Maze6. Butz and Wilson's defaults (epsilon0 10,
  // alpha 0.1, mu 0.04, P# 0.33, roulette, action-set subsumption, no
  // exploit learning; seed 1) give 6.4 on Maze5, 8.4 on Maze6, ~40 on
  // Woods14. With epsilon0 10 / alpha 0.1 and the rest as here Woods14
  // stalls at ~22 (4 seeds); with action-set subsumption on (epsilon0 10,
  // alpha 0.1, exploit learning on) 1-2 of 6 Maze6 runs loop at ~40 steps.
  // Woods14 alone does better with --gamma 0.8: 10.04 [9.57, 10.69].
  maze.xcs.population_size = 2000;
  maze.xcs.epsilon0 = 1.0;
  maze.xcs.alpha = 1.0;
  maze.xcs.mu = 0.01;
  maze.xcs.p_hash = 0.3;
  maze.selection = "tournament";
  maze.as_subsumption = "off";
  maze.exploit_learning = "on";
  auto* maze_command = app.add_subcommand("maze", "maze or woods grid from a text file");
  maze_command->add_option("FILE", maze.maze_file, "grid file")->required();
  maze_command->add_option("--bits", maze.sensor_bits, "bits per sensed neighbour")
      ->check(CLI::IsMember({2, 3}))
      ->capture_default_str();
  maze_command->add_option("--trials", maze.trials, "explore trials")
      ->check(kCountRange)
      ->capture_default_str();
  maze_command->add_option("--max-steps", maze.max_steps, "step limit of a trial")
      ->check(kCountRange)
      ->capture_default_str();
  maze_command->add_option("--window", maze.window, "exploit moving-average window")
      ->check(kCountRange)
      ->capture_default_str();
  add_xcs_flags(*maze_command, maze);
  maze_command
      ->add_option("--exploit-learning", maze.exploit_learning,
                   "exploit steps update [A]-1 and [A] (no GA)")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "xcs_bench: %s\n", e.what());
    return 2;
  }
  if (mux_command->parsed()) {
    apply_choices(mux);
    return mux.bits <= 64 ? run_mux<1>(mux) : run_mux<2>(mux);
  }
  if (maze_command->parsed()) {
    apply_choices(maze);
    return run_maze(maze);
  }
  return 2;
}
