// Heap-operation counting for allocation-free tests: every call of the
// global operator new or delete (all forms) in this process counts one.
#pragma once

namespace swarm::testing {

// Allocations plus frees through operator new/delete since start-up.
long heap_operations() noexcept;

// The same, counting only the calls made by the calling thread.
long heap_operations_on_this_thread() noexcept;

}  // namespace swarm::testing
