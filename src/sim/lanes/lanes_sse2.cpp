// The batch kernels built for sse2 (lane_kernel.inc; the compile flags are set in CMakeLists.txt).
#define PSMC_LANE_ISA sse2
#include "lane_kernel.inc"
