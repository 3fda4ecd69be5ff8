// Counting replacements of the global operator new and delete, for tests
// that prove code allocates nothing. Linked (as an object library) only into
// the test executables that use swarm::testing::heap_operations().
#include "allocation_counter.hpp"

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

namespace {

std::atomic<long> heap_operations_total{0};
// The same count for the calling thread alone (a control loop that shares
// its process with threads that do allocate, such as DDS's).
thread_local long heap_operations_of_thread = 0;

void* counted_allocation(std::size_t size, std::size_t alignment) {
  heap_operations_total.fetch_add(1, std::memory_order_relaxed);
  ++heap_operations_of_thread;
  if (size == 0)
    size = 1;
  void* p = alignment <= alignof(std::max_align_t)
                ? std::malloc(size)
                : std::aligned_alloc(alignment, (size + alignment - 1) / alignment * alignment);
  if (p == nullptr)
    throw std::bad_alloc();
  return p;
}

void counted_free(void* p) noexcept {
  if (p == nullptr)
    return;
  heap_operations_total.fetch_add(1, std::memory_order_relaxed);
  ++heap_operations_of_thread;
  std::free(p);
}

}  // namespace

void* operator new(std::size_t size) {
  return counted_allocation(size, 0);
}
void* operator new[](std::size_t size) {
  return counted_allocation(size, 0);
}
void* operator new(std::size_t size, std::align_val_t a) {
  return counted_allocation(size, static_cast<std::size_t>(a));
}
void* operator new[](std::size_t size, std::align_val_t a) {
  return counted_allocation(size, static_cast<std::size_t>(a));
}
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  try {
    return counted_allocation(size, 0);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  try {
    return counted_allocation(size, 0);
  } catch (...) {
    return nullptr;
  }
}
void operator delete(void* p) noexcept {
  counted_free(p);
}
void operator delete[](void* p) noexcept {
  counted_free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  counted_free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  counted_free(p);
}
void operator delete(void* p, std::align_val_t) noexcept {
  counted_free(p);
}
void operator delete[](void* p, std::align_val_t) noexcept {
  counted_free(p);
}
void operator delete(void* p, std::size_t, std::align_val_t) noexcept {
  counted_free(p);
}
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept {
  counted_free(p);
}

long swarm::testing::heap_operations() noexcept {
  return heap_operations_total.load(std::memory_order_relaxed);
}

long swarm::testing::heap_operations_on_this_thread() noexcept {
  return heap_operations_of_thread;
}
