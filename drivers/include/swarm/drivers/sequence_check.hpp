// Sequence-number check for one stream of frames (one range sensor, the
// motor command stream, one node's heartbeat, the SYNC tick): drops repeated
// and out-of-order frames, counts the frames lost in gaps, and survives a
// sender's reboot. Allocation-free, noexcept, no clock.
//
// Rules, in modular arithmetic over the sequence width (u8: 256, u32: 2^32):
//   - the first frame is accepted;
//   - the same number as the last accepted one -> kRepeatedSequence;
//   - a forward distance from the last accepted one of half the range or more
//     (the number is "older") -> kStaleSequence;
//   - else accepted; a forward distance d > 1 counts d - 1 missed frames.
//   - Reboot: after kResyncAfterRejections consecutive rejections, the next
//     frame whose number differs from the last accepted one is accepted as a
//     fresh start (counted in `resyncs`, no missed frames). A sender stuck on
//     one number is never accepted again; its stream goes stale instead.
// A rejected frame changes nothing but the rejection counters.
#pragma once

#include <concepts>
#include <cstdint>
#include <limits>

#include "swarm/drivers/decode_error.hpp"

namespace swarm::drivers {

// Consecutive rejections after which a stream is taken to have restarted.
inline constexpr std::uint32_t kResyncAfterRejections = 3;

struct SequenceCounters {
  std::uint64_t accepted = 0;  // including the first frame and resyncs
  std::uint64_t missed = 0;    // frames skipped over by forward gaps
  std::uint64_t repeated = 0;  // rejected with kRepeatedSequence
  std::uint64_t stale = 0;     // rejected with kStaleSequence
  std::uint64_t resyncs = 0;   // fresh starts after kResyncAfterRejections rejections
  std::uint32_t consecutive_rejections = 0;
  friend bool operator==(const SequenceCounters&, const SequenceCounters&) = default;
};

template <std::unsigned_integral Sequence>
requires(!std::same_as<Sequence, bool> &&
         sizeof(Sequence) <= sizeof(std::uint32_t)) class SequenceCheck {
 public:
  // Forward distances at or above this are "older" than the last accepted number.
  static constexpr Sequence kHalfRange =
      static_cast<Sequence>(std::numeric_limits<Sequence>::max() / 2U + 1U);

  // Checks `sequence` against the last accepted number. Returns kNone (and
  // takes it as the new last number), kRepeatedSequence or kStaleSequence.
  DecodeError check(Sequence sequence) noexcept {
    if (!has_last_) {
      accept(sequence, 0);
      return DecodeError::kNone;
    }
    const auto forward = static_cast<Sequence>(sequence - last_);
    const DecodeError verdict = forward == 0            ? DecodeError::kRepeatedSequence
                                : forward >= kHalfRange ? DecodeError::kStaleSequence
                                                        : DecodeError::kNone;
    if (verdict == DecodeError::kNone) {
      accept(sequence, static_cast<std::uint64_t>(forward) - 1U);
      return verdict;
    }
    if (verdict == DecodeError::kStaleSequence &&
        counters_.consecutive_rejections >= kResyncAfterRejections) {
      ++counters_.resyncs;
      accept(sequence, 0);
      return DecodeError::kNone;
    }
    ++counters_.consecutive_rejections;
    ++(verdict == DecodeError::kRepeatedSequence ? counters_.repeated : counters_.stale);
    return verdict;
  }

  // Forgets the last number (the next frame is accepted); keeps the counters.
  void restart() noexcept {
    has_last_ = false;
    counters_.consecutive_rejections = 0;
  }

  [[nodiscard]] bool has_last() const noexcept { return has_last_; }
  // The last accepted number; meaningful only when has_last().
  [[nodiscard]] Sequence last() const noexcept { return last_; }
  [[nodiscard]] const SequenceCounters& counters() const noexcept { return counters_; }

 private:
  void accept(Sequence sequence, std::uint64_t missed) noexcept {
    has_last_ = true;
    last_ = sequence;
    ++counters_.accepted;
    counters_.missed += missed;
    counters_.consecutive_rejections = 0;
  }

  Sequence last_ = 0;
  bool has_last_ = false;
  SequenceCounters counters_{};
};

}  // namespace swarm::drivers
