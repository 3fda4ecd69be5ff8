#include "swarm/sim/controller_catalogue.hpp"

#include <algorithm>
#include <array>
#include <cstdio>
#include <optional>
#include <vector>

#include "swarm/core/map_codec.hpp"
#include "swarm/core/population_codec.hpp"
#include "swarm/core/random.hpp"
#include "swarm/sim/baselines.hpp"
#include "swarm/sim/learning_controllers.hpp"

namespace swarm::sim {
namespace {

// The benchmark's trivial controller: full speed ahead, turn left on the
// spot while the front reading is short.
class WanderController final : public RobotController {
 public:
  void start_episode(const Observation&) override {}
  MotionCommand decide(const Observation& o) override {
    const double front = o.scan.rays > 0 ? o.scan.distance[0] : 1e9;
    if (front < 0.5)
      return {0.0, 2.0};
    return {0.5, 0.0};
  }
};

constexpr std::array kKinds{
    ControllerKind{"apf",
                   "artificial potential field: attraction to the goal, repulsion from range "
                   "readings (deterministic; alias potential_field)",
                   false},
    ControllerKind{"bug2", "Bug2 goal seeker with wall following (deterministic)", false},
    ControllerKind{"wander", "full speed ahead, turn left while blocked (benchmark load)", false},
    ControllerKind{"xcsgd", "XCS-GD navigator (core/learning_navigator.hpp), learns online", true,
                   true, true},
    ControllerKind{"xcs", "the same navigator without the gradient (plain XCS)", true, true, true},
    ControllerKind{"lcs",
                   "the paper's strength-based LCS with GA (bids, taxes, bucket brigade) on the "
                   "same encoding, actions, reward and shield",
                   true},
    ControllerKind{"qlearn",
                   "tabular Q-learning on the same encoding, actions, reward and shield (the "
                   "paper's traditional reinforcement learning)",
                   true},
};

}  // namespace

std::span<const ControllerKind> controller_kinds() noexcept {
  return kKinds;
}

const ControllerKind* find_controller_kind(std::string_view name) noexcept {
  if (name == "potential_field")
    name = "apf";
  const auto it = std::find_if(kKinds.begin(), kKinds.end(),
                               [name](const ControllerKind& k) { return k.name == name; });
  return it == kKinds.end() ? nullptr : &*it;
}

std::unique_ptr<RobotController> make_controller(std::string_view name, std::uint64_t seed,
                                                 std::size_t robot,
                                                 const ControllerContext& context) {
  LearningControllerOptions options;
  options.seed = core::splitmix64_mix(core::splitmix64_mix(seed) ^ robot);
  options.robot = static_cast<std::uint32_t>(robot);
  options.evaluation = context.evaluation;
  options.board = context.board;
  options.share_rules = context.share_rules;
  options.map_guidance = context.map_guidance;
  options.commit_motion = context.commit_motion;
  options.stall_recovery = context.stall_recovery;
  options.predict_movers = context.predict_movers;
  options.crossing_gate = context.crossing_gate;
  options.initial_map = context.initial_map;
  if (name == "xcsgd" || name == "xcs") {
    options.gradient_descent = name == "xcsgd";
    options.initial_population = context.initial_population;
    return std::make_unique<XcsNavigationController>(options);
  }
  if (name == "lcs")
    return std::make_unique<StrengthLcsNavigationController>(options);
  if (name == "qlearn")
    return std::make_unique<QLearningNavigationController>(options);
  if (name == "apf" || name == "potential_field")
    return std::make_unique<PotentialFieldController>();
  if (name == "bug2")
    return std::make_unique<Bug2Controller>();
  if (name == "wander")
    return std::make_unique<WanderController>();
  return nullptr;
}

std::string check_population_for(std::string_view controller, std::span<const std::uint8_t> bytes) {
  const ControllerKind* kind = find_controller_kind(controller);
  if (kind == nullptr || !kind->learns)
    return "controller '" + std::string(controller) + "' does not learn: nothing to load";
  if (!kind->saves_population)
    return "controller '" + std::string(controller) +
           "' has no population file format (only xcsgd and xcs save and load)";
  auto probe = std::make_unique<XcsNavigationController::Navigator::Learner>(
      XcsNavigationController::Navigator::completed(core::default_navigator_settings()).xcs);
  return core::load_population(*probe, bytes).error;
}

std::string read_saved_map(std::span<const std::uint8_t> bytes, core::KeptMap<>& kept) {
  // The learning controllers' guidance settings are the defaults (their
  // `enabled` aside), so a map read here restores in every one of them.
  return core::read_map(kept, bytes, core::default_navigator_settings().guidance).error;
}

std::string saved_map_misfit(const core::KeptMap<>& kept, double radius, Vec2 start, Vec2 goal) {
  const core::GuidanceSettings settings = core::default_navigator_settings().guidance;
  if (kept.serves(start.x, start.y, radius, settings) &&
      kept.serves(goal.x, goal.y, radius, settings))
    return {};
  char text[200];
  if (!kept.laid)
    return "the map holds nothing (it was never laid out)";
  if (radius != kept.robot_radius) {
    std::snprintf(text, sizeof text,
                  "the map is for a robot of radius %.3f m, this one's is %.3f m",
                  kept.robot_radius, radius);
    return text;
  }
  const bool start_fits = kept.serves(start.x, start.y, radius, settings);
  const Vec2 off = start_fits ? goal : start;
  const double margin = 0.5 * settings.margin;
  const double side = kept.cell_size * static_cast<double>(core::KeptMap<>::kSide);
  std::snprintf(text, sizeof text,
                "the robot's %s (%.2f, %.2f) is not on the map: it covers x %.2f..%.2f m and "
                "y %.2f..%.2f m less %.2f m at the edges",
                start_fits ? "goal" : "start", off.x, off.y, kept.origin_x, kept.origin_x + side,
                kept.origin_y, kept.origin_y + side, margin);
  return text;
}

namespace {
// `visit(c)` when `controller` is one of the learning kinds (c: it as its
// own type); `otherwise` for the other kinds.
template <class Result, class Visit>
Result visit_learning(RobotController& controller, Visit visit, Result otherwise) {
  if (auto* c = dynamic_cast<XcsNavigationController*>(&controller))
    return visit(*c);
  if (auto* c = dynamic_cast<StrengthLcsNavigationController*>(&controller))
    return visit(*c);
  if (auto* c = dynamic_cast<QLearningNavigationController*>(&controller))
    return visit(*c);
  return otherwise;
}
}  // namespace

NavigatorCounts navigator_counts_of(RobotController& controller) {
  return visit_learning(
      controller,
      [](auto& learning) {
        NavigatorCounts counts;
        counts.decisions = learning.decisions();
        if (const auto* navigator = learning.navigator(); navigator != nullptr) {
          counts.committed_motions = navigator->committed_motions();
          counts.stall_recoveries = navigator->stall_recoveries();
          counts.gated_decisions = navigator->gated_decisions();
        }
        return counts;
      },
      NavigatorCounts{});
}

std::vector<std::uint8_t> map_of(RobotController& controller) {
  return visit_learning(
      controller,
      [](auto& learning) {
        const auto* navigator = learning.navigator();
        if (navigator == nullptr || !navigator->guidance_map().laid())
          return std::vector<std::uint8_t>{};
        return core::save_map(navigator->guidance_map());
      },
      std::vector<std::uint8_t>{});
}

std::vector<std::uint8_t> population_of(RobotController& controller) {
  auto* learning = dynamic_cast<XcsNavigationController*>(&controller);
  if (learning == nullptr || learning->navigator() == nullptr)
    return {};
  return core::save_population(learning->navigator()->learner());
}

}  // namespace swarm::sim
