// CSV reference trajectories: load_reference_csv on arbitrary text (through a scratch file).
#include <unistd.h>

#include <cstdio>
#include <fstream>

#include "fuzz_common.hpp"
#include "psmc/experiments/scenario_file.hpp"

PSMC_FUZZ_TARGET(fuzz_csv) {
  static const std::string path = "/tmp/psmc_fuzz_csv_" + std::to_string(getpid()) + ".csv";
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  return psmc::fuzz::guarded([&] {
    psmc::io::load_reference_csv(path, 4);
    psmc::io::load_reference_csv(path, 2, {"j3", "j4"});
  });
}
