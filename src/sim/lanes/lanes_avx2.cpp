// The batch kernels built for avx2 (lane_kernel.inc; the compile flags are set in CMakeLists.txt).
#define PSMC_LANE_ISA avx2
#include "lane_kernel.inc"
