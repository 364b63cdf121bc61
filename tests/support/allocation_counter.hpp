#pragma once
// A real allocation counter for the allocation-free claims (the controllers' reset and update,
// the dynamics' hot path): the test binary replaces malloc, calloc, realloc, free and the
// aligned allocators (glibc's __libc_* underneath, tests/support/allocation_counter.cpp), so
// every heap call of the thread is seen — Eigen's, those of operator new (std::string,
// std::function, std::vector) and direct ones. Not under a sanitizer, which owns malloc: there
// heap_calls_counted() is false and the counts stay zero.
namespace psmc::test {

/// Heap calls of the calling thread while counting.
struct HeapCalls {
  long allocations = 0;  ///< malloc, calloc, realloc, memalign, aligned_alloc, posix_memalign
  long frees = 0;        ///< free of a non-null pointer
  long total() const { return allocations + frees; }
};

/// True when this build counts heap calls (no sanitizer).
bool heap_calls_counted();
/// Starts counting on this thread (from zero).
void start_counting_heap_calls();
/// Stops counting on this thread and returns what was counted since the start.
HeapCalls stop_counting_heap_calls();

}  // namespace psmc::test
