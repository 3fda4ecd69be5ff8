// The public rule set of one simulated swarm, in process: a bounded ring of
// the rules the robots publish, read by each robot from its own cursor. It
// stands where the robots' DDS topic swarm/rules stands on hardware (the
// same RuleSharer picks and takes the rules on both). One board per swarm
// (per seed of a run); not thread-safe, a swarm runs in one thread.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "swarm/core/xcs_navigator.hpp"

namespace swarm::sim {

class SharedRuleBoard {
 public:
  using Record = core::XcsNavigator<4096>::Learner::Init;
  static constexpr std::size_t kCapacity = 1024;

  void publish(std::uint32_t origin, std::span<const Record> rules) noexcept {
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
                   std::span<Record> out) const noexcept {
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

 private:
  struct Entry {
    std::uint32_t origin = 0;
    Record rule;
  };
  std::array<Entry, kCapacity> ring_{};
  std::uint64_t next_ = 0;
};

}  // namespace swarm::sim
