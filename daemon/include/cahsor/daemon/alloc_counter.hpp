#pragma once
// Heap-allocation accounting. daemon/src/core/alloc_counter.cpp replaces the global operator
// new/delete of any binary that links it (cahsord and the tests) with versions that count
// allocations per thread (a thread_local counter, no lock, no cost worth measuring). A hot thread
// reads its own count once start-up is done and reports the allocations since then in telemetry
// (thread_stat_t.allocations); the tests assert zero after start-up. malloc() called directly is
// not counted: the daemon's code never calls it.

#include <cstdint>

namespace cahsor::daemon {

// Allocations (operator new of any form) made by the calling thread since it started.
std::uint64_t thread_allocations() noexcept;

}  // namespace cahsor::daemon
