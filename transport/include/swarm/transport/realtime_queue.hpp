// A bounded single-producer/single-consumer queue between the control loop
// and the communication thread (moodycamel::ReaderWriterQueue, Debian's
// libreaderwriterqueue-dev). Its storage is allocated once, at construction;
// try_push and try_pop never allocate, never block, never throw; a push to a
// full queue drops the item and counts it; the deepest the queue has been
// (peak) is kept, to size it from a run.
#pragma once

#include <readerwriterqueue/readerwriterqueue.h>

#include <atomic>
#include <cstddef>
#include <cstdint>

namespace swarm::transport {

template <typename T>
class RealtimeQueue {
 public:
  explicit RealtimeQueue(std::size_t capacity) : queue_(capacity), capacity_(capacity) {}

  // Producer side. False (and counted) when the queue is full.
  bool try_push(const T& item) noexcept {
    // try_enqueue never allocates (enqueue would grow the queue).
    const std::size_t before = size();
    if (before >= capacity_ || !queue_.try_enqueue(item)) {
      dropped_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    // Only the producer writes the peak: a plain load and store.
    if (before + 1 > peak_.load(std::memory_order_relaxed))
      peak_.store(before + 1, std::memory_order_relaxed);
    return true;
  }
  // Consumer side. False when empty.
  bool try_pop(T& item) noexcept { return queue_.try_dequeue(item); }

  [[nodiscard]] std::size_t size() const noexcept { return queue_.size_approx(); }
  [[nodiscard]] std::size_t capacity() const noexcept { return capacity_; }
  [[nodiscard]] std::uint64_t dropped() const noexcept {
    return dropped_.load(std::memory_order_relaxed);
  }
  // The most items it held after a push (an upper bound: the consumer may
  // have taken some while the push went in); never above the capacity.
  [[nodiscard]] std::size_t peak() const noexcept { return peak_.load(std::memory_order_relaxed); }

 private:
  moodycamel::ReaderWriterQueue<T> queue_;
  std::size_t capacity_;
  std::atomic<std::uint64_t> dropped_{0};
  std::atomic<std::size_t> peak_{0};
};

}  // namespace swarm::transport
