#pragma once
// Shared by the libFuzzer harnesses: every input the tool reads must either parse or throw a
// psmc::Error naming what is wrong — any other exception, crash, hang or sanitizer report is
// a finding.
#include <cstddef>
#include <cstdint>
#include <string>

#include "psmc/errors.hpp"

// A harness body: LLVMFuzzerTestOneInput in the fuzz build; a named function when the
// test suite replays the regression corpus (tests/test_fuzz_regressions.cpp).
#ifdef PSMC_FUZZ_NO_MAIN
#define PSMC_FUZZ_TARGET(fn) int fn(const std::uint8_t* data, std::size_t size)
#else
#define PSMC_FUZZ_TARGET(fn) extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
#endif

namespace psmc::fuzz {

inline std::string text(const std::uint8_t* data, std::size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

// Runs f; psmc::Error is the expected rejection, everything else propagates (a finding).
template <class F>
int guarded(F&& f) {
  try {
    f();
  } catch (const psmc::Error&) {
  }
  return 0;
}

}  // namespace psmc::fuzz
