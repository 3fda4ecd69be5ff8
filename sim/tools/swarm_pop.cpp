// swarm_pop: inspect and check a saved XCS population
// (core/population_codec.hpp), as `swarm_sim run --save-populations`
// (DIR/populations/seedS_robotI.swxcs) and firmware_app (robot-K.pop) write it.
//   swarm_pop dump FILE
//   swarm_pop check FILE [--max-prediction X]
// Both load FILE into the navigator's learner
// (XcsNavigationController::Navigator::Learner, default navigator settings:
// condition length 22, 7 actions) exactly as check_population_for (swarm_sim
// --load) does, so a file they read is one the simulator and the robots load.
// dump prints one JSON line per macro-classifier, in the file's order:
//   {"classifier":i,"condition":"01#...","action":a,"prediction":p,"error":e,
//    "fitness":f,"numerosity":n,"experience":x,"time_stamp":t,"action_set_size":s}
// (with "policy":[...] when the learner has policy parameters), then
//   {"file":FILE,"macro_classifiers":n,"micro_classifiers":m,"condition_length":L,
//    "actions":A,"policy_parameters":K,"learner_time":T}
// check holds every classifier to the bounds transport's validate_rule
// (rule_validation.cpp) puts on a received rule, with max_prediction X
// (default 1e6, RuleLimits'): prediction, error, fitness and policy
// parameters finite; |prediction| <= X; 0 <= error <= X; 0 <= fitness <= 1;
// numerosity >= 1 (experience is unsigned in a population: always >= 0).
// The codec already refuses, at load, non-canonical conditions, actions out
// of range, non-finite numbers, negative errors and fitness above 1 + 1e-9.
// A hostile rule from `swarm_dds rogue` (prediction 6.66e66) fails the check.
// check prints one JSON line,
//   {"file":FILE,"ok":true,"macro_classifiers":n,"micro_classifiers":m,"max_prediction":X}
// or {"file":FILE,"ok":false,"classifier":i,"problem":"..."} and the problem
// on stderr too.
// Exit codes: 0 done (check: every classifier within the bounds); 1 check
// found an offending classifier (the first one is named; the file itself is
// intact: its size, checksum and header are right), or stdout failed; 2 bad
// usage, or a file that cannot be read or is no population of this learner
// (truncated, corrupt, another format or shape; the message names the file
// and what is wrong).
#include <CLI/CLI.hpp>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "swarm/core/learning_navigator.hpp"
#include "swarm/core/population_codec.hpp"
#include "swarm/core/ternary_format.hpp"
#include "swarm/sim/learning_controllers.hpp"

namespace {

using Json = nlohmann::ordered_json;
using Learner = swarm::sim::XcsNavigationController::Navigator::Learner;
using Navigator = swarm::sim::XcsNavigationController::Navigator;

constexpr int kExitSuccess = 0;
constexpr int kExitFailure = 1;
constexpr int kExitBadInput = 2;

// The largest file a population of this learner can be: anything longer is
// refused before it is read whole.
constexpr std::size_t kLargestPopulationBytes =
    swarm::core::kPopulationHeaderBytes +
    Learner::kCapacity * swarm::core::population_record_bytes<Learner>() + 4;

// The codec names a classifier it refuses "classifier R: ..." and checks
// every record only after the file's size, checksum and header: such a
// file is intact, one of its classifiers is out of bounds.
constexpr std::string_view kCodecClassifierPrefix = "classifier ";

struct Outcome {
  int exit_code = kExitSuccess;
  std::string error;  // for stderr, already naming the file
};

// The bytes of `path`, or what is wrong (no file, a folder, too large).
std::optional<std::vector<std::uint8_t>> read_population_file(const std::string& path,
                                                              std::string& problem) {
  std::FILE* file = std::fopen(path.c_str(), "rb");
  if (file == nullptr) {
    problem = "cannot read the file: " + std::string(std::strerror(errno));
    return std::nullopt;
  }
  std::vector<std::uint8_t> bytes(kLargestPopulationBytes + 1);
  const std::size_t read = std::fread(bytes.data(), 1, bytes.size(), file);
  const bool failed = std::ferror(file) != 0;
  const int read_errno = errno;
  std::fclose(file);
  if (failed) {
    problem = "cannot read the file: " + std::string(std::strerror(read_errno));
    return std::nullopt;
  }
  if (read > kLargestPopulationBytes) {
    problem = "more than " + std::to_string(kLargestPopulationBytes) +
              " bytes: larger than any population of the navigator's learner";
    return std::nullopt;
  }
  bytes.resize(read);
  return bytes;
}

// A learner holding the population of `path`.
struct LoadedPopulation {
  std::unique_ptr<Learner> learner;
  swarm::core::PopulationLoadResult result;
};

// Loads `path` as check_population_for does. On failure, the outcome says
// why and whether the file is intact but a classifier was refused
// (kExitFailure) or the file is unusable (kExitBadInput).
Outcome load(const std::string& path, LoadedPopulation& out) {
  std::string problem;
  const std::optional<std::vector<std::uint8_t>> bytes = read_population_file(path, problem);
  if (!bytes)
    return {kExitBadInput, path + ": " + problem};
  out.learner = std::make_unique<Learner>(
      Navigator::completed(swarm::core::default_navigator_settings()).xcs);
  out.result = swarm::core::load_population(*out.learner, *bytes);
  if (out.result)
    return {};
  const bool classifier_refused = out.result.error.starts_with(kCodecClassifierPrefix);
  return {classifier_refused ? kExitFailure : kExitBadInput, path + ": " + out.result.error};
}

// JSON has no NaN or infinity: those become strings.
Json number(double x) {
  if (std::isnan(x))
    return "NaN";
  if (std::isinf(x))
    return x > 0 ? "Infinity" : "-Infinity";
  return x;
}

bool print_line(const Json& line) {
  const std::string text = line.dump(-1, ' ', false, Json::error_handler_t::replace) + '\n';
  return std::fputs(text.c_str(), stdout) >= 0 && std::fflush(stdout) == 0;
}

Outcome stdout_failed() {
  return {kExitFailure, std::string("stdout: ") + std::strerror(errno)};
}

Outcome dump(const std::string& path) {
  LoadedPopulation population;
  if (Outcome loaded = load(path, population); loaded.exit_code != kExitSuccess)
    return {kExitBadInput, loaded.error};  // nothing to dump
  const Learner& learner = *population.learner;
  const auto& parameters = learner.parameters();
  std::size_t index = 0;
  bool printed = true;
  learner.for_each_classifier([&](std::uint32_t, const auto& c) {
    Json line{{"classifier", index++},
              {"condition", swarm::core::format_ternary(c.condition.value, c.condition.care,
                                                        parameters.condition_length)},
              {"action", c.action},
              {"prediction", number(c.prediction)},
              {"error", number(c.error)},
              {"fitness", number(c.fitness)},
              {"numerosity", c.numerosity},
              {"experience", c.experience},
              {"time_stamp", c.time_stamp},
              {"action_set_size", number(c.action_set_size)}};
    if constexpr (Learner::kPolicySize > 0) {
      Json policy = Json::array();
      for (int k = 0; k < Learner::kPolicySize; ++k)
        policy.push_back(number(c.policy[k]));
      line["policy"] = policy;
    }
    printed = printed && print_line(line);
  });
  printed = printed && print_line({{"file", path},
                                   {"macro_classifiers", population.result.macro_classifiers},
                                   {"micro_classifiers", population.result.micro_classifiers},
                                   {"condition_length", parameters.condition_length},
                                   {"actions", parameters.number_of_actions},
                                   {"policy_parameters", Learner::kPolicySize},
                                   {"learner_time", learner.time()}});
  return printed ? Outcome{} : stdout_failed();
}

// What is wrong with one classifier by validate_rule's bounds, or "".
template <class Classifier>
std::string rule_bound_problem(const Classifier& c, double max_prediction) {
  if (!std::isfinite(c.prediction) || !std::isfinite(c.error) || !std::isfinite(c.fitness))
    return "NaN or infinite prediction, error or fitness";
  if constexpr (Learner::kPolicySize > 0) {
    if (!c.policy.allFinite())
      return "NaN or infinite policy parameter";
  }
  const auto text = [](double x) { return Json(x).dump(); };
  if (std::fabs(c.prediction) > max_prediction)
    return "prediction " + text(c.prediction) + " beyond +-" + text(max_prediction);
  if (c.error < 0.0 || c.error > max_prediction)
    return "prediction error " + text(c.error) + " outside [0, " + text(max_prediction) + "]";
  if (c.fitness < 0.0 || c.fitness > 1.0)
    return "fitness " + text(c.fitness) + " outside [0, 1]";
  if (c.numerosity < 1)
    return "numerosity 0";
  return {};
}

Outcome check(const std::string& path, double max_prediction) {
  LoadedPopulation population;
  Outcome loaded = load(path, population);
  if (loaded.exit_code == kExitBadInput)
    return loaded;
  std::optional<std::size_t> offender;
  std::string problem;
  if (loaded.exit_code != kExitSuccess) {
    // "classifier R: what": the codec's record number is the file's order.
    const std::string& error = population.result.error;
    offender = std::strtoull(error.c_str() + kCodecClassifierPrefix.size(), nullptr, 10);
    const std::size_t colon = error.find(": ");
    problem = colon == std::string::npos ? error : error.substr(colon + 2);
  } else {
    std::size_t index = 0;
    population.learner->for_each_classifier([&](std::uint32_t, const auto& c) {
      if (!offender) {
        if (std::string found = rule_bound_problem(c, max_prediction); !found.empty()) {
          offender = index;
          problem = std::move(found);
        }
      }
      ++index;
    });
  }
  if (offender) {
    if (!print_line(
            {{"file", path}, {"ok", false}, {"classifier", *offender}, {"problem", problem}}))
      return stdout_failed();
    return {kExitFailure, path + ": classifier " + std::to_string(*offender) + ": " + problem};
  }
  if (!print_line({{"file", path},
                   {"ok", true},
                   {"macro_classifiers", population.result.macro_classifiers},
                   {"micro_classifiers", population.result.micro_classifiers},
                   {"max_prediction", max_prediction}})) {
    return stdout_failed();
  }
  return {};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"swarm_pop: inspect and check a saved XCS population (swarm_sim, firmware_app)"};
  app.require_subcommand(1);
  app.footer(
      "Exit codes: 0 done (check: within the bounds); 1 check found an offending classifier;\n"
      "2 bad usage, or an unreadable or corrupt file, or no population of the navigator.");
  std::string path;
  auto* dump_cmd = app.add_subcommand("dump", "one JSON line per macro-classifier, then a summary");
  dump_cmd->add_option("FILE", path, "population file")->required();
  double max_prediction = 1.0e6;
  auto* check_cmd = app.add_subcommand(
      "check", "exit 0 if every classifier meets the bounds a received rule must meet");
  check_cmd->add_option("FILE", path, "population file")->required();
  check_cmd
      ->add_option("--max-prediction", max_prediction,
                   "bound on |prediction| and on the prediction error (RuleLimits)")
      ->check([](const std::string& text) {
        const double x = std::strtod(text.c_str(), nullptr);
        return std::isfinite(x) && x > 0.0 ? std::string()
                                           : std::string("must be a positive finite number");
      })
      ->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitSuccess : kExitBadInput;
  }
  Outcome outcome;
  try {
    outcome = *dump_cmd ? dump(path) : check(path, max_prediction);
  } catch (const std::exception& e) {  // out of memory, or a JSON error: none is expected
    outcome = {kExitFailure, e.what()};
  }
  if (!outcome.error.empty())
    std::fprintf(stderr, "swarm_pop: %s\n", outcome.error.c_str());
  return outcome.exit_code;
}
