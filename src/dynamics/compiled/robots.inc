// The robots with compiled kernels (docs/dynamics.md, "Compiled kernels"), in the order of
// compiled_kernel_table(): each class template written by `psmc codegen` into <name>.inc. Read
// inside a namespace by src/dynamics/compiled_kernels.cpp (T = double) and by
// src/sim/lanes/lane_kernel.inc (T = a SIMD vector). A new robot: its #include and its X(name).
#include "compact4.inc"
#include "sea6.inc"
#include "sea7.inc"
#define PSMC_COMPILED_ROBOTS(X) X(compact4) X(sea6) X(sea7)
