// A copy of a learner's population that the control thread fills without
// allocating and the main thread serializes with core::save_population (and
// saves with population_store.hpp), so that no file I/O and no allocation
// happen in the control loop. The snapshot has the reading side of the
// learner's interface that save_population uses, and serializes to the very
// bytes the learner would.
//
// It is large (kCapacity records): create it once at start-up (for example
// with std::make_unique). Handing it between the threads (who may read it
// when) is the caller's: capture() and a reader must not run at once.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <utility>

namespace swarm::firmware_app {

template <class Learner>
class PopulationSnapshot {
 public:
  // One macroclassifier as plain values (core::ClassifierRecord for XCS).
  using Record = typename Learner::Init;
  using Condition = typename Learner::Condition;
  using Parameters = std::remove_cvref_t<decltype(std::declval<const Learner&>().parameters())>;
  static constexpr std::size_t kCapacity = Learner::kCapacity;
  static constexpr int kPolicySize = Learner::kPolicySize;

  // capture() copies the parameters on the control thread: a type that
  // owned memory (a std::string, a vector) would allocate there.
  static_assert(std::is_trivially_copyable_v<Parameters>,
                "the learner's parameters must copy without allocating");
  // Record (core::ClassifierRecord) holds fixed arrays and numbers only, so
  // copying it does not allocate either (its condition type has a
  // user-written copy, so it is not formally trivially copyable).

  // Copies every live macroclassifier of `learner` (deleted slots not yet
  // compacted are skipped, as save_population skips them), its parameters
  // and its time. The previous content is replaced. No allocation.
  void capture(const Learner& learner) noexcept {
    count_ = 0;
    learner.for_each_classifier([this](std::uint32_t slot, const auto& record) {
      // A learner never has more live classifiers than kCapacity slots;
      // the check keeps a broken learner from writing past the array.
      if (count_ < kCapacity) {
        records_[count_] = record;
        slots_[count_] = slot;
        ++count_;
      }
    });
    parameters_ = learner.parameters();
    time_ = learner.time();
  }

  // Empties the snapshot (as if a learner without classifiers was captured,
  // parameters and time kept).
  void clear() noexcept { count_ = 0; }

  // ---- What core::save_population reads ----------------------------------

  const Parameters& parameters() const noexcept { return parameters_; }
  std::uint64_t time() const noexcept { return time_; }
  // Calls f(slot, record) for every captured classifier, in the learner's
  // slot order; `slot` is the classifier's slot in the learner at capture.
  template <class F>
  void for_each_classifier(F&& f) const {
    for (std::size_t i = 0; i < count_; ++i)
      f(slots_[i], records_[i]);
  }

  // ---- Introspection -----------------------------------------------------

  std::size_t size() const noexcept { return count_; }
  bool empty() const noexcept { return count_ == 0; }
  // Precondition: i < size().
  const Record& record(std::size_t i) const noexcept { return records_[i]; }

 private:
  std::array<Record, kCapacity> records_{};
  std::array<std::uint32_t, kCapacity> slots_{};
  std::size_t count_ = 0;
  Parameters parameters_{};
  std::uint64_t time_ = 0;
};

}  // namespace swarm::firmware_app
