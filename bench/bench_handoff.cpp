// The cost of handing work between two threads (docs/hardening.md, soak speed): one round trip between
// the benchmark thread and a worker spinning on an atomic. A plant split over two cores (the
// τ_m-independent part of an RK4 step computed while the controller runs) pays at least one
// such round trip per sample; compare it in the same run with BM_PlantSample_RK4 and
// BM_ControllerUpdate_PSMC (docs/hardening.md, soak section).
#include <benchmark/benchmark.h>

#include <atomic>
#include <thread>

namespace {

// The two flags on their own cache lines, as a real hand-off would keep them.
struct Flags {
  alignas(64) std::atomic<long> ping{0};
  alignas(64) std::atomic<long> pong{0};
};

void BM_CrossThreadRoundTrip(benchmark::State& state) {
  Flags flags;
  // the worker answers each new ping with the same value; a negative ping stops it
  std::thread worker([&flags] {
    long seen = 0;
    for (;;) {
      const long v = flags.ping.load(std::memory_order_acquire);
      if (v < 0) return;
      if (v != seen) {
        seen = v;
        flags.pong.store(v, std::memory_order_release);
      }
    }
  });
  long n = 0;
  for (auto _ : state) {
    flags.ping.store(++n, std::memory_order_release);
    while (flags.pong.load(std::memory_order_acquire) != n) {
    }
  }
  flags.ping.store(-1, std::memory_order_release);
  worker.join();
}
BENCHMARK(BM_CrossThreadRoundTrip)->UseRealTime();

}  // namespace
