// The robot's learning navigator: a learner over the encoding of
// navigation_encoding.hpp, learning online and multistep while the robot
// drives. One decision: reward the previous decision from what the robot
// sees now, then encode, decide and return the motion command. Fixed memory,
// allocation-free after construction.
//
// The learner is a template parameter so that the paper's comparison runs
// every method on the same encoding, actions, reward and safety shield:
//   XcsNavigator            XCS-GD, or plain XCS (xcs.gradient_descent off)
//   StrengthLcsNavigator    the paper's strength-based LCS with GA
//   QLearningNavigator      tabular Q-learning ("traditional RL")
// The paper's eq. (16) GA gate applies to the learners with a GA gate (XCS).
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <type_traits>

#include "swarm/core/crossing_gate.hpp"
#include "swarm/core/guidance_map.hpp"
#include "swarm/core/mover_tracker.hpp"
#include "swarm/core/navigation_encoding.hpp"
#include "swarm/core/scan_motion.hpp"
#include "swarm/core/strength_lcs.hpp"
#include "swarm/core/swarm_fitness.hpp"
#include "swarm/core/tabular_q.hpp"
#include "swarm/core/xcs.hpp"

namespace swarm::core {

struct NavigatorSettings {
  // The learner's parameters (the one of the navigator's learner is used);
  // condition_length and number_of_actions are set by the navigator.
  XcsParameters xcs;
  StrengthLcsParameters lcs;
  TabularQParameters q;
  NavigationEncodingSettings encoding;
  NavigationRewardSettings reward;
  double max_speed = 0.5;        // m/s of the robot
  double max_turn_rate = 2.0;    // rad/s
  double decision_period = 0.5;  // s between decisions
  // Paper eq. (16) gate on the GA: (1 + fit1) * fit3 (see swarm_fitness.hpp).
  bool swarm_fitness = true;
  // epsilon-greedy exploration, annealed per episode:
  // p = max(explore_min, explore_start * explore_decay^episode).
  double explore_start = 0.3;
  double explore_min = 0.02;
  double explore_decay = 0.97;
  // Safety shield: choose only among safe_actions() (navigation_encoding.hpp).
  bool shield = true;
  // Evasion (with the shield): while a reading comes closer than the robot's
  // own motion explains (scan_motion.hpp), choose among evasive_actions().
  bool evade = true;
  ScanMotionSettings motion;
  // Movers (with the shield; off by default): the primitives that would
  // meet a tracked moving obstacle or robot within the horizon are masked
  // too (mover_tracker.hpp), and, guided, encoding bits 20 and 21 tell the
  // learner about them (navigation_encoding.hpp).
  MoverTrackerSettings movers;
  // Guided, with the movers (and their patrol model, movers.patrol): the
  // crossing gate chooses instead of the learner while the robot waits for,
  // crosses or passes beside a patroller's lane, or watches a mover that
  // crosses its way before it knows its patrol (crossing_gate.hpp). Off by
  // default; measured in the README (issue 5).
  CrossingGateSettings crossing_gate;
  // The way to the goal through the robot's own map (guidance_map.hpp;
  // its walls kept from episode to episode in the same arena) instead of
  // the goal's bearing; off: the goal's bearing and the Bug-like escape
  // memory.
  GuidanceSettings guidance;
  // Exploit mode without learning (evaluation): a motion is not reversed
  // at the next decision (a turn on the spot into the opposite turn, backing
  // off into driving forward, or back); the robot keeps the motion until
  // the learner chooses something else, the shield forbids it, or it was
  // kept commit_decisions times in a row (then the learner's choice). Two
  // neighbouring situations that prefer opposite motions would otherwise
  // hold an exploit-only robot in a limit cycle forever (left-right on the
  // spot, or back-forth; while learning, the pair's predictions fall and
  // exploration breaks it). Off: the learner's choice as it is.
  bool commit_motion = true;
  std::uint32_t commit_decisions = 2;
  // Exploit mode without learning, guided: a robot that has not come
  // `stall_progress` m nearer its goal for `stall_time` s moves towards its
  // guidance point instead of the learner's choice, with the fastest motion
  // the shield allows: ahead (sector 0) forward or slow forward, in sector
  // 1 or 7 the forward arc to that side or the turn on the spot, elsewhere
  // the turn on the spot towards it; until it makes that progress. A
  // population that learned to back off, or to drive away from the way, in
  // a situation it meets in evaluation otherwise holds an exploit-only robot
  // in a forward / back-off cycle for the rest of the episode (seen in a
  // gap between two obstacles that the way leads through and only slow
  // forward may drive; measured in the README, session 15). Off: the
  // learner's choice.
  bool stall_recovery = true;
  // The same while learning (explore mode): the learner is asked with that
  // motion alone allowed, so its action set is the motion driven. A
  // population otherwise may keep a robot turning left and right on the
  // spot before a way it does not face for the rest of a training episode
  // (seen in narrow_channel). Off: measured in sessions 16 (without the
  // crossing gate) and 22 (with it), it costs contacts (README).
  bool stall_recovery_in_training = false;
  double stall_time = 10.0;     // s
  double stall_progress = 0.1;  // m
};

// The settings the navigator works with: the defaults tuned for navigation
// (multistep XCS-GD, epsilon-greedy, tournament selection).
inline NavigatorSettings default_navigator_settings() {
  NavigatorSettings s;
  s.xcs.population_size = 4000;
  s.xcs.beta = 0.2;
  s.xcs.gamma = 0.71;
  s.xcs.epsilon0 = 10.0;
  s.xcs.alpha = 0.1;
  s.xcs.nu = 5.0;
  s.xcs.theta_ga = 25.0;
  s.xcs.p_hash = 0.6;
  s.xcs.mu = 0.04;
  s.xcs.p_initial = 500.0;
  s.xcs.selection = SelectionKind::kTournament;
  s.xcs.explore_strategy = ExploreStrategy::kEpsilonGreedy;
  s.xcs.p_explr = s.explore_start;
  s.swarm_fitness = false;  // the eq. (16) gate keeps the GA out of the niches near obstacles
  s.xcs.do_action_set_subsumption = false;
  s.xcs.integrated_fitness_selection = true;
  // The strength-based LCS: as many rules as XCS's N, the same generality
  // of the initial rules, a GA as often as XCS's theta_ga, epsilon-greedy,
  // a brigade discounted by XCS's gamma.
  s.lcs.population_size = 4000;
  s.lcs.initial_strength =
      10000.0;  // about the brigade equilibrium: untried rules stay in the running
  s.lcs.bid_coefficient = 0.1;
  s.lcs.p_hash = 0.6;
  s.lcs.ga_period = 25;
  s.lcs.mu = 0.04;
  s.lcs.epsilon_greedy = true;
  s.lcs.p_explr = s.explore_start;
  s.lcs.brigade_share = s.xcs.gamma;  // the same discounted return as XCS
  // Q-learning: XCS's discount and initial value.
  s.q.alpha = 0.2;
  s.q.gamma = s.xcs.gamma;
  s.q.initial_q = s.xcs.p_initial;
  s.q.p_explr = s.explore_start;
  return s;
}

// The crossing gate with what it builds on: the movers' patrol model, their
// readings kept out of the map, the map's lasting walls kept out of the
// tracker and the patrollers' lanes kept off them, and what is seen on a
// patroller's lane slow to settle in the map (GuidanceSettings::
// lane_settled_hits), and the unseen lanes' hold only for lanes seen in one
// of the last 2 episodes (CrossingGateSettings::unseen_recent; the movers
// themselves stay as `s` has them: the gate needs them on, validate says
// so).
inline void enable_crossing_gate(NavigatorSettings& s) noexcept {
  s.movers.patrol = true;
  s.movers.map_out = true;
  s.movers.lane_wall_clearance = 0.1;
  s.movers.wall_filter = true;
  s.guidance.lane_settled_hits = 6;
  s.crossing_gate.enabled = true;
  s.crossing_gate.unseen_recent = 2;
  s.guidance.lane_cost = 4.0;
  s.movers.adopt_episodes = 2;
}

// The parameters in `s` of a learner type.
template <class Parameters>
Parameters& learner_parameters(NavigatorSettings& s) noexcept {
  if constexpr (std::is_same_v<Parameters, XcsParameters>) {
    return s.xcs;
  } else if constexpr (std::is_same_v<Parameters, StrengthLcsParameters>) {
    return s.lcs;
  } else {
    static_assert(std::is_same_v<Parameters, TabularQParameters>, "no navigation parameters");
    return s.q;
  }
}

template <class LearnerType>
class LearningNavigator {
 public:
  using Learner = LearnerType;
  using LearnerParameters = typename Learner::Parameters;

  static NavigatorSettings completed(NavigatorSettings s) {
    auto& p = learner_parameters<LearnerParameters>(s);
    p.condition_length = kNavigationConditionBits;
    p.number_of_actions = kMotionPrimitives;
    return s;
  }
  // nullopt when the settings are usable; otherwise what is wrong.
  static std::optional<std::string> validate(const NavigatorSettings& settings) {
    NavigatorSettings s = completed(settings);
    if (!(s.max_speed > 0.0) || !(s.max_turn_rate > 0.0) || !(s.decision_period > 0.0))
      return std::string("max_speed, max_turn_rate and decision_period must be > 0");
    if (auto error = validate_guidance(s.guidance))
      return error;
    if (auto error = validate_movers(s.movers))
      return error;
    if (auto error = validate_crossing_gate(s.crossing_gate))
      return error;
    if (s.crossing_gate.enabled && !(s.movers.enabled && s.movers.patrol && s.guidance.enabled))
      return std::string(
          "crossing_gate needs movers.enabled, movers.patrol and guidance.enabled (it acts on "
          "the patrol model's lanes across the map's way)");
    return Learner::validate(learner_parameters<LearnerParameters>(s));
  }

  // Precondition: validate(settings) is nullopt. Large: use make_unique.
  explicit LearningNavigator(const NavigatorSettings& settings) noexcept
      : settings_(completed(settings)),
        learner_(learner_parameters<LearnerParameters>(settings_)) {}

  // A new episode: forget the pending decision (the population stays).
  void start_episode(const NavigationObservation& first) noexcept {
    learner_.end_trial();
    motion_.reset();
    motion_.update(first, settings_.motion);
    escape_.reset(std::hypot(first.goal_x - first.x, first.goal_y - first.y), first.time);
    if (settings_.guidance.enabled)
      map_.start_episode(first.x, first.y, first.goal_x, first.goal_y, first.robot_radius,
                         settings_.guidance);
    movers_.reset();
    if (settings_.guidance.enabled && settings_.guidance.lane_cost > 0.0 && settings_.movers.patrol)
      lay_lane_bands(first.robot_radius);
    gate_.reset();
    gate_holding_ = false;
    gate_moving_ = false;
    if (settings_.shield && settings_.movers.enabled)
      update_movers(first);
    pending_ = false;
    acted_this_episode_ = false;
    commits_in_a_row_ = 0;
    stall_best_ = std::hypot(first.goal_x - first.x, first.goal_y - first.y);
    stall_since_ = first.time;
    learner_.set_explore_probability(explore_probability());
  }

  // One decision. In explore mode the previous decision is rewarded and the
  // population learns (GA gated by eq. 16 when swarm_fitness is on, with
  // fit3 = `feasibility`); in exploit mode it only acts.
  VelocityCommand decide(const NavigationObservation& now, XcsMode mode,
                         double feasibility = 1.0) noexcept {
    // Encoded once: the reward reads the ranges and the goal, the decision
    // the input with the escape bits after this decision's update.
    std::optional<GuidancePoint> way;
    if (settings_.guidance.enabled && !now.at_goal) {
      // What comes at the robot (the evasion's detector; a second update
      // at the same time changes nothing) marks the lanes of movers.
      const std::uint32_t moving = settings_.evade ? motion_.update(now, settings_.motion) : 0U;
      std::uint32_t tracked = 0;
      std::uint32_t young = 0;
      if (settings_.shield && settings_.movers.enabled && settings_.movers.map_out) {
        update_movers(now);
        tracked = movers_.mover_rays(now, settings_.movers, settings_.movers.patrol) & ~lasting_;
        if (settings_.movers.patrol && settings_.movers.map_young)
          young = movers_.mover_rays(now, settings_.movers) & ~lasting_ & ~tracked;
      }
      map_.integrate(now, moving, tracked, young);
      way = map_.guide(now.x, now.y, now.time);
      // Guided, the escape bits are 0; the memory starts afresh should the
      // robot leave the map (then it seeks the goal's bearing).
      if (way)
        escape_.reset(std::hypot(now.goal_x - now.x, now.goal_y - now.y), now.time);
    }
    EncodedSituation situation =
        encode_situation(now, escape_, settings_.encoding, way ? &*way : nullptr);
    if (situation.distance_to_goal < stall_best_ - settings_.stall_progress) {
      stall_best_ = situation.distance_to_goal;
      stall_since_ = now.time;
    }
    if (pending_) {
      last_outcome_ =
          decision_reward(previous_, previous_pose_, situation, now, previous_escaping_,
                          previous_keep_left_, reach(), settings_.encoding, settings_.reward);
      const double fit1 = safety_fitness(situation.nearest_range, settings_.encoding.safety_radius);
      if constexpr (requires { learner_.set_ga_gate(1.0); })
        learner_.set_ga_gate(settings_.swarm_fitness ? (1.0 + fit1) * feasibility : 1.0);
      learner_.reinforce(last_outcome_.reward, last_outcome_.ends_trial);
      pending_ = false;
    }
    if (now.at_goal)
      return {};
    // Escape memory: left and right space from the side sectors.
    const auto& r = situation.sector_range;
    const bool goal_way_blocked = r[situation.goal_sector] < settings_.encoding.caution_distance;
    if (!way) {
      escape_.update(situation.distance_to_goal, now.time, goal_way_blocked, r[1] + r[2],
                     r[6] + r[7], settings_.encoding);
    }
    set_escape_bits(situation, escape_);
    const std::uint64_t allowed = allowed_actions(situation.sector_range, now);
    if (way && settings_.shield && settings_.movers.enabled) {
      // Guided, bits 20 and 21 tell the movers (navigation_encoding.hpp).
      constexpr auto forward = std::uint64_t{1} << static_cast<unsigned>(MotionPrimitive::kForward);
      situation.input.set_bit(20, (mover_masked_ & forward) != 0);
      situation.input.set_bit(
          21, movers_.nearest_mover(now.x, now.y) <= settings_.movers.near_distance);
    }
    gate_holding_ = false;
    gate_moving_ = false;
    if (way && settings_.shield && settings_.movers.enabled && settings_.crossing_gate.enabled) {
      const GateChoice gate =
          gate_.decide(now, way->x, way->y, movers_, settings_.movers,
                       gate_safe(situation.sector_range), settings_.max_speed,
                       settings_.max_turn_rate, settings_.decision_period, settings_.crossing_gate);
      if (gate.engaged) {
        // The learner is not asked: its last decision (reinforced above)
        // waits for the next one it makes to bring its max prediction, as
        // a decision does for the next (the gate's steps are not its).
        ++gated_decisions_;
        pending_ = false;
        acted_this_episode_ = true;
        commits_in_a_row_ = 0;
        gate_holding_ = gate.command.v == 0.0;  // standing or turning on the spot
        gate_moving_ = !gate_holding_;
        gate_speed_ = gate.command.v;
        return gate.command;
      }
    }
    const bool stalled =
        way && settings_.stall_recovery && now.time - stall_since_ >= settings_.stall_time;
    std::uint64_t choosable = allowed;
    if (stalled && mode == XcsMode::kExplore && settings_.stall_recovery_in_training) {
      // Learning, the learner takes the motion towards the guidance point
      // itself (its action set is that motion's, so it learns what it did).
      const int toward = toward_guidance(situation.goal_sector, *way, now, allowed);
      if (toward >= 0) {
        choosable = std::uint64_t{1} << static_cast<unsigned>(toward);
        ++stall_recoveries_;
      }
    }
    learner_.set_action_mask(choosable);
    int action = learner_.decide(situation.input, mode);
    bool committed = false;
    if (mode == XcsMode::kExploit && !learns_in_exploit() && settings_.commit_motion &&
        acted_this_episode_ && commits_in_a_row_ < settings_.commit_decisions &&
        reverses(last_action_, static_cast<MotionPrimitive>(action)) &&
        ((allowed >> static_cast<unsigned>(last_action_)) & 1U) != 0) {
      action = static_cast<int>(last_action_);
      committed = true;
      ++commits_in_a_row_;
    } else {
      commits_in_a_row_ = 0;
    }
    if (stalled && mode == XcsMode::kExploit && !learns_in_exploit()) {
      const int toward = toward_guidance(situation.goal_sector, *way, now, allowed);
      if (toward >= 0 && toward != action) {
        action = toward;
        ++stall_recoveries_;
      }
    }
    // Counted as commit_motion's only when stall recovery left its motion.
    if (committed && action == static_cast<int>(last_action_))
      ++committed_motions_;
    acted_this_episode_ = true;
    previous_ = situation;
    previous_pose_ = now;
    previous_escaping_ = escape_.escaping();
    previous_keep_left_ = escape_.keep_left();
    pending_ = mode == XcsMode::kExplore || learns_in_exploit();
    last_action_ = static_cast<MotionPrimitive>(action);
    return command_for(last_action_, settings_.max_speed, settings_.max_turn_rate);
  }

  // The episode ends for this robot: at its goal (rewarded by the last
  // decide), or at the step limit (the pending decision is dropped).
  void end_episode() noexcept {
    learner_.end_trial();
    pending_ = false;
    ++episodes_;
  }

  // Whether the primitive being held is still allowed by the safety shield
  // (and evasion) in `now`; a caller that checks this at every control step
  // and decides anew when it is not runs the shield at its control rate.
  // Feeds the scan-motion detector, so call it at every control step.
  // Always true without the shield.
  bool holds_safe_action(const NavigationObservation& now) noexcept {
    if (!settings_.shield)
      return true;
    if (gate_holding_)
      return true;
    if (gate_moving_) {  // the static shield's forward, or its back-off in reverse
      if (settings_.movers.enabled)
        update_movers(now);
      const std::uint64_t safe = gate_safe(sector_ranges(now));
      const auto primitive = static_cast<unsigned>(gate_speed_ < 0.0 ? MotionPrimitive::kBackOff
                                                   : gate_speed_ > 0.5 * settings_.max_speed
                                                       ? MotionPrimitive::kForward
                                                       : MotionPrimitive::kSlowForward);
      return ((safe >> primitive) & 1U) != 0;
    }
    const std::uint64_t allowed = allowed_actions(sector_ranges(now), now);
    return ((allowed >> static_cast<unsigned>(last_action_)) & 1U) != 0;
  }

  double explore_probability() const noexcept {
    const double p =
        settings_.explore_start * std::pow(settings_.explore_decay, static_cast<double>(episodes_));
    return p > settings_.explore_min ? p : settings_.explore_min;
  }

  Learner& learner() noexcept { return learner_; }
  const Learner& learner() const noexcept { return learner_; }
  const NavigatorSettings& settings() const noexcept { return settings_; }
  bool escaping() const noexcept { return escape_.escaping(); }
  const GuidanceMap<>& guidance_map() const noexcept { return map_; }
  // For loading a saved map (map_codec.hpp) before an episode starts.
  GuidanceMap<>& guidance_map() noexcept { return map_; }
  MotionPrimitive last_action() const noexcept { return last_action_; }
  // Decisions at which commit_motion kept a motion the learner would have
  // reversed (and stall_recovery did not move the robot otherwise).
  std::uint64_t committed_motions() const noexcept { return committed_motions_; }
  // Decisions at which stall_recovery moved the robot towards its guidance
  // point: in evaluation, instead of a different choice of the learner;
  // while learning, every decision at which it was the one motion allowed.
  std::uint64_t stall_recoveries() const noexcept { return stall_recoveries_; }
  // Decisions at which the crossing gate chose instead of the learner.
  std::uint64_t gated_decisions() const noexcept { return gated_decisions_; }
  DecisionOutcome last_outcome() const noexcept { return last_outcome_; }
  // The situation of the last decision (its nearest reading is fit1's d).
  const EncodedSituation& last_situation() const noexcept { return previous_; }

 private:
  double reach() const noexcept { return settings_.max_speed * settings_.decision_period; }
  // The map's lane bands (GuidanceSettings::lane_cost) for this episode:
  // the known lanes the crossing gate counts as patrollers' (established),
  // each the segment its patroller's centre runs on, widened by the robot's
  // and the tracker's assumed mover radius: where the robot's centre would
  // meet the patroller.
  void lay_lane_bands(double robot_radius) noexcept {
    std::array<LaneBand, GuidanceMap<>::kMaxLaneBands> bands{};
    std::size_t count = 0;
    for (const MoverTracker::KnownLane& known : movers_.known_lanes()) {
      if (count == bands.size() ||
          !CrossingGate::established(movers_, known, settings_.crossing_gate))
        continue;
      bands[count++] = {known.anchor_x + known.along_lo * known.axis_x,
                        known.anchor_y + known.along_lo * known.axis_y,
                        known.anchor_x + known.along_hi * known.axis_x,
                        known.anchor_y + known.along_hi * known.axis_y,
                        robot_radius + settings_.movers.assumed_radius};
    }
    map_.set_lanes(bands.data(), count);
  }
  // The shield's safe primitives, narrowed to the evasive ones while
  // something comes at the robot; all without the shield.
  std::uint64_t allowed_actions(const std::array<double, kNavigationSectors>& ranges,
                                const NavigationObservation& now) noexcept {
    if (!settings_.shield)
      return ~std::uint64_t{0};
    const std::uint64_t safe = safe_actions(ranges, settings_.encoding);
    const std::uint64_t evasive =
        settings_.evade ? evasive_actions(safe, motion_.update(now, settings_.motion)) : safe;
    if (!settings_.movers.enabled)
      return evasive;
    update_movers(now);
    const std::uint64_t clear =
        movers_.clear_actions(evasive, now, settings_.max_speed, settings_.max_turn_rate,
                              settings_.decision_period, settings_.movers);
    mover_masked_ = evasive & ~clear;
    return clear;
  }
  // stall_recovery's motion: towards the guidance point (in `sector` of the
  // robot), the fastest the shield allows; -1 when it allows none of them.
  static int toward_guidance(std::size_t sector, const GuidancePoint& way,
                             const NavigationObservation& now, std::uint64_t allowed) noexcept {
    using enum MotionPrimitive;
    const auto ok = [allowed](MotionPrimitive p) {
      return ((allowed >> static_cast<unsigned>(p)) & 1U) != 0;
    };
    std::array<MotionPrimitive, 2> choices{kForward, kSlowForward};
    if (sector == 1) {
      choices = {kForwardLeft, kTurnLeft};
    } else if (sector == kNavigationSectors - 1) {
      choices = {kForwardRight, kTurnRight};
    } else if (sector != 0) {
      const double bearing = wrap_to_pi(std::atan2(way.y - now.y, way.x - now.x) - now.heading);
      choices.fill(bearing >= 0.0 ? kTurnLeft : kTurnRight);
    }
    for (const MotionPrimitive p : choices) {
      if (ok(p))
        return static_cast<int>(p);
    }
    return -1;
  }
  // The static shield's primitives for the crossing gate: forward also with
  // the side sectors at half the shield distance (the gate checks the
  // straight leg against the readings itself).
  std::uint64_t gate_safe(const std::array<double, kNavigationSectors>& r) const noexcept {
    const double d = settings_.encoding.shield_distance;
    std::uint64_t safe = safe_actions(r, settings_.encoding);
    if (r[0] >= d && r[1] >= 0.5 * d && r[kNavigationSectors - 1] >= 0.5 * d)
      safe |= std::uint64_t{1} << static_cast<unsigned>(MotionPrimitive::kForward);
    return safe;
  }
  // The tracker, told which hits are of the map's lasting walls (guided,
  // movers.wall_filter). Once per time: with map_out the decision updates
  // it before the map and again in allowed_actions, and the tracker would
  // ignore the second (lasting_ is read only after the first).
  void update_movers(const NavigationObservation& now) noexcept {
    if (movers_.updated_at(now.time))
      return;
    lasting_ =
        settings_.guidance.enabled && settings_.movers.wall_filter ? map_.lasting_rays(now) : 0U;
    movers_.update(now, settings_.movers, lasting_);
    const double clearance = settings_.movers.lane_wall_clearance;
    if (settings_.guidance.enabled && settings_.movers.patrol && clearance > 0.0) {
      movers_.keep_lanes_off(
          [this, clearance](double x, double y) { return map_.lasting_within(x, y, clearance); },
          0.5 * map_.cell_size(), settings_.movers);
    }
  }
  static bool reverses(MotionPrimitive before, MotionPrimitive now) noexcept {
    using enum MotionPrimitive;
    const auto forward = [](MotionPrimitive p) {
      return p == kForward || p == kForwardLeft || p == kForwardRight || p == kSlowForward;
    };
    return (before == kTurnLeft && now == kTurnRight) ||
           (before == kTurnRight && now == kTurnLeft) || (before == kBackOff && forward(now)) ||
           (forward(before) && now == kBackOff);
  }
  bool learns_in_exploit() const noexcept {
    if constexpr (std::is_same_v<LearnerParameters, XcsParameters>)
      return settings_.xcs.learn_in_exploit;
    return false;
  }

  NavigatorSettings settings_;
  Learner learner_;
  EscapeMemory escape_;
  GuidanceMap<> map_;
  ScanMotionDetector motion_;
  MoverTracker movers_;
  CrossingGate gate_;
  bool gate_holding_ = false;  // the gate holds the robot still or turns it on the spot
  bool gate_moving_ = false;   // the gate chose the motion being held
  double gate_speed_ = 0.0;    // m/s of it
  std::uint64_t gated_decisions_ = 0;
  std::uint32_t lasting_ = 0;       // the rays on lasting walls at the last tracker update
  std::uint64_t mover_masked_ = 0;  // the primitives the movers masked at the last check
  EncodedSituation previous_{};
  NavigationObservation previous_pose_{};
  bool previous_escaping_ = false;
  bool previous_keep_left_ = false;
  bool pending_ = false;
  MotionPrimitive last_action_ = MotionPrimitive::kForward;
  bool acted_this_episode_ = false;
  std::uint32_t commits_in_a_row_ = 0;
  std::uint64_t committed_motions_ = 0;
  double stall_best_ = 0.0;   // m: the nearest the robot came to its goal this episode
  double stall_since_ = 0.0;  // s: when it last came stall_progress nearer
  std::uint64_t stall_recoveries_ = 0;
  DecisionOutcome last_outcome_{};
  std::size_t episodes_ = 0;
};

template <std::size_t Capacity = 4096>
using XcsNavigator = LearningNavigator<TernaryXcs<1, Capacity>>;
template <std::size_t Capacity = 4096>
using StrengthLcsNavigator = LearningNavigator<StrengthLcs<1, Capacity>>;
template <std::size_t TableCapacity = 16384>
using QLearningNavigator = LearningNavigator<TabularQLearner<TableCapacity>>;

}  // namespace swarm::core
