// The batch kernels built for avx512 (lane_kernel.inc; the compile flags are set in CMakeLists.txt).
#define PSMC_LANE_ISA avx512
#include "lane_kernel.inc"
