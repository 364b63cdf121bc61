// Replaces the C allocator in the test executable (symbol interposition: the executable's
// definitions win over libc's for every shared library too) and forwards to glibc's own entry
// points. The counters are thread-local and counting is off by default, so the rest of the
// program is unaffected. No interposer under a sanitizer (clang marks it with __has_feature,
// GCC with __SANITIZE_*__).
#include "support/allocation_counter.hpp"

#include <cstddef>

#if defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
#define PSMC_TEST_SANITIZED 1
#endif
#endif
#if !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__) && !defined(PSMC_TEST_SANITIZED) && \
    defined(__GLIBC__)
#define PSMC_TEST_COUNTS_MALLOC 1
#endif

namespace {
thread_local bool counting = false;
thread_local psmc::test::HeapCalls calls;
}  // namespace

#ifdef PSMC_TEST_COUNTS_MALLOC
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t n, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);
void __libc_free(void* p);
}

namespace {
inline void count_allocation() {
  if (counting) ++calls.allocations;
}
}  // namespace

extern "C" {
void* malloc(std::size_t size) {
  count_allocation();
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  count_allocation();
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) {
  count_allocation();
  return __libc_realloc(p, size);
}
void* memalign(std::size_t alignment, std::size_t size) {
  count_allocation();
  return __libc_memalign(alignment, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) {
  count_allocation();
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) {
  count_allocation();
  // a power of two and a multiple of sizeof(void*), else EINVAL
  if (alignment % sizeof(void*) != 0 || (alignment & (alignment - 1)) != 0) return 22;
  void* p = __libc_memalign(alignment, size);
  if (!p && size != 0) return 12;  // ENOMEM
  *out = p;
  return 0;
}
void free(void* p) {
  if (counting && p) ++calls.frees;
  __libc_free(p);
}
}
#endif

namespace psmc::test {

bool heap_calls_counted() {
#ifdef PSMC_TEST_COUNTS_MALLOC
  return true;
#else
  return false;
#endif
}

void start_counting_heap_calls() {
  calls = {};
  counting = true;
}

HeapCalls stop_counting_heap_calls() {
  counting = false;
  return calls;
}

}  // namespace psmc::test
