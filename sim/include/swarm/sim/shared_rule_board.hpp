// The public rule set of one simulated swarm, in process: a bounded ring of
// the rules the robots publish, read by each robot from its own cursor, and
// the latest arrival estimate (eq. 13) each robot published, from which
// every robot elects the leader and computes P_system (eq. 14). It stands
// where the robots' DDS topics swarm/rules and swarm/leader stand on
// hardware (the same RuleSharer and SwarmFeasibility work on both). One
// board per swarm (per seed of a run); not thread-safe, a swarm runs in one
// thread. Swarm-wide, as one DDS domain: --comm-range does not limit it.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "swarm/core/leader_estimate.hpp"
#include "swarm/core/learning_navigator.hpp"
#include "swarm/sim/swarm_channel.hpp"

namespace swarm::sim {

class SharedRuleBoard final : public SwarmChannel {
 public:
  static constexpr std::size_t kCapacity = 1024;

  void publish(std::uint32_t origin, std::span<const Record> rules) noexcept override {
    for (const Record& r : rules) {
      Entry& e = ring_[next_ % kCapacity];
      e.origin = origin;
      e.rule = r;
      ++next_;
    }
  }

  // The rules others published since `cursor` (oldest first, those still in
  // the ring), up to out.size(); advances the cursor past what it returned
  // or skipped. Returns how many it wrote.
  std::size_t read(std::uint32_t reader, std::uint64_t& cursor,
                   std::span<Record> out) noexcept override {
    if (next_ > kCapacity && cursor < next_ - kCapacity)
      cursor = next_ - kCapacity;  // overwritten ones are lost
    std::size_t written = 0;
    while (cursor < next_ && written < out.size()) {
      const Entry& e = ring_[cursor % kCapacity];
      ++cursor;
      if (e.origin != reader)
        out[written++] = e.rule;
    }
    return written;
  }

  std::uint64_t published() const noexcept { return next_; }

  // A robot's own arrival estimate (its latest replaces the previous);
  // robots >= kMaxEstimates are ignored.
  static constexpr std::size_t kMaxEstimates = core::SwarmFeasibility::kMaxRobots;
  void publish_estimate(const core::ArrivalEstimate& estimate) noexcept override {
    if (estimate.robot >= kMaxEstimates)
      return;
    estimates_[estimate.robot] = estimate;
    estimate_known_[estimate.robot] = true;
    estimate_count_ = std::max<std::size_t>(estimate_count_, estimate.robot + 1);
  }
  // A new episode: the estimates of the last one are gone.
  void clear_estimates() noexcept override {
    estimate_known_ = {};
    estimate_count_ = 0;
  }
  // Lets `listener` hear every estimate published so far (a robot's own
  // included), stamped with the time it was published.
  void hear_estimates(std::uint32_t /*listener_robot*/,
                      core::SwarmFeasibility& listener) noexcept override {
    for (std::size_t i = 0; i < estimate_count_; ++i) {
      if (estimate_known_[i])
        listener.hear(estimates_[i]);
    }
  }

 private:
  struct Entry {
    std::uint32_t origin = 0;
    Record rule;
  };
  std::array<Entry, kCapacity> ring_{};
  std::uint64_t next_ = 0;
  std::array<core::ArrivalEstimate, kMaxEstimates> estimates_{};
  std::array<bool, kMaxEstimates> estimate_known_{};
  std::size_t estimate_count_ = 0;
};

}  // namespace swarm::sim
