// SIGINT / SIGTERM during `psmc run` and `psmc paper`: the handler only sets a flag that the
// simulation loop polls at every sample boundary (SimOptions::stop), so a run stops cleanly,
// its temporaries are removed by their owners and the command exits 128 + the signal number.
#include <csignal>

#include "commands.hpp"

namespace psmc::cli {

namespace {
std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};
static_assert(std::atomic<bool>::is_always_lock_free && std::atomic<int>::is_always_lock_free,
              "the signal handler needs lock-free atomics");

extern "C" void on_stop_signal(int sig) {
  g_signal.store(sig);
  g_stop.store(true);
}
}  // namespace

StopOnSignal::StopOnSignal() {
  g_stop.store(false);
  g_signal.store(0);
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  // a second signal of the same kind takes the default action (ends the process at once)
  sa.sa_flags = SA_RESETHAND;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

StopOnSignal::~StopOnSignal() {
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
}

const std::atomic<bool>* StopOnSignal::flag() const { return &g_stop; }

bool StopOnSignal::stopped() const { return g_stop.load(); }

int StopOnSignal::signal_number() const { return g_signal.load(); }

void StopOnSignal::throw_if_stopped(const std::string& what) const {
  if (stopped()) throw_interrupted(what);
}

void StopOnSignal::throw_interrupted(const std::string& what) const {
  const int sig = signal_number();
  const char* name = sig == SIGINT ? "SIGINT" : sig == SIGTERM ? "SIGTERM" : "a signal";
  throw ExitStatus{128 + (sig > 0 ? sig : SIGTERM), std::string("interrupted by ") + name + ": " + what};
}

}  // namespace psmc::cli
