#include "swarm/sim/hil/dds_swarm_channel.hpp"

#include <thread>

#include "swarm/core/navigation_encoding.hpp"

namespace swarm::sim {

DdsSwarmChannel::CreateResult DdsSwarmChannel::create(std::size_t robots,
                                                      const DdsChannelSettings& settings) {
  CreateResult result;
  if (robots == 0 || robots > kMaxRobots) {
    result.error =
        "dds channel: 1.." + std::to_string(kMaxRobots) + " robots, got " + std::to_string(robots);
    return result;
  }
  auto channel = std::unique_ptr<DdsSwarmChannel>(new DdsSwarmChannel());
  channel->robots_.resize(robots);
  for (std::size_t i = 0; i < robots; ++i) {
    transport::SwarmNodeConfig config;
    config.robot_id = static_cast<std::uint16_t>(i + 1);
    config.domain_id = settings.domain_id;
    config.partition = settings.partition;
    config.profiles_file = settings.profiles_file;
    config.participant_profile = settings.participant_profile;
    config.rule_limits.condition_length =
        static_cast<std::uint16_t>(core::kNavigationConditionBits);
    config.rule_limits.actions = static_cast<std::uint16_t>(core::kMotionPrimitives);
    auto created = transport::SwarmNode::create(config);
    if (!created) {
      result.error = "dds channel, robot " + std::to_string(i) + ": " + created.error;
      return result;
    }
    channel->robots_[i].node = std::move(created.node);
    channel->robots_[i].link = std::make_unique<transport::SwarmNodeLink<Record>>(
        *channel->robots_[i].node, static_cast<std::uint16_t>(core::kNavigationConditionBits),
        transport::EstimateClock::kSender);
  }
  // Wait for discovery: rules published before the others match are kept
  // (transient local), but estimates of the first decisions would be lost.
  const auto deadline = std::chrono::steady_clock::now() + settings.discovery_timeout;
  for (;;) {
    bool all = true;
    for (const Robot& robot : channel->robots_)
      all = all && robot.node->members().count + 1 >= robots;
    if (all)
      break;
    if (std::chrono::steady_clock::now() > deadline) {
      result.error = "dds channel: the " + std::to_string(robots) +
                     " robots did not discover each other within " +
                     std::to_string(settings.discovery_timeout.count()) + " ms";
      return result;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  result.channel = std::move(channel);
  return result;
}

void DdsSwarmChannel::publish(std::uint32_t origin, std::span<const Record> rules) noexcept {
  if (origin < robots_.size())
    robots_[origin].link->publish_rules(rules);
}

std::size_t DdsSwarmChannel::read(std::uint32_t reader, std::uint64_t& /*cursor*/,
                                  std::span<Record> out) noexcept {
  return reader < robots_.size() ? robots_[reader].link->take_rules(out) : 0;
}

void DdsSwarmChannel::publish_estimate(const core::ArrivalEstimate& estimate) noexcept {
  if (estimate.robot >= robots_.size())
    return;
  core::SwarmEstimate sample;
  sample.stamp = estimate.heard_at;
  sample.time_to_target = estimate.time_to_target;
  sample.at_target = estimate.at_target;
  robots_[estimate.robot].link->publish_estimate(sample);
}

void DdsSwarmChannel::clear_estimates() noexcept {
  for (Robot& robot : robots_)
    robot.link->clear_estimates();
}

void DdsSwarmChannel::hear_estimates(std::uint32_t listener_robot,
                                     core::SwarmFeasibility& listener) noexcept {
  // Stamped with the sender's time: the simulation's clock, shared by every
  // robot of the run.
  if (listener_robot < robots_.size())
    robots_[listener_robot].link->hear_estimates(listener, 0.0);
}

transport::SwarmNodeCounters DdsSwarmChannel::counters() const noexcept {
  transport::SwarmNodeCounters total;
  for (const Robot& robot : robots_) {
    const auto c = robot.node->counters();
    total.rules_published += c.rules_published;
    total.rules_received += c.rules_received;
    for (std::size_t k = 0; k < total.rules_rejected.size(); ++k)
      total.rules_rejected[k] += c.rules_rejected[k];
    total.rules_dropped_incoming += c.rules_dropped_incoming;
    total.rules_dropped_outgoing += c.rules_dropped_outgoing;
    total.estimates_published += c.estimates_published;
    total.estimates_received += c.estimates_received;
  }
  return total;
}

}  // namespace swarm::sim
