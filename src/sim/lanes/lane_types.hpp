#pragma once
// The data the batch kernels read and write (docs/simulator.md, "Batches in SIMD lanes"): W runs of
// one robot structure side by side, struct of arrays. A "lane vector" is W consecutive doubles,
// 64-byte aligned; an array [n][W] holds n of them. Plain structs of pointers and no code, so that
// the kernels' ISA builds (lane_kernel.inc) and the portable driver (src/sim/lanes.cpp) share
// them without sharing any inline function compiled for another instruction set.
#include <cstdint>

namespace psmc::lanes {

inline constexpr int W = 8;           // lanes per batch (one AVX-512 register of doubles)
inline constexpr int kMaxJoints = 16;  // the kernels' scratch is sized for this many joints
inline constexpr int kMaxDerived = 256;  // derived parameters of compiled kernels the lanes take

// Joint i's structure, the same in every lane (Data's axis classes).
struct Joint {
  int axis_index = -1;     // 0, 1, 2: the joint turns about ±x, ±y, ±z; −1: another axis
  double axis_sign = 1.0;  // the sign of that coordinate axis
  int coord_axis = -1;     // axis_index when R0 = I too (a plane rotation), else −1
  bool R0_identity = true, p0_zero = true;
  double axis[3] = {0, 0, 1};
  double R0[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};  // row-major
  double p0[3] = {0, 0, 0};
};

// W models of one structure (the same k, joints and gravity); every parameter per lane.
struct ModelLanes {
  int k = 0;
  double gravity[3] = {0, 0, -9.81};
  const Joint* joint = nullptr;      // [k]
  const double* mass = nullptr;      // [k][W] link mass m [kg]
  const double* com = nullptr;       // [3k][W] centre of mass c of link i in rows 3i..3i+2 [m]
  const double* inertia = nullptr;   // [9k][W] inertia about the CoM, row-major [kg m²]
  const double* I_o = nullptr;       // [9k][W] inertia about the body origin [kg m²]
  const double* K_t = nullptr;       // [k][W] (eq. 5)
  const double* D_t = nullptr;       // [k][W] (eq. 5)
  const double* B = nullptr;         // [k][W] (eq. 4)
  const double* D_m = nullptr;       // [k][W] (eq. 4)
  bool limited = false;              // some lane has actuator limits (motor_torque_range)
  const double* tau_max = nullptr;   // [k][W] peak torque (inf: none)
  const double* w_max = nullptr;     // [k][W] no-load speed (inf: no speed limit)
  const double* knee = nullptr;      // [k][W] knee speed (inf where w_max is inf)
  // the compiled kernels every lane's model has (src/dynamics/compiled/robots.inc order), −1: none
  // (the generic kernels run); their derived parameters per lane
  int compiled = -1;
  int derived = 0;
  const double* P = nullptr;         // [derived][W]
};

// The discrete cascade controller of W runs (psmc/control/controller.hpp): one law and torque
// loop for all lanes, every gain per lane.
struct ControlLanes {
  bool pd = false;       // false: PSMC (eq. 10–17, backward Euler); true: the saturated PID
  bool passive = false;  // the passive torque loop instead of eq. (31)
  double T = 1e-3;       // sample period [s]
  double tolerance = 1e-12, residual_tolerance = 1e-12;  // Newton–Raphson (QbarOptions)
  int r_max = 5;
  const double *K_P = nullptr, *K_I = nullptr, *K_D = nullptr, *Gamma = nullptr, *lambda = nullptr;  // [k][W]
  const double *D_a = nullptr;                                         // [k][W] (eq. 31)
  const double *K_phi = nullptr, *K_dphi = nullptr, *K_tauI = nullptr;  // [k][W] LQ gains (eq. 30)
  const double *K_T = nullptr;                                         // [k][W] passive loop gain
  const double *lo = nullptr, *hi = nullptr;                           // [k][W] plausible positions [rad]
  const double *max_speed = nullptr;                                   // [W] [rad/s]
};

// The controller's state of W runs, [k][W] each.
struct ControlState {
  double *a1 = nullptr, *da1 = nullptr;  // proxy a_{n−1}, ȧ_{n−1} (PSMC)
  double *integral = nullptr;            // ∫e (PID)
  double *tau_I = nullptr;               // τ̃_I (eq. 26)
  double *qbar = nullptr;                // q̄ of the last sample (the next Newton start)
};

// One sample's outputs of W runs: [k][W] each, then [W] each.
struct CommandLanes {
  double *tau_m = nullptr, *qbar = nullptr, *dqbar = nullptr, *p = nullptr, *tau_r = nullptr, *tau_c = nullptr,
         *tau_t = nullptr, *tau_I = nullptr, *dtau_I = nullptr;
  double *nr_iterations = nullptr, *nr_residual = nullptr;  // [W]
  // [W] nonzero: the lane left the healthy path at this sample, where the scalar controller would
  // latch a fault (marked by kind only roughly: every input fault as Fault bit 0, q̄ as bit 3, a
  // non-finite output as bit 4; controller.hpp), or kLeft for a reset that did not converge
  std::uint32_t* off = nullptr;
};
inline constexpr std::uint32_t kLeft = 1u << 31;

// The kernels of one instruction set (lane_kernel.inc), chosen at run time (src/sim/lanes.cpp).
struct Kernels {
  const char* isa;
  // ControllerBase::reset + start_state from ideal sensors of x [4k][W] into st; off[W] as above
  void (*reset)(const ModelLanes& cm, const ControlLanes& c, ControlState& st, const double* x, std::uint32_t* off);
  // CascadeController::update up to the anti-wind-up: x [4k][W], q_d, dq_d [k][W] → out, st
  void (*update)(const ModelLanes& cm, const ControlLanes& c, ControlState& st, const double* x, const double* q_d,
                 const double* dq_d, CommandLanes& out);
  // FlexibleJointPlant::advance with RK4: x [4k][W] over T in m[l] sub-steps in lane l ([W]) with
  // tau_m [k][W] held
  void (*advance)(const ModelLanes& pm, const double* tau_m, double* x, double T, const int* m);
};

const Kernels& kernels_avx512();
const Kernels& kernels_avx2();
const Kernels& kernels_sse2();

}  // namespace psmc::lanes
