// The batch kernels (docs/simulator.md, "Batches in SIMD lanes"): the discrete cascade controller
// and the RK4 flexible-joint plant of W runs at once, one run per SIMD lane. Included by
// lanes_avx512.cpp, lanes_avx2.cpp and lanes_sse2.cpp, each compiled for its instruction set with
// PSMC_LANE_ISA naming it; everything here is in a namespace of that name or internal, and uses
// no inline function of another header, so no code of one ISA build can stand in for another's.
// The operations are those of the scalar code in the same order (rigid_body.cpp, cholesky.cpp,
// equivalent_position.cpp, psmc_law.cpp, controller.cpp, flexible_joint.cpp, integrators.hpp), on
// vectors of VW doubles, one register (GCC's vector extension: 8 on AVX-512, 4 on AVX2, 2 on SSE2),
// W / VW of them per batch; contraction into FMA is off for these files, so
// a lane differs from the scalar path by the round-off of sin/cos only (tests/test_lanes.cpp).
// Branches are the structure's (the same in every lane); per-lane decisions are masks.
#include <immintrin.h>

#include <cstdint>

#include "lane_types.hpp"

namespace psmc::lanes {
namespace PSMC_LANE_ISA {
namespace {

// The lanes of one register: the W lanes of a batch (the [n][W] layout) are processed W / VW at a time.
#if defined(__AVX512F__)
constexpr int VW = 8;
#elif defined(__AVX__)
constexpr int VW = 4;
#else
constexpr int VW = 2;
#endif
static_assert(W % VW == 0);
typedef double V __attribute__((vector_size(8 * VW)));
typedef long long M __attribute__((vector_size(8 * VW)));  // masks: −1 true, 0 false

inline V load(const double* p) { return *reinterpret_cast<const V*>(p); }
inline void store(double* p, V v) { *reinterpret_cast<V*>(p) = v; }
inline V splat(double a) {
  V v;
  for (int l = 0; l < VW; ++l) v[l] = a;  // a broadcast (V{} + a would turn −0 into +0)
  return v;
}
// m ? a : b lane by lane
inline V select(M m, V a, V b) { return (V)(((M)a & m) | ((M)b & ~m)); }
inline bool any(M m) {
  long long r = 0;
  for (int l = 0; l < VW; ++l) r |= m[l];
  return r != 0;
}
inline V vabs(V a) {
  M magnitude;
  for (int l = 0; l < VW; ++l) magnitude[l] = 0x7fffffffffffffffLL;  // every bit but the sign
  return (V)((M)a & magnitude);
}
inline M finite(V a) { return vabs(a) < splat(__builtin_inf()); }  // false for ±inf and NaN
inline V vmax(V a, V b) { return select(a > b, a, b); }
inline V vsqrt(V a) {
#if defined(__AVX512F__)
  return (V)_mm512_sqrt_pd((__m512d)a);
#elif defined(__AVX__)
  return (V)_mm256_sqrt_pd((__m256d)a);
#else
  return (V)_mm_sqrt_pd((__m128d)a);
#endif
}

// cos a, sin a lane by lane: a = n π/2 + r (Cody–Waite, n = nearest integer), |r| ≤ π/4, fdlibm's
// minimax polynomials of sin and cos on [−π/4, π/4] (error < 2⁻⁵⁸), the quadrant from n. Within
// a few ulp of std::sin, std::cos for |a| < 2²⁰ (every plausible joint angle); a NaN stays NaN.
inline void sin_cos(V a, V& c, V& s) {
  const V shift = splat(0x1.8p52);
  const V n = (a * splat(0.63661977236758134308) + shift) - shift;  // round(a · 2/π)
  const V r = (a - n * splat(1.57079632673412561417e+00)) - n * splat(6.07710050650619224932e-11);
  const V z = r * r;
  const V ps = splat(-1.66666666666666324348e-01) +
               z * (splat(8.33333333332248946124e-03) +
                    z * (splat(-1.98412698298579493134e-04) +
                         z * (splat(2.75573137070700676789e-06) +
                              z * (splat(-2.50507602534068634195e-08) + z * splat(1.58969099521155010221e-10)))));
  const V sr = r + r * z * ps;
  const V pc = splat(4.16666666666666019037e-02) +
               z * (splat(-1.38888888888741095749e-03) +
                    z * (splat(2.48015872894767294178e-05) +
                         z * (splat(-2.75573143513906633035e-07) +
                              z * (splat(2.08757232129817482790e-09) + z * splat(-1.13596475577881948265e-11)))));
  const V cr = splat(1.0) - splat(0.5) * z + z * z * pc;
  typedef long long I __attribute__((vector_size(8 * VW)));
  const I q = __builtin_convertvector(n, I);
  const M odd = (q & 1) != 0, neg_s = (q & 2) != 0, neg_c = ((q + 1) & 2) != 0;
  const V s0 = select(odd, cr, sr), c0 = select(odd, sr, cr);
  s = select(neg_s, -s0, s0);
  c = select(neg_c, -c0, c0);
}

struct V3 {
  V v[3];
};
struct M3 {
  V m[9];  // row-major
};
inline V3 add(const V3& a, const V3& b) { return {{a.v[0] + b.v[0], a.v[1] + b.v[1], a.v[2] + b.v[2]}}; }
inline V3 scale(V s, const V3& a) { return {{s * a.v[0], s * a.v[1], s * a.v[2]}}; }
inline V3 cross(const V3& a, const V3& b) {
  return {{a.v[1] * b.v[2] - a.v[2] * b.v[1], a.v[2] * b.v[0] - a.v[0] * b.v[2], a.v[0] * b.v[1] - a.v[1] * b.v[0]}};
}
// shared 3-vector s × lane vector b, s · b
inline V3 cross(const double* s, const V3& b) {
  return {{s[1] * b.v[2] - s[2] * b.v[1], s[2] * b.v[0] - s[0] * b.v[2], s[0] * b.v[1] - s[1] * b.v[0]}};
}
inline V dot(const double* s, const V3& b) { return s[0] * b.v[0] + s[1] * b.v[1] + s[2] * b.v[2]; }
inline V dot(const V3& a, const V3& b) { return a.v[0] * b.v[0] + a.v[1] * b.v[1] + a.v[2] * b.v[2]; }
inline V3 mul(const M3& R, const V3& x) {
  V3 y;
  for (int r = 0; r < 3; ++r) y.v[r] = R.m[3 * r] * x.v[0] + R.m[3 * r + 1] * x.v[1] + R.m[3 * r + 2] * x.v[2];
  return y;
}
inline V3 mul_t(const M3& R, const V3& x) {
  V3 y;
  for (int c = 0; c < 3; ++c) y.v[c] = R.m[c] * x.v[0] + R.m[3 + c] * x.v[1] + R.m[6 + c] * x.v[2];
  return y;
}
inline V3 mul(const double* A /*[9][W]*/, const V3& x) {
  V3 y;
  for (int r = 0; r < 3; ++r)
    y.v[r] = load(A + (3 * r) * W) * x.v[0] + load(A + (3 * r + 1) * W) * x.v[1] + load(A + (3 * r + 2) * W) * x.v[2];
  return y;
}
inline V3 lane3(const double* p /*[3][W]*/) { return {{load(p), load(p + W), load(p + 2 * W)}}; }
inline V3 shared3(const double* p) { return {{splat(p[0]), splat(p[1]), splat(p[2])}}; }

// The kinematics of one evaluation: joint rotations R_i and their cos, sin.
struct Kin {
  M3 R[kMaxJoints];
  V c[kMaxJoints], s[kMaxJoints];
};

// ----- the compiled kernels (src/dynamics/compiled/; docs/dynamics.md, "Compiled kernels") ------
// The robots' class templates on lanes: the scalar path's operations in the same order, so a lane
// of a compiled robot differs from it by the round-off of sin/cos only, as the generic kernels do.
// √ lane by lane (GCC 12 warns of an uninitialised operand inside _mm512_sqrt_pd once it is
// inlined into these long functions; the loop compiles to the same square roots)
inline V kernel_sqrt(V a) {
  V r;
  for (int l = 0; l < VW; ++l) r[l] = __builtin_sqrt(a[l]);
  return r;
}
template <class T>
inline T kernel_constant(double v) {
  return splat(v);
}

#include "../../dynamics/compiled/robots.inc"

enum class Compiled { forward_dynamics, mass, gravity, gravity_jacobian };

// `what` of robot md.compiled with its derived parameters P [md.derived], cos, sin [k] of the joint
// angles, q̇ and τ [k] (unused ones may be nullptr) into out
inline void run_compiled(const ModelLanes& md, Compiled what, const V* P, const V* c, const V* s, const V* dq,
                         const V* tau, V* out) {
  int index = 0;
#define PSMC_LANE_COMPILED(name)                                                               \
  if (md.compiled == index++) {                                                                \
    switch (what) {                                                                            \
      case Compiled::forward_dynamics: return name<V>::forward_dynamics(P, c, s, dq, tau, out); \
      case Compiled::mass: return name<V>::mass(P, c, s, dq, tau, out);                        \
      case Compiled::gravity: return name<V>::gravity(P, c, s, dq, tau, out);                  \
      case Compiled::gravity_jacobian: return name<V>::gravity_jacobian(P, c, s, dq, tau, out); \
    }                                                                                          \
  }
  PSMC_COMPILED_ROBOTS(PSMC_LANE_COMPILED)
#undef PSMC_LANE_COMPILED
}

// the derived parameters of these lanes [md.derived]
inline void load_derived(const ModelLanes& md, V* P) {
  for (int j = 0; j < md.derived; ++j) P[j] = load(md.P + j * W);
}

// cos, sin of the joint angles a_i = ±q_i (every joint of a compiled robot turns about a coordinate axis)
inline void joint_angles(const ModelLanes& md, const V* q, V* c, V* s) {
  for (int i = 0; i < md.k; ++i) sin_cos(md.joint[i].axis_sign * q[i], c[i], s[i]);
}

// R_i = R0_i Rot(s_i, q_i) (rigid_body.cpp, joint_rotations), q [k] lanes
inline void joint_rotations(const ModelLanes& md, const V* q, Kin& kin) {
  for (int i = 0; i < md.k; ++i) {
    const Joint& J = md.joint[i];
    M3 Rq;
    const V one = splat(1.0), zero = splat(0.0);
    if (J.axis_index >= 0) {
      V c, s;
      sin_cos(J.axis_sign * q[i], c, s);
      kin.c[i] = c;
      kin.s[i] = s;
      switch (J.axis_index) {
        case 0: Rq = {{one, zero, zero, zero, c, -s, zero, s, c}}; break;
        case 1: Rq = {{c, zero, s, zero, one, zero, -s, zero, c}}; break;
        default: Rq = {{c, -s, zero, s, c, zero, zero, zero, one}};
      }
    } else {
      // Rodrigues as Eigen's AngleAxis::toRotationMatrix
      V c, s;
      sin_cos(q[i], c, s);
      const double* a = J.axis;
      const V3 sa = {{s * a[0], s * a[1], s * a[2]}};
      const V3 ca = {{(one - c) * a[0], (one - c) * a[1], (one - c) * a[2]}};
      const V xy = ca.v[0] * a[1], xz = ca.v[0] * a[2], yz = ca.v[1] * a[2];
      Rq = {{ca.v[0] * a[0] + c, xy - sa.v[2], xz + sa.v[1], xy + sa.v[2], ca.v[1] * a[1] + c, yz - sa.v[0],
             xz - sa.v[1], yz + sa.v[0], ca.v[2] * a[2] + c}};
    }
    if (J.R0_identity) {
      kin.R[i] = Rq;
    } else {
      for (int r = 0; r < 3; ++r)
        for (int cl = 0; cl < 3; ++cl)
          kin.R[i].m[3 * r + cl] = J.R0[3 * r] * Rq.m[cl] + J.R0[3 * r + 1] * Rq.m[3 + cl] + J.R0[3 * r + 2] * Rq.m[6 + cl];
    }
  }
}

// R_i v: the plane rotation for a coordinate-axis joint, the matrix otherwise (rigid_body.cpp, rotate)
inline V3 rotate(const ModelLanes& md, const Kin& kin, int i, const V3& v) {
  const int a = md.joint[i].coord_axis;
  if (a < 0) return mul(kin.R[i], v);
  const int u = (a + 1) % 3, w = (a + 2) % 3;
  V3 out;
  out.v[a] = v.v[a];
  out.v[u] = kin.c[i] * v.v[u] - kin.s[i] * v.v[w];
  out.v[w] = kin.s[i] * v.v[u] + kin.c[i] * v.v[w];
  return out;
}

// R_i S R_iᵀ for a symmetric S (rigid_body.cpp, rotate_symmetric)
inline void rotate_symmetric(const ModelLanes& md, const Kin& kin, int i, const M3& S, M3& out) {
  const int a = md.joint[i].coord_axis;
  if (a < 0) {
    const M3& R = kin.R[i];
    M3 RS;
    for (int r = 0; r < 3; ++r)
      for (int cl = 0; cl < 3; ++cl)
        RS.m[3 * r + cl] = R.m[3 * r] * S.m[cl] + R.m[3 * r + 1] * S.m[3 + cl] + R.m[3 * r + 2] * S.m[6 + cl];
    for (int r = 0; r < 3; ++r)
      for (int cl = 0; cl < 3; ++cl)
        out.m[3 * r + cl] = RS.m[3 * r] * R.m[3 * cl] + RS.m[3 * r + 1] * R.m[3 * cl + 1] + RS.m[3 * r + 2] * R.m[3 * cl + 2];
    return;
  }
  const int u = (a + 1) % 3, w = (a + 2) % 3;
  const V c = kin.c[i], s = kin.s[i];
  const V cc = c * c, ss = s * s, cs = c * s;
  const V Suu = S.m[4 * u], Sww = S.m[4 * w], Suw = S.m[3 * u + w];
  out.m[4 * a] = S.m[4 * a];
  out.m[3 * a + u] = out.m[3 * u + a] = c * S.m[3 * a + u] - s * S.m[3 * a + w];
  out.m[3 * a + w] = out.m[3 * w + a] = s * S.m[3 * a + u] + c * S.m[3 * a + w];
  out.m[4 * u] = cc * Suu - splat(2.0) * cs * Suw + ss * Sww;
  out.m[4 * w] = ss * Suu + splat(2.0) * cs * Suw + cc * Sww;
  out.m[3 * u + w] = out.m[3 * w + u] = cs * (Suu - Sww) + (cc - ss) * Suw;
}

// c(q, q̇) + g(q) by the RNEA on kin's rotations (rigid_body.cpp, rnea_kernel with q̈ = 0) into tau [k]
inline void nonlinear_effects(const ModelLanes& md, const Kin& kin, const V* dq, V* tau) {
  const int k = md.k;
  V3 w[kMaxJoints], dw[kMaxJoints], acc[kMaxJoints], f[kMaxJoints], n[kMaxJoints];
  V3 w_p = {{splat(0), splat(0), splat(0)}}, dw_p = w_p;
  V3 a_p = {{splat(-md.gravity[0]), splat(-md.gravity[1]), splat(-md.gravity[2])}};
  for (int i = 0; i < k; ++i) {
    const Joint& J = md.joint[i];
    const V3 sdq = {{J.axis[0] * dq[i], J.axis[1] * dq[i], J.axis[2] * dq[i]}};
    if (J.p0_zero) {
      acc[i] = mul_t(kin.R[i], a_p);
    } else {
      const V3 p = shared3(J.p0);
      acc[i] = mul_t(kin.R[i], add(add(a_p, cross(dw_p, p)), cross(w_p, cross(w_p, p))));
    }
    w[i] = add(mul_t(kin.R[i], w_p), sdq);
    dw[i] = add(mul_t(kin.R[i], dw_p), cross(w[i], sdq));
    w_p = w[i];
    dw_p = dw[i];
    a_p = acc[i];
  }
  for (int i = k - 1; i >= 0; --i) {
    const V3 com = lane3(md.com + 3 * i * W);
    const double* I = md.inertia + 9 * i * W;
    const V3 a_c = add(add(acc[i], cross(dw[i], com)), cross(w[i], cross(w[i], com)));
    const V3 F = scale(load(md.mass + i * W), a_c);
    const V3 N = add(mul(I, dw[i]), cross(w[i], mul(I, w[i])));
    f[i] = F;
    n[i] = add(N, cross(com, F));
    if (i + 1 < k) {
      const V3 f_child = mul(kin.R[i + 1], f[i + 1]);
      f[i] = add(f[i], f_child);
      n[i] = add(n[i], mul(kin.R[i + 1], n[i + 1]));
      if (!md.joint[i + 1].p0_zero) n[i] = add(n[i], cross(md.joint[i + 1].p0, f_child));
    }
    tau[i] = dot(n[i], shared3(md.joint[i].axis));
  }
}

// M(q) by the CRBA on kin's rotations (rigid_body.cpp, crba_kernel) into Mq [k×k] row-major
inline void crba(const ModelLanes& md, const Kin& kin, V* Mq) {
  const int k = md.k;
  V mc[kMaxJoints];
  V3 hc[kMaxJoints];
  M3 Ic[kMaxJoints];
  for (int i = k - 1; i >= 0; --i) {
    const V m_i = load(md.mass + i * W);
    mc[i] = m_i;
    hc[i] = scale(m_i, lane3(md.com + 3 * i * W));
    for (int e = 0; e < 9; ++e) Ic[i].m[e] = load(md.I_o + (9 * i + e) * W);
    if (i + 1 < k) {
      const Joint& Jc = md.joint[i + 1];
      const V m = mc[i + 1];
      const V3 h = rotate(md, kin, i + 1, hc[i + 1]);
      M3 I_p;
      rotate_symmetric(md, kin, i + 1, Ic[i + 1], I_p);
      mc[i] = mc[i] + m;
      if (Jc.p0_zero) {
        hc[i] = add(hc[i], h);
      } else {
        const double* p = Jc.p0;
        // I_p −= m p pᵀ + h pᵀ + p hᵀ; diagonal += m |p|² + 2 p·h
        for (int r = 0; r < 3; ++r)
          for (int cl = 0; cl < 3; ++cl)
            I_p.m[3 * r + cl] = I_p.m[3 * r + cl] - ((m * p[r]) * p[cl] + h.v[r] * p[cl] + p[r] * h.v[cl]);
        const V d = m * (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]) + splat(2.0) * dot(p, h);
        for (int r = 0; r < 3; ++r) I_p.m[4 * r] = I_p.m[4 * r] + d;
        hc[i] = add(hc[i], add(h, {{m * p[0], m * p[1], m * p[2]}}));
      }
      for (int e = 0; e < 9; ++e) Ic[i].m[e] = Ic[i].m[e] + I_p.m[e];
    }
  }
  for (int i = 0; i < k; ++i) {
    const double* s = md.joint[i].axis;
    V3 f = cross(s, hc[i]);
    V3 n = {{Ic[i].m[0] * s[0] + Ic[i].m[1] * s[1] + Ic[i].m[2] * s[2],
             Ic[i].m[3] * s[0] + Ic[i].m[4] * s[1] + Ic[i].m[5] * s[2],
             Ic[i].m[6] * s[0] + Ic[i].m[7] * s[1] + Ic[i].m[8] * s[2]}};
    Mq[i * k + i] = dot(s, n);
    for (int j = i - 1; j >= 0; --j) {
      f = rotate(md, kin, j + 1, f);
      n = rotate(md, kin, j + 1, n);
      if (!md.joint[j + 1].p0_zero) n = add(n, cross(md.joint[j + 1].p0, f));
      Mq[i * k + j] = Mq[j * k + i] = dot(md.joint[j].axis, n);
    }
  }
}

// A = L Lᵀ (cholesky.cpp, factor) from A [n×n] row-major into L; the mask of lanes whose pivots
// were all finite and > 0
inline M cholesky(int n, const V* A, V* L) {
  M ok = splat(0.0) == splat(0.0);
  for (int j = 0; j < n; ++j) {
    V d = A[j * n + j];
    for (int p = 0; p < j; ++p) d = d - L[j * n + p] * L[j * n + p];
    ok = ok & (d > splat(0.0)) & (d < splat(__builtin_inf()));
    const V l_jj = vsqrt(d);
    L[j * n + j] = l_jj;
    for (int i = j + 1; i < n; ++i) {
      V s = A[i * n + j];
      for (int p = 0; p < j; ++p) s = s - L[i * n + p] * L[j * n + p];
      L[i * n + j] = s / l_jj;
    }
  }
  return ok;
}

// b ← (L Lᵀ)⁻¹ b (cholesky.cpp, substitute); NaN in lanes whose factorisation failed
inline void cholesky_solve(int n, const V* L, M ok, V* b) {
  for (int i = 0; i < n; ++i) {
    V s = b[i];
    for (int p = 0; p < i; ++p) s = s - L[i * n + p] * b[p];
    b[i] = s / L[i * n + i];
  }
  for (int i = n - 1; i >= 0; --i) {
    V s = b[i];
    for (int p = i + 1; p < n; ++p) s = s - L[p * n + i] * b[p];
    b[i] = s / L[i * n + i];
  }
  for (int i = 0; i < n; ++i) b[i] = select(ok, b[i], splat(__builtin_nan("")));
}

// The world-frame axes z_i and subtree moments h_i of the last gravity evaluation.
struct GravityKin {
  V3 z_w[kMaxJoints], h_w[kMaxJoints];
};

// g(q) (rigid_body.cpp, gravity) into g [k]; the rotations into kin, z_i and h_i into gk
inline void gravity(const ModelLanes& md, const V* P, const V* q, Kin& kin, GravityKin& gk, V* g) {
  const int k = md.k;
  if (md.compiled >= 0) {
    joint_angles(md, q, kin.c, kin.s);
    return run_compiled(md, Compiled::gravity, P, kin.c, kin.s, nullptr, nullptr, g);
  }
  joint_rotations(md, q, kin);
  V3 p_w[kMaxJoints], c_w[kMaxJoints];
  M3 R_w[kMaxJoints];
  M3 R_parent = {{splat(1), splat(0), splat(0), splat(0), splat(1), splat(0), splat(0), splat(0), splat(1)}};
  V3 p_parent = {{splat(0), splat(0), splat(0)}};
  for (int i = 0; i < k; ++i) {
    const Joint& J = md.joint[i];
    p_w[i] = add(p_parent, mul(R_parent, shared3(J.p0)));
    for (int r = 0; r < 3; ++r)
      for (int cl = 0; cl < 3; ++cl)
        R_w[i].m[3 * r + cl] = R_parent.m[3 * r] * kin.R[i].m[cl] + R_parent.m[3 * r + 1] * kin.R[i].m[3 + cl] +
                               R_parent.m[3 * r + 2] * kin.R[i].m[6 + cl];
    gk.z_w[i] = mul(R_w[i], shared3(J.axis));
    c_w[i] = add(p_w[i], mul(R_w[i], lane3(md.com + 3 * i * W)));
    R_parent = R_w[i];
    p_parent = p_w[i];
  }
  V3 H = {{splat(0), splat(0), splat(0)}};
  V m_sub = splat(0);
  for (int i = k - 1; i >= 0; --i) {
    const V m = load(md.mass + i * W);
    H = add(H, scale(m, c_w[i]));
    m_sub = m_sub + m;
    gk.h_w[i] = {{H.v[0] - m_sub * p_w[i].v[0], H.v[1] - m_sub * p_w[i].v[1], H.v[2] - m_sub * p_w[i].v[2]}};
    g[i] = -dot(md.gravity, cross(gk.z_w[i], gk.h_w[i]));
  }
}

// ∂g/∂q at the last gravity evaluation (rigid_body.cpp, gravity_jacobian_at_last) into dgdq [k×k]
inline void gravity_jacobian(const ModelLanes& md, const V* P, const Kin& kin, const GravityKin& gk, V* dgdq) {
  const int k = md.k;
  if (md.compiled >= 0) return run_compiled(md, Compiled::gravity_jacobian, P, kin.c, kin.s, nullptr, nullptr, dgdq);
  for (int l = 0; l < k; ++l) {
    const V3 dh = cross(gk.z_w[l], gk.h_w[l]);
    for (int i = 0; i <= l; ++i) dgdq[i * k + l] = dgdq[l * k + i] = -dot(md.gravity, cross(gk.z_w[i], dh));
  }
}

// ‖r‖∞ of r [k], NaN when an entry is NaN (Eigen's lpNorm<Infinity> propagates it through max)
inline V norm_inf(int k, const V* r) {
  V m = vabs(r[0]);
  M nan = r[0] != r[0];
  for (int i = 1; i < k; ++i) {
    m = vmax(m, vabs(r[i]));
    nan = nan | (r[i] != r[i]);
  }
  return select(nan, splat(__builtin_nan("")), m);
}

// The Newton–Raphson solve of q̄ (equivalent_position.cpp, solve_qbar) in every lane with lane-wise
// convergence: a lane that has stopped keeps its q̄ while the others go on. qbar [k] in/out;
// theta, dtheta [k]; g, dqbar [k] out; returns the converged mask, iterations and ‖r‖∞.
inline M solve_qbar(const ModelLanes& md, const ControlLanes& c, const V* theta, const V* dtheta, V* qbar, V* g,
                    V* dqbar, V& iterations, V& residual_norm) {
  const int k = md.k;
  Kin kin;
  GravityKin gk;
  V r[kMaxJoints], step[kMaxJoints], J[kMaxJoints * kMaxJoints], L[kMaxJoints * kMaxJoints], P[kMaxDerived];
  load_derived(md, P);
  // r = g(q̄) − K_t (θ − q̄) at every lane's q̄ (a lane that has stopped does not move, so after
  // the loop g, r and the kinematics are every lane's at its returned q̄)
  auto residual = [&]() {
    gravity(md, P, qbar, kin, gk, g);
    for (int i = 0; i < k; ++i) r[i] = g[i] - load(md.K_t + i * W) * (theta[i] - qbar[i]);
    return norm_inf(k, r);
  };
  // J_U = K_t + ∂g/∂q (eq. 8) at the last evaluation, factored into L
  auto factor_J_U = [&]() {
    gravity_jacobian(md, P, kin, gk, J);
    for (int i = 0; i < k; ++i) J[i * k + i] = J[i * k + i] + load(md.K_t + i * W);
    return cholesky(k, J, L);
  };
  M active = splat(0.0) == splat(0.0), converged = splat(0.0) != splat(0.0);
  iterations = splat(0.0);
  V rn = residual();
  for (int it = 0; any(active); ++it) {
    // stop before a step: non-finite residual, below tolerance (converged), r_max reached
    const M small = rn <= splat(c.residual_tolerance);
    converged = converged | (active & small);
    active = active & finite(rn) & ~small;
    if (it >= c.r_max) active = active & (splat(0.0) != splat(0.0));
    if (!any(active)) break;
    // a lane whose J_U is not positive definite stops
    const M ok = factor_J_U();
    active = active & ok;
    if (!any(active)) break;
    // q̄ ← q̄ − J_U⁻¹ r (eq. 7) in the active lanes
    for (int i = 0; i < k; ++i) step[i] = r[i];
    cholesky_solve(k, L, ok, step);
    for (int i = 0; i < k; ++i) qbar[i] = select(active, qbar[i] - step[i], qbar[i]);
    iterations = select(active, iterations + splat(1.0), iterations);
    const V rn_new = residual();
    rn = select(active, rn_new, rn);
    // stop after a step below tolerance (converged if the new residual is finite)
    const M tiny = active & (norm_inf(k, step) < splat(c.tolerance));
    converged = converged | (tiny & finite(rn));
    active = active & ~tiny;
  }
  // J_U at the returned q̄ in every lane; q̄̇ = J_U⁻¹ K_t θ̇ (eq. 9)
  residual_norm = norm_inf(k, r);
  const M ok = factor_J_U();
  for (int i = 0; i < k; ++i) dqbar[i] = load(md.K_t + i * W) * dtheta[i];
  cholesky_solve(k, L, ok, dqbar);
  M dq_finite = ok;
  for (int i = 0; i < k; ++i) dq_finite = dq_finite & finite(dqbar[i]);
  return converged & ok & finite(residual_norm) & dq_finite;
}

// The ideal sensors of x [4k][W] (x = [q; θ; q̇; θ̇]).
struct SensorLanes {
  V q[kMaxJoints], theta[kMaxJoints], dq[kMaxJoints], dtheta[kMaxJoints];
};
inline void sense(int k, const double* x, SensorLanes& s) {
  for (int i = 0; i < k; ++i) {
    s.q[i] = load(x + i * W);
    s.theta[i] = load(x + (k + i) * W);
    s.dq[i] = load(x + (2 * k + i) * W);
    s.dtheta[i] = load(x + (3 * k + i) * W);
  }
}

// Faults of the inputs (ControllerBase::check_inputs): non-finite sensors or reference,
// positions outside [lo, hi], speeds above max_speed; bit values as Fault (controller.hpp).
inline M fault_mask(const ControlLanes& c, int k, const SensorLanes& s, const double* q_d, const double* dq_d) {
  M bad = splat(0.0) != splat(0.0);
  const V vmax_speed = load(c.max_speed);
  for (int i = 0; i < k; ++i) {
    const V lo = load(c.lo + i * W), hi = load(c.hi + i * W);
    bad = bad | ~finite(s.q[i]) | ~finite(s.theta[i]) | ~finite(s.dq[i]) | ~finite(s.dtheta[i]);
    bad = bad | (s.theta[i] < lo) | (s.theta[i] > hi) | (s.q[i] < lo) | (s.q[i] > hi);
    bad = bad | (vabs(s.dtheta[i]) > vmax_speed) | (vabs(s.dq[i]) > vmax_speed);
    if (q_d) bad = bad | ~finite(load(q_d + i * W)) | ~finite(load(dq_d + i * W));
  }
  return bad;
}

inline void mark(std::uint32_t* off, M m, std::uint32_t bits) {
  for (int l = 0; l < VW; ++l)
    if (m[l] && !off[l]) off[l] = bits;
}

void reset_part(const ModelLanes& md, const ControlLanes& c, ControlState& st, const double* x, std::uint32_t* off) {
  const int k = md.k;
  SensorLanes s;
  sense(k, x, s);
  for (int l = 0; l < VW; ++l) off[l] = 0;
  mark(off, fault_mask(c, k, s, nullptr, nullptr), kLeft);
  // q̄ from θ (cold start), the law's states at zero, τ̃_I balancing the deflection (start_state)
  V qbar[kMaxJoints], g[kMaxJoints], dqbar[kMaxJoints], it, rn;
  for (int i = 0; i < k; ++i) qbar[i] = s.theta[i];
  const M ok = solve_qbar(md, c, s.theta, s.dtheta, qbar, g, dqbar, it, rn);
  mark(off, ~ok, kLeft);
  for (int i = 0; i < k; ++i) {
    store(st.qbar + i * W, qbar[i]);
    store(st.a1 + i * W, splat(0));
    store(st.da1 + i * W, splat(0));
    store(st.integral + i * W, splat(0));
    const V K_tauI = load(c.K_tauI + i * W);
    const V tau_I = -(load(c.K_phi + i * W) * (s.theta[i] - s.q[i]) + load(c.K_dphi + i * W) * (s.dtheta[i] - s.dq[i])) / K_tauI;
    store(st.tau_I + i * W, c.passive ? splat(0) : select(K_tauI != splat(0.0), tau_I, splat(0)));
  }
}

// τ_c = Γ sat(x / Γ) as the exact clamp of psmc_law.hpp (saturate), NaN passing
inline V saturate(V x, V Gamma) { return select(x > Gamma, Gamma, select(x < -Gamma, -Gamma, x)); }

void update_part(const ModelLanes& md, const ControlLanes& c, ControlState& st, const double* x, const double* q_d,
                 const double* dq_d, CommandLanes& out) {
  const int k = md.k;
  const double T = c.T;
  SensorLanes s;
  sense(k, x, s);
  for (int l = 0; l < VW; ++l) out.off[l] = 0;
  // the input checks (a lane with a fault goes to the scalar controller's safe state)
  mark(out.off, fault_mask(c, k, s, q_d, dq_d), 1u << 0);
  // q̄, q̄̇ (eq. 7–9) from the last sample's q̄
  V qbar[kMaxJoints], g[kMaxJoints], dqbar[kMaxJoints], it, rn;
  for (int i = 0; i < k; ++i) qbar[i] = load(st.qbar + i * W);
  const M ok = solve_qbar(md, c, s.theta, s.dtheta, qbar, g, dqbar, it, rn);
  mark(out.off, ~ok, 1u << 3);
  store(out.nr_iterations, it);
  store(out.nr_residual, rn);
  V tau_r[kMaxJoints], tau_t[kMaxJoints], phi[kMaxJoints], dphi[kMaxJoints], tau_I[kMaxJoints], tmp[kMaxJoints];
  for (int i = 0; i < k; ++i) {
    const V K_P = load(c.K_P + i * W), K_I = load(c.K_I + i * W), K_D = load(c.K_D + i * W);
    const V Gamma = load(c.Gamma + i * W);
    const V qd = load(q_d + i * W), dqd = load(dq_d + i * W);
    V tau_c, p;
    if (!c.pd) {
      // one backward-Euler PSMC sample (psmc_law.cpp, discrete_psmc_step) on σ = e + Λ ė (eq. 14)
      const V lambda = load(c.lambda + i * W);
      const V sigma = (qd - qbar[i]) + lambda * (dqd - dqbar[i]);
      const V a1 = load(st.a1 + i * W), da1 = load(st.da1 + i * W);
      const V K_A = K_D + K_P * T + K_I * T * T;
      const V tau_star = K_A * sigma / (T + lambda) + K_I * a1 + ((K_P + K_I * T) * lambda - K_D) * da1 / (T + lambda);
      tau_c = saturate(tau_star, Gamma);
      const V da = ((tau_c - K_I * a1) * T + K_D * da1) / K_A;
      const V a = a1 + T * da;
      p = qbar[i] + da;
      store(st.a1 + i * W, a);
      store(st.da1 + i * W, da);
    } else {
      // τ_c = Γ sat(Γ⁻¹(K_P e + K_D ė + K_I ∫e)) (psmc_law.cpp, saturated_pid_step)
      const V e = qd - qbar[i], de = dqd - dqbar[i];
      const V integral = load(st.integral + i * W) + T * e;
      store(st.integral + i * W, integral);
      tau_c = saturate(K_P * e + K_D * de + K_I * integral, Gamma);
      p = qd;
    }
    // τ_r = τ_c + g(q̄) (eq. 19); φ, φ̇, τ_t (eq. 5)
    tau_r[i] = tau_c + g[i];
    phi[i] = s.theta[i] - s.q[i];
    dphi[i] = s.dtheta[i] - s.dq[i];
    tau_t[i] = load(md.K_t + i * W) * (s.theta[i] - s.q[i]) + load(md.D_t + i * W) * (s.dtheta[i] - s.dq[i]);
    // τ̃_I(n) = τ̃_I(n−1) + T (τ_r − τ_t) (eq. 26); none in the passive loop
    const V dtau_I = c.passive ? splat(0) : T * (tau_r[i] - tau_t[i]);
    tau_I[i] = load(st.tau_I + i * W) + dtau_I;
    store(st.tau_I + i * W, tau_I[i]);
    store(out.dtau_I + i * W, dtau_I);
    store(out.tau_c + i * W, tau_c);
    store(out.p + i * W, p);
    store(out.tau_r + i * W, tau_r[i]);
    store(out.tau_t + i * W, tau_t[i]);
    store(out.tau_I + i * W, tau_I[i]);
    store(out.qbar + i * W, qbar[i]);
    store(out.dqbar + i * W, dqbar[i]);
    store(st.qbar + i * W, qbar[i]);
  }
  V tau_m[kMaxJoints];
  if (c.passive) {
    // τ_m = u + K_T (u − τ_t), u = τ_r − D_a θ̇
    for (int i = 0; i < k; ++i) {
      const V u = tau_r[i] - load(c.D_a + i * W) * s.dtheta[i];
      tau_m[i] = u + load(c.K_T + i * W) * (u - tau_t[i]);
    }
  } else {
    // eq. (31) with M⁻¹(q̄)(τ_t − g(q̄)), M at q̄
    Kin kin;
    V Mq[kMaxJoints * kMaxJoints], L[kMaxJoints * kMaxJoints];
    if (md.compiled >= 0) {
      V P[kMaxDerived];
      load_derived(md, P);
      joint_angles(md, qbar, kin.c, kin.s);
      run_compiled(md, Compiled::mass, P, kin.c, kin.s, nullptr, nullptr, Mq);
    } else {
      joint_rotations(md, qbar, kin);
      crba(md, kin, Mq);
    }
    const M okM = cholesky(k, Mq, L);
    for (int i = 0; i < k; ++i) tmp[i] = tau_t[i] - g[i];
    cholesky_solve(k, L, okM, tmp);
    for (int i = 0; i < k; ++i)
      tau_m[i] = tau_r[i] + (load(md.D_m + i * W) - load(c.D_a + i * W)) * s.dtheta[i] +
                 load(md.B + i * W) * (tmp[i] - load(c.K_tauI + i * W) * tau_I[i] - load(c.K_phi + i * W) * phi[i] -
                                       load(c.K_dphi + i * W) * dphi[i]);
  }
  // a non-finite output is the scalar controller's fault
  M bad = splat(0.0) != splat(0.0);
  for (int i = 0; i < k; ++i) {
    store(out.tau_m + i * W, tau_m[i]);
    bad = bad | ~finite(tau_m[i]);
  }
  mark(out.off, bad, 1u << 4);
}

// τ_m as the actuator delivers it at θ̇ (flexible_joint.cpp, motor_torque_range, apply_motor_limits)
inline V motor_limited(const ModelLanes& md, int i, V dtheta, V t) {
  const V tau_max = load(md.tau_max + i * W), w_max = load(md.w_max + i * W), knee = load(md.knee + i * W);
  const V w = vabs(dtheta);
  const V f = select(w >= w_max, splat(0.0), select(w > knee, (w_max - w) / (w_max - knee), splat(1.0)));
  const V motoring = select(f >= splat(1.0), tau_max, select(f <= splat(0.0), splat(0.0), f * tau_max));
  const M pos = dtheta > splat(0.0), neg = dtheta < splat(0.0);
  const V lo = select(pos, -tau_max, select(neg, -motoring, -tau_max));
  const V hi = select(pos, motoring, tau_max);
  return select(t > hi, hi, select(t < lo, lo, t));
}

// dx = [q̇; θ̇; q̈; θ̈] of eq. (3)–(5) (flexible_joint.cpp) at y [4k] with tau_m [k] held
inline void derivative(const ModelLanes& md, const V* P, const V* tau_hold, const V* y, V* dy) {
  const int k = md.k;
  Kin kin;
  V tau_t[kMaxJoints], rhs[kMaxJoints], nle[kMaxJoints], Mq[kMaxJoints * kMaxJoints], L[kMaxJoints * kMaxJoints];
  for (int i = 0; i < k; ++i) {
    tau_t[i] = load(md.K_t + i * W) * (y[k + i] - y[i]) + load(md.D_t + i * W) * (y[3 * k + i] - y[2 * k + i]);
    rhs[i] = tau_t[i];
  }
  // link side (eq. 3): M q̈ = τ_t − c − g
  if (md.compiled >= 0) {
    V qdd[kMaxJoints];
    joint_angles(md, y, kin.c, kin.s);
    run_compiled(md, Compiled::forward_dynamics, P, kin.c, kin.s, y + 2 * k, rhs, qdd);
    for (int i = 0; i < k; ++i) rhs[i] = qdd[i];
  } else {
    joint_rotations(md, y, kin);
    nonlinear_effects(md, kin, y + 2 * k, nle);
    crba(md, kin, Mq);
    const M ok = cholesky(k, Mq, L);
    for (int i = 0; i < k; ++i) rhs[i] = rhs[i] - nle[i];
    cholesky_solve(k, L, ok, rhs);
  }
  // motor side (eq. 4): B θ̈ = τ_m − D_m θ̇ − τ_t, τ_m within the actuator's envelope at this θ̇
  for (int i = 0; i < k; ++i) {
    const V dtheta = y[3 * k + i];
    const V tau_m = md.limited ? motor_limited(md, i, dtheta, tau_hold[i]) : tau_hold[i];
    dy[i] = y[2 * k + i];
    dy[k + i] = dtheta;
    dy[2 * k + i] = rhs[i];
    dy[3 * k + i] = (tau_m - load(md.D_m + i * W) * dtheta - tau_t[i]) / load(md.B + i * W);
  }
}

void advance_part(const ModelLanes& md, const double* tau_m, double* x, double T, const int* m) {
  const int n = 4 * md.k;
  V y[4 * kMaxJoints], k1[4 * kMaxJoints], k2[4 * kMaxJoints], k3[4 * kMaxJoints], k4[4 * kMaxJoints],
      yt[4 * kMaxJoints], tau[kMaxJoints], P[kMaxDerived];
  load_derived(md, P);
  for (int i = 0; i < n; ++i) y[i] = load(x + i * W);
  for (int i = 0; i < md.k; ++i) tau[i] = load(tau_m + i * W);
  // classical RK4 in m_l equal steps per lane (integrators.hpp, Rk4::interval); a lane with fewer
  // steps than the others keeps its state through the extra ones
  V ml, h;
  int m_max = 1;
  for (int l = 0; l < VW; ++l) {
    ml[l] = m[l];
    h[l] = T / m[l];
    m_max = m[l] > m_max ? m[l] : m_max;
  }
  const V half_h = splat(0.5) * h, sixth_h = h / splat(6.0);
  for (int step = 0; step < m_max; ++step) {
    const M on = splat(step) < ml;
    derivative(md, P, tau, y, k1);
    for (int i = 0; i < n; ++i) yt[i] = y[i] + half_h * k1[i];
    derivative(md, P, tau, yt, k2);
    for (int i = 0; i < n; ++i) yt[i] = y[i] + half_h * k2[i];
    derivative(md, P, tau, yt, k3);
    for (int i = 0; i < n; ++i) yt[i] = y[i] + h * k3[i];
    derivative(md, P, tau, yt, k4);
    for (int i = 0; i < n; ++i)
      y[i] = select(on, y[i] + sixth_h * (k1[i] + splat(2.0) * k2[i] + splat(2.0) * k3[i] + k4[i]), y[i]);
  }
  for (int i = 0; i < n; ++i) store(x + i * W, y[i]);
}

// The views of lanes o .. o + VW − 1 (every lane array moved by o).
ModelLanes shifted(const ModelLanes& a, int o) {
  ModelLanes b = a;
  const double** ps[] = {&b.mass, &b.com, &b.inertia, &b.I_o, &b.K_t, &b.D_t, &b.B, &b.D_m, &b.tau_max, &b.w_max, &b.knee, &b.P};
  for (const double** p : ps) *p += o;
  return b;
}
ControlLanes shifted(const ControlLanes& a, int o) {
  ControlLanes b = a;
  const double** ps[] = {&b.K_P, &b.K_I,    &b.K_D,   &b.Gamma, &b.lambda, &b.D_a,      &b.K_phi,
                         &b.K_dphi, &b.K_tauI, &b.K_T, &b.lo, &b.hi, &b.max_speed};
  for (const double** p : ps) *p += o;
  return b;
}
ControlState shifted(const ControlState& a, int o) {
  return {a.a1 + o, a.da1 + o, a.integral + o, a.tau_I + o, a.qbar + o};
}
CommandLanes shifted(const CommandLanes& a, int o) {
  return {a.tau_m + o, a.qbar + o, a.dqbar + o, a.p + o, a.tau_r + o, a.tau_c + o, a.tau_t + o, a.tau_I + o,
          a.dtau_I + o, a.nr_iterations + o, a.nr_residual + o, a.off + o};
}

void reset(const ModelLanes& md, const ControlLanes& c, ControlState& st, const double* x, std::uint32_t* off) {
  for (int o = 0; o < W; o += VW) {
    ControlState s = shifted(st, o);
    reset_part(shifted(md, o), shifted(c, o), s, x + o, off + o);
  }
}

void update(const ModelLanes& md, const ControlLanes& c, ControlState& st, const double* x, const double* q_d,
            const double* dq_d, CommandLanes& out) {
  for (int o = 0; o < W; o += VW) {
    ControlState s = shifted(st, o);
    CommandLanes cmd = shifted(out, o);
    update_part(shifted(md, o), shifted(c, o), s, x + o, q_d + o, dq_d + o, cmd);
  }
}

void advance(const ModelLanes& md, const double* tau_m, double* x, double T, const int* m) {
  for (int o = 0; o < W; o += VW) advance_part(shifted(md, o), tau_m + o, x + o, T, m + o);
}

}  // namespace
}  // namespace PSMC_LANE_ISA

#define PSMC_LANE_CAT2(a, b) a##b
#define PSMC_LANE_CAT(a, b) PSMC_LANE_CAT2(a, b)
#define PSMC_LANE_STR2(a) #a
#define PSMC_LANE_STR(a) PSMC_LANE_STR2(a)

const Kernels& PSMC_LANE_CAT(kernels_, PSMC_LANE_ISA)() {
  static const Kernels k{PSMC_LANE_STR(PSMC_LANE_ISA), &PSMC_LANE_ISA::reset, &PSMC_LANE_ISA::update,
                         &PSMC_LANE_ISA::advance};
  return k;
}

}  // namespace psmc::lanes
