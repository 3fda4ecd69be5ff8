// firmware_app itself, measured: this program writes a configuration and a
// saved population of N classifiers, starts firmware_app on a simulated CAN
// bus (monotonic clock at --rate-hz, optional SCHED_FIFO and CPU), plays its
// plant (range and pose frames at 100 Hz, a unicycle driven by the motor
// commands), and reports:
//   - start-up: spawn to the first motor frame on the bus (outside view),
//     and main() to the first control step (firmware_app's own figure);
//   - the control loop's wake-up latency, step time and overruns over
//     --seconds, from firmware_app --stats.
// One JSON line on stdout, in the shape scripts/bench_loop_timing.sh reads.
//   firmware_bench --firmware PATH [--rate-hz 100] [--seconds 60] [--fifo P]
//                  [--cpu N] [--population 2000] [--starts K]
// --starts K: K short runs that only measure start-up (median and max).
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "swarm/core/population_codec.hpp"
#include "swarm/drivers/can_port.hpp"
#include "swarm/drivers/motor_frame.hpp"
#include "swarm/drivers/pose_frame.hpp"
#include "swarm/drivers/range_frame.hpp"
#include "swarm/firmware_app/firmware_config.hpp"

extern char** environ;

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using swarm::firmware_app::FirmwareNavigator;

constexpr int kSensors = 24;

// N distinct random classifiers (numerosity 1) saved as firmware_app saves.
std::vector<std::uint8_t> make_population(std::size_t n, std::uint64_t seed) {
  swarm::core::NavigatorSettings settings =
      swarm::firmware_app::default_firmware_navigator_settings();
  settings.xcs.population_size = n;
  auto navigator = std::make_unique<FirmwareNavigator>(settings);
  auto& learner = navigator->learner();
  std::mt19937_64 random(seed);
  const std::uint64_t mask = (std::uint64_t{1} << swarm::core::kNavigationConditionBits) - 1;
  std::size_t made = 0;
  while (made < n) {
    FirmwareNavigator::Learner::Init c;
    c.condition.care[0] = random() & mask;
    c.condition.value[0] = random() & c.condition.care[0];
    c.action = static_cast<int>(random() % swarm::core::kMotionPrimitives);
    c.prediction = static_cast<double>(random() % 1000);
    c.error = static_cast<double>(random() % 100);
    c.fitness = static_cast<double>(random() % 1000) / 1000.0;
    c.numerosity = 1;
    c.experience = static_cast<std::uint32_t>(random() % 100);
    c.time_stamp = 0;
    c.action_set_size = 10.0;
    if (learner.add_classifier(c) != FirmwareNavigator::Learner::kNoSlot)
      ++made;
  }
  return swarm::core::save_population(learner);
}

struct Run {
  double spawn_to_first_motor_s = -1.0;
  nlohmann::json stats;
  int exit_code = -1;
  std::string stderr_text;
};

Run run_firmware(const std::string& firmware, const fs::path& folder, const fs::path& config,
                 double seconds, const std::string& bus) {
  Run run;
  const fs::path stats = folder / "stats.json";
  const fs::path err = folder / "firmware.err";
  fs::remove(stats);
  auto plant_port = swarm::drivers::open_can_port("sim:" + bus + "?node=plant");
  if (!plant_port)
    throw std::runtime_error(plant_port.error);
  std::vector<std::string> args = {firmware,       "--config",   config.string(),        "--stats",
                                   stats.string(), "--duration", std::to_string(seconds)};
  std::vector<char*> argv;
  argv.reserve(args.size() + 1);
  for (auto& a : args)
    argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  // The plant is on the bus before the program starts: time from spawn.
  pid_t pid = -1;
  const auto spawned_at = Clock::now();
  if (posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ) != 0)
    throw std::runtime_error("cannot start " + firmware);
  posix_spawn_file_actions_destroy(&actions);

  // The plant: 100 Hz range and pose frames; the motor commands move it.
  double x = 0, y = 0, heading = 0, v = 0, omega = 0;
  std::array<std::uint8_t, kSensors> sequence{};
  auto next = Clock::now();
  int status = 0;
  for (;;) {
    for (std::uint8_t k = 0; k < kSensors; ++k) {
      swarm::drivers::RangeReading r;
      r.sensor = k;
      r.distance_mm = static_cast<std::uint16_t>(1500 + 200 * std::sin(0.3 * x + k));
      r.sequence = sequence[k]++;
      (void)plant_port.port->write(swarm::drivers::encode_range(r));
    }
    (void)plant_port.port->write(swarm::drivers::encode_pose({x, y, heading}));
    swarm::drivers::ReceivedFrame f;
    for (;;) {
      const swarm::drivers::ReadStatus got = plant_port.port->read(f);
      if (got == swarm::drivers::ReadStatus::kEmpty || got == swarm::drivers::ReadStatus::kFailed)
        break;
      if (got != swarm::drivers::ReadStatus::kFrame)
        continue;  // error frames, malformed ones
      const auto m = swarm::drivers::decode_motor(f.frame);
      if (!m)
        continue;
      if (run.spawn_to_first_motor_s < 0)
        run.spawn_to_first_motor_s =
            std::chrono::duration<double>(Clock::now() - spawned_at).count();
      v = m.command.v_mps;
      omega = m.command.omega_radps;
    }
    x += v * 0.01 * std::cos(heading);
    y += v * 0.01 * std::sin(heading);
    heading += omega * 0.01;
    if (::waitpid(pid, &status, WNOHANG) == pid)
      break;
    if (Clock::now() - spawned_at > std::chrono::duration<double>(seconds + 30.0)) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      throw std::runtime_error("firmware_app did not stop after --duration " +
                               std::to_string(seconds));
    }
    next += std::chrono::milliseconds(10);
    std::this_thread::sleep_until(next);
  }
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
  std::ifstream err_in(err);
  std::stringstream err_text;
  err_text << err_in.rdbuf();
  run.stderr_text = err_text.str();
  std::ifstream in(stats);
  if (in)
    run.stats = nlohmann::json::parse(in, nullptr, false);
  return run;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"firmware_app's start-up and control-loop timing against a simulated plant"};
  std::string firmware;
  double rate_hz = 100.0;
  double seconds = 60.0;
  int fifo = 0;
  int cpu = -1;
  std::size_t population = 2000;
  int starts = 0;
  app.add_option("--firmware", firmware, "firmware_app to run")->required();
  app.add_option("--rate-hz", rate_hz, "control rate")->check(CLI::Range(1.0, 10000.0));
  app.add_option("--seconds", seconds, "length of the timed run")->check(CLI::Range(1.0, 1e6));
  app.add_option("--fifo", fifo, "SCHED_FIFO priority (0: SCHED_OTHER)")->check(CLI::Range(0, 99));
  app.add_option("--cpu", cpu, "pin the control thread (-1: no)")->check(CLI::Range(-1, 1023));
  app.add_option("--population", population, "classifiers in the saved population")
      ->check(CLI::Range(1, 4094));
  app.add_option("--starts", starts, "only measure start-up, this many times")
      ->check(CLI::Range(0, 1000));
  CLI11_PARSE(app, argc, argv);
  const fs::path folder =
      fs::temp_directory_path() / ("firmware-bench-" + std::to_string(::getpid()));
  try {
    fs::create_directories(folder);
    ::setenv("SWARM_CAN_SIM_DIR", folder.c_str(), 1);
    const std::vector<std::uint8_t> bytes = make_population(population, 1);
    const fs::path population_file = folder / "robot.pop";
    const fs::path config = folder / "robot.yaml";
    std::ofstream(config) << "robot:\n  id: 1\n  goal: [100.0, 0.0]\n"
                          << "can:\n  port: \"sim:bench?node=robot\"\n"
                          << "sensors:\n  count: " << kSensors << "\n  max_range_m: 4.0\n"
                          << "dds:\n  enabled: false\n"
                          << "control:\n  rate_hz: " << rate_hz << "\n"
                          << "learner:\n  population_size: " << population << "\n"
                          << "persistence:\n  population_file: robot.pop\n  save_interval_s: 30\n"
                          << "realtime:\n  lock_memory: true\n  fifo_priority: " << fifo
                          << "\n  cpu: " << cpu << "\n";
    nlohmann::json out;
    const auto write_population = [&] {
      std::ofstream(population_file, std::ios::binary)
          .write(reinterpret_cast<const char*>(bytes.data()),
                 static_cast<std::streamsize>(bytes.size()));
    };
    if (starts > 0) {
      std::vector<double> outside, inside;
      for (int k = 0; k < starts; ++k) {
        write_population();  // every start loads the same N classifiers
        const Run run = run_firmware(firmware, folder, config, 1.0, "bench");
        if (run.exit_code != 0 || run.stats.is_discarded())
          throw std::runtime_error("firmware_app failed: " + run.stderr_text);
        if (run.stats["population_loaded"].get<std::size_t>() != population)
          throw std::runtime_error("the population did not load: " + run.stderr_text);
        outside.push_back(run.spawn_to_first_motor_s);
        inside.push_back(run.stats["startup_to_first_step_s"].get<double>());
      }
      std::sort(outside.begin(), outside.end());
      std::sort(inside.begin(), inside.end());
      out = {{"population", population},
             {"starts", starts},
             {"spawn_to_first_motor_frame_s",
              {{"median", outside[outside.size() / 2]},
               {"max", outside.back()},
               {"min", outside.front()}}},
             {"main_to_first_step_s",
              {{"median", inside[inside.size() / 2]},
               {"max", inside.back()},
               {"min", inside.front()}}}};
    } else {
      write_population();
      const Run run = run_firmware(firmware, folder, config, seconds, "bench");
      if (run.exit_code != 0 || run.stats.is_discarded())
        throw std::runtime_error("firmware_app failed: " + run.stderr_text);
      const auto& w = run.stats["wakeup_latency"];
      const auto& realtime = run.stats["realtime"];
      std::vector<std::string> warnings;
      std::istringstream lines(realtime["warnings"].get<std::string>());
      for (std::string line; std::getline(lines, line);)
        warnings.push_back(line);
      out = {{"program", "firmware_app"},
             {"rate_hz", rate_hz},
             {"seconds", seconds},
             {"latency_us",
              {{"p50", w["p50_us"]},
               {"p99", w["p99_us"]},
               {"p999", w["p999_us"]},
               {"max", w["max_us"]},
               {"mean", w["mean_us"]},
               {"min", w["min_us"]}}},
             {"step_time_us", run.stats["step_time"]},
             {"steps", run.stats["steps"]},
             {"overruns", run.stats["overruns"]},
             {"skipped_deadlines", run.stats["skipped_deadlines"]},
             {"decisions", run.stats["decisions"]},
             {"status", run.stats["status"]},
             {"policy", realtime["fifo"].get<bool>() ? "SCHED_FIFO" : "SCHED_OTHER"},
             {"memory_locked", realtime["memory_locked"]},
             {"warnings", warnings},
             {"population_loaded", run.stats["population_loaded"]},
             {"spawn_to_first_motor_frame_s", run.spawn_to_first_motor_s},
             {"main_to_first_step_s", run.stats["startup_to_first_step_s"]}};
    }
    fs::remove_all(folder);
    std::printf("%s\n", out.dump().c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "firmware_bench: %s\n", e.what());
    std::error_code ignored;
    fs::remove_all(folder, ignored);
    return 1;
  }
}
