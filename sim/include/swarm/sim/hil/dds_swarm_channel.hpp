// The simulated swarm's channel over Fast DDS (swarm_sim --transport dds):
// every simulated robot gets its own transport::SwarmNode (participant,
// topics, communication thread), so that its rules and arrival estimates
// travel over DDS exactly as between robots. Delivery is asynchronous: a
// rule published at one decision reaches the others a few milliseconds of
// wall-clock time later, which in a simulation faster than real time is
// some simulated steps later; results agree with the in-process board in
// expectation, not sample by sample (the run is not bit-reproducible).
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "swarm/sim/swarm_channel.hpp"
#include "swarm/transport/swarm_node.hpp"
#include "swarm/transport/swarm_node_link.hpp"

namespace swarm::sim {

struct DdsChannelSettings {
  std::uint32_t domain_id = 0;
  std::string partition;  // the swarm's name; unique per simulated swarm
  std::string profiles_file;
  std::string participant_profile = "swarm.participant.loopback";
  std::chrono::milliseconds discovery_timeout{10'000};
};

class DdsSwarmChannel final : public SwarmChannel {
 public:
  struct CreateResult {
    std::unique_ptr<DdsSwarmChannel> channel;
    std::string error;
    explicit operator bool() const noexcept { return channel != nullptr; }
  };

  // One node per robot 0..robots-1 (DDS robot ids 1..robots); returns once
  // every node sees every other as a member, or fails after the timeout.
  static CreateResult create(std::size_t robots, const DdsChannelSettings& settings);

  void publish(std::uint32_t origin, std::span<const Record> rules) noexcept override;
  std::size_t read(std::uint32_t reader, std::uint64_t& cursor,
                   std::span<Record> out) noexcept override;
  void publish_estimate(const core::ArrivalEstimate& estimate) noexcept override;
  void clear_estimates() noexcept override;
  void hear_estimates(std::uint32_t listener_robot,
                      core::SwarmFeasibility& listener) noexcept override;

  // Totals over the robots' nodes (rules published, received, rejected, dropped).
  [[nodiscard]] transport::SwarmNodeCounters counters() const noexcept;

 private:
  static constexpr std::size_t kMaxRobots = core::SwarmFeasibility::kMaxRobots;
  struct Robot {
    std::unique_ptr<transport::SwarmNode> node;
    // The robot's side of the swarm, on the simulation's shared clock.
    std::unique_ptr<transport::SwarmNodeLink<Record>> link;
  };
  DdsSwarmChannel() = default;
  std::vector<Robot> robots_;
};

}  // namespace swarm::sim
