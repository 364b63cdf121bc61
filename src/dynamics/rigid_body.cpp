// Rigid-body algorithms of the link chain (eq. 3, eq. 6, eq. 8), in 3-vector form
// (Luh–Walker–Paul recursion for RNEA; composite bodies for CRBA). Body i's frame is
// joint i's frame after the joint rotation; R_i maps body-i coordinates to parent coordinates.
#include "psmc/dynamics/rigid_body.hpp"

#include <Eigen/Geometry>
#include <cmath>

namespace psmc {

namespace {

// cos a, sin a for joint i [rad]: with a_c the nearest multiple of 1/32 and d = a − a_c (exact,
// |d| ≤ 1/64), cos a = cos a_c + (cos a_c (cos d − 1) − sin a_c sin d), sin a = sin a_c +
// (sin a_c (cos d − 1) + cos a_c sin d), sin d and cos d − 1 by their Taylor series to d⁷ and d⁶
// (truncation below 1e-19); within 2 ulp of std::cos, std::sin (tests/test_specialised_kernels.cpp;
// docs/hardening.md, instructions per sample). cos a_c, sin a_c are std::cos, std::sin, kept per
// joint while a stays in the cell, so the result depends on a alone. Outside |a| < 2^40 (and for
// NaN), or with data.generic_kernels, std::cos and std::sin of a itself.
inline void joint_sin_cos(Data& data, int i, double a, double& c, double& s) {
  if (data.generic_kernels || !(std::abs(a) < 0x1p40)) {
    c = std::cos(a);
    s = std::sin(a);
    return;
  }
  // round a·32 to the nearest integer (ties to even) by the 1.5·2^52 shift, exact for |a·32| < 2^51
  constexpr double shift = 0x1.8p52;
  const double a_c = ((a * 32.0 + shift) - shift) * (1.0 / 32.0);
  if (a_c != data.cell_a[i]) {
    data.cell_a[i] = a_c;
    data.cell_cos[i] = std::cos(a_c);
    data.cell_sin[i] = std::sin(a_c);
  }
  const double d = a - a_c, d2 = d * d;
  const double sd = d + d * d2 * (-1.0 / 6.0 + d2 * (1.0 / 120.0 - d2 * (1.0 / 5040.0)));
  const double cm1 = d2 * (-0.5 + d2 * (1.0 / 24.0 - d2 * (1.0 / 720.0)));
  const double cc = data.cell_cos[i], sc = data.cell_sin[i];
  c = cc + (cc * cm1 - sc * sd);
  s = sc + (sc * cm1 + cc * sd);
}

// Rot(s_i, q_i): about a coordinate axis ±x/±y/±z (the usual URDF joint) written out
// (about −x by q = about +x by −q), keeping cos, sin for the products below; otherwise Rodrigues.
inline void axis_rotation(Data& data, const Link& L, int i, double q, Eigen::Matrix3d& R) {
  const int axis = data.axis_index[i];
  if (axis < 0) {
    R = Eigen::AngleAxisd(q, L.axis).toRotationMatrix();
    return;
  }
  double c, sn;
  joint_sin_cos(data, i, data.axis_sign[i] * q, c, sn);
  data.cos_q[i] = c;
  data.sin_q[i] = sn;
  switch (axis) {
    case 0: R << 1, 0, 0, 0, c, -sn, 0, sn, c; break;
    case 1: R << c, 0, sn, 0, 1, 0, -sn, 0, c; break;
    default: R << c, -sn, 0, sn, c, 0, 0, 0, 1;
  }
}

// Joint rotations only: data.R[i] = R0_i · Rot(s_i, q_i) (the product skipped when R0_i = I).
inline void joint_rotations(const Model& model, Data& data, const VecRef& q) {
  for (int i = 0; i < model.k; ++i) {
    const Link& L = model.links[i];
    if (data.R0_identity[i]) {
      axis_rotation(data, L, i, q[i], data.R[i]);
    } else {
      Eigen::Matrix3d Rq;
      axis_rotation(data, L, i, q[i], Rq);
      data.R[i].noalias() = L.R0 * Rq;
    }
  }
}

// The compiled kernels of the model's structure, unless the generic path is asked for.
inline const CompiledKernels* compiled_for(const Data& data) { return data.generic_kernels ? nullptr : data.compiled; }

// cos, sin of every joint angle a_i = axis_sign_i · q_i into data.cos_q, data.sin_q: the inputs of
// the compiled kernels (every joint of a compiled model turns about a coordinate axis).
inline void joint_angles(const Model& model, Data& data, const VecRef& q) {
  for (int i = 0; i < model.k; ++i) joint_sin_cos(data, i, data.axis_sign[i] * q[i], data.cos_q[i], data.sin_q[i]);
}

// kernel(P, cos, sin, q̇, τ, out) of the compiled set
inline void run_compiled(CompiledKernel kernel, const Data& data, const double* dq, const double* tau, double* out) {
  kernel(data.compiled_P.data(), data.cos_q.data(), data.sin_q.data(), dq, tau, out);
}

// A joint that turns about coordinate axis a (coord_axis ≥ 0) rotates the plane of the two
// other axes (u, w) = (a+1, a+2) mod 3 by the angle of cos_q, sin_q and keeps axis a:
// (R v)_u = c v_u − s v_w, (R v)_w = s v_u + c v_w, (R v)_a = v_a. The CRBA's products with R_i
// use that form (R S Rᵀ in 20 flops instead of 90), the full matrix for any other joint. The
// RNEA keeps the matrix: there the switch costs more than the flops it saves (callgrind).

// v turned by (c, s) in the plane of the axes after a [3]; axis a fixed at compile time.
template <int a>
inline Eigen::Vector3d plane_rotate(double c, double s, const Eigen::Vector3d& v) {
  constexpr int u = (a + 1) % 3, w = (a + 2) % 3;
  Eigen::Vector3d out;
  out[a] = v[a];
  out[u] = c * v[u] - s * v[w];
  out[w] = s * v[u] + c * v[w];
  return out;
}

// R_i v [3]
inline Eigen::Vector3d rotate(const Data& data, int i, const Eigen::Vector3d& v) {
  const double c = data.cos_q[i], s = data.sin_q[i];
  switch (data.coord_axis[i]) {
    case 0: return plane_rotate<0>(c, s, v);
    case 1: return plane_rotate<1>(c, s, v);
    case 2: return plane_rotate<2>(c, s, v);
    default: return data.R[i] * v;
  }
}

// G S Gᵀ with G the plane rotation (c, s) about axis a, for a symmetric S [3×3]: the (u, w)
// block turns by G on both sides, the a-column by G, and S_aa stays.
template <int a>
inline void plane_rotate_symmetric(double c, double s, const Eigen::Matrix3d& S, Eigen::Matrix3d& out) {
  constexpr int u = (a + 1) % 3, w = (a + 2) % 3;
  const double cc = c * c, ss = s * s, cs = c * s;
  const double Suu = S(u, u), Sww = S(w, w), Suw = S(u, w);
  out(a, a) = S(a, a);
  out(a, u) = out(u, a) = c * S(a, u) - s * S(a, w);
  out(a, w) = out(w, a) = s * S(a, u) + c * S(a, w);
  out(u, u) = cc * Suu - 2.0 * cs * Suw + ss * Sww;
  out(w, w) = ss * Suu + 2.0 * cs * Suw + cc * Sww;
  out(u, w) = out(w, u) = cs * (Suu - Sww) + (cc - ss) * Suw;
}

// R_i S R_iᵀ for a symmetric S [3×3]
inline void rotate_symmetric(const Data& data, int i, const Eigen::Matrix3d& S, Eigen::Matrix3d& out) {
  const double c = data.cos_q[i], s = data.sin_q[i];
  switch (data.coord_axis[i]) {
    case 0: return plane_rotate_symmetric<0>(c, s, S, out);
    case 1: return plane_rotate_symmetric<1>(c, s, S, out);
    case 2: return plane_rotate_symmetric<2>(c, s, S, out);
    default: out.noalias() = data.R[i] * S * data.R[i].transpose();
  }
}

}  // namespace

void forward_kinematics(const Model& model, Data& data, const VecRef& q) {
  joint_rotations(model, data, q);
  Eigen::Matrix3d R_parent = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_parent = Eigen::Vector3d::Zero();
  for (int i = 0; i < model.k; ++i) {
    const Link& L = model.links[i];
    // joint origin in the world, then the body orientation after the joint
    data.p_w[i] = p_parent + R_parent * L.p0;
    data.R_w[i].noalias() = R_parent * data.R[i];
    data.z_w[i].noalias() = data.R_w[i] * L.axis;
    data.c_w[i] = data.p_w[i] + data.R_w[i] * L.com;
    R_parent = data.R_w[i];
    p_parent = data.p_w[i];
  }
}

namespace {

// The RNEA recursions on the joint rotations already in data.R (data.tau = M q̈ + c + g);
// ddq == nullptr: q̈ = 0 (the non-linear effects), its terms skipped.
// flatten: every helper and Eigen expression inlined (GCC's size limits left some calls out)
template <int K>
[[gnu::flatten]] void rnea_kernel(const Model& model, Data& data, const VecRef& dq, const VecRef* ddq, bool with_gravity) {
  const int k = K > 0 ? K : model.k;
  // Base: gravity enters as an upward acceleration of the base (a_{-1} = −g0).
  Eigen::Vector3d w_p = Eigen::Vector3d::Zero(), dw_p = Eigen::Vector3d::Zero();
  Eigen::Vector3d a_p = with_gravity ? Eigen::Vector3d(-model.gravity) : Eigen::Vector3d::Zero();
  for (int i = 0; i < k; ++i) {
    const Link& L = model.links[i];
    const Eigen::Matrix3d Rt = data.R[i].transpose();
    const Eigen::Vector3d sdq = L.axis * dq[i];
    // forward pass: velocities and accelerations of body i in its own frame
    if (data.p0_zero[i]) data.a[i].noalias() = Rt * a_p;
    else data.a[i].noalias() = Rt * (a_p + dw_p.cross(L.p0) + w_p.cross(w_p.cross(L.p0)));
    data.w[i].noalias() = Rt * w_p + sdq;
    if (ddq) data.dw[i].noalias() = Rt * dw_p + L.axis * (*ddq)[i] + data.w[i].cross(sdq);
    else data.dw[i].noalias() = Rt * dw_p + data.w[i].cross(sdq);
    w_p = data.w[i];
    dw_p = data.dw[i];
    a_p = data.a[i];
  }
  for (int i = k - 1; i >= 0; --i) {
    const Link& L = model.links[i];
    const Eigen::Vector3d& w = data.w[i];
    const Eigen::Vector3d& dw = data.dw[i];
    // Newton–Euler equations of body i about its centre of mass
    const Eigen::Vector3d a_c = data.a[i] + dw.cross(L.com) + w.cross(w.cross(L.com));
    const Eigen::Vector3d F = L.mass * a_c;
    const Eigen::Vector3d N = L.inertia * dw + w.cross(L.inertia * w);
    data.f[i] = F;
    data.n[i] = N + L.com.cross(F);
    if (i + 1 < k) {
      // add the wrench transmitted by the child, expressed in this frame
      const Eigen::Vector3d f_child = data.R[i + 1] * data.f[i + 1];
      data.f[i] += f_child;
      data.n[i] += data.R[i + 1] * data.n[i + 1];
      if (!data.p0_zero[i + 1]) data.n[i] += model.links[i + 1].p0.cross(f_child);
    }
    data.tau[i] = data.n[i].dot(L.axis);
  }
}

// The CRBA on the joint rotations already in data.R (data.M = M(q)).
template <int K>
[[gnu::flatten]] void crba_kernel(const Model& model, Data& data) {
  const int k = K > 0 ? K : model.k;
  // Composite bodies from the tip: mass m, first moment h = m c, inertia about the origin I_o.
  for (int i = k - 1; i >= 0; --i) {
    const Link& L = model.links[i];
    // the body alone: I_o about its origin (data.I_o, parallel axis)
    data.mc[i] = L.mass;
    data.hc[i] = L.mass * L.com;
    data.Ic[i] = data.I_o[i];
    if (i + 1 < k) {
      // child composite into this frame: rotate, then shift from the child origin p to this origin:
      // I += R I_child Rᵀ − m S(p)² − S(p)S(h) − S(h)S(p) = … + m(|p|² I − p pᵀ) + 2(p·h) I − h pᵀ − p hᵀ
      const Eigen::Vector3d& p = model.links[i + 1].p0;
      const double m = data.mc[i + 1];
      const Eigen::Vector3d h = rotate(data, i + 1, data.hc[i + 1]);
      Eigen::Matrix3d I_p;
      rotate_symmetric(data, i + 1, data.Ic[i + 1], I_p);
      data.mc[i] += m;
      if (data.p0_zero[i + 1]) {
        data.hc[i] += h;
      } else {
        I_p.noalias() -= m * p * p.transpose() + h * p.transpose() + p * h.transpose();
        I_p.diagonal().array() += m * p.squaredNorm() + 2.0 * p.dot(h);
        data.hc[i] += h + m * p;
      }
      data.Ic[i] += I_p;
    }
  }
  for (int i = 0; i < k; ++i) {
    const Eigen::Vector3d& s = model.links[i].axis;
    // wrench at the origin of frame i needed to give composite body i a unit acceleration of joint i
    Eigen::Vector3d f = s.cross(data.hc[i]);
    Eigen::Vector3d n = data.Ic[i] * s;
    data.M(i, i) = s.dot(n);
    for (int j = i - 1; j >= 0; --j) {
      // carry the wrench to the parent frame j
      f = rotate(data, j + 1, f);
      n = rotate(data, j + 1, n);
      if (!data.p0_zero[j + 1]) n += model.links[j + 1].p0.cross(f);
      data.M(i, j) = data.M(j, i) = model.links[j].axis.dot(n);
    }
  }
}

// The kernels with k fixed at compile time for 2 to 8 joints (the loops unroll; the same
// operations in the same order as k = 0, the generic loops), chosen from model.k at each call;
// data.generic_kernels takes the generic loops (the oracle of test_specialised_kernels.cpp).
#define PSMC_DISPATCH_K(kernel, ...)                 \
  switch (data.generic_kernels ? 0 : model.k) {      \
    case 2: return kernel<2>(__VA_ARGS__);           \
    case 3: return kernel<3>(__VA_ARGS__);           \
    case 4: return kernel<4>(__VA_ARGS__);           \
    case 5: return kernel<5>(__VA_ARGS__);           \
    case 6: return kernel<6>(__VA_ARGS__);           \
    case 7: return kernel<7>(__VA_ARGS__);           \
    case 8: return kernel<8>(__VA_ARGS__);           \
    default: return kernel<0>(__VA_ARGS__);          \
  }

void rnea_at_rotations(const Model& model, Data& data, const VecRef& dq, const VecRef* ddq, bool with_gravity) {
  PSMC_DISPATCH_K(rnea_kernel, model, data, dq, ddq, with_gravity)
}

void crba_at_rotations(const Model& model, Data& data) { PSMC_DISPATCH_K(crba_kernel, model, data) }

}  // namespace

const Eigen::VectorXd& rnea(const Model& model, Data& data, const VecRef& q, const VecRef& dq, const VecRef& ddq,
                            bool with_gravity) {
  joint_rotations(model, data, q);
  rnea_at_rotations(model, data, dq, &ddq, with_gravity);
  return data.tau;
}

const Eigen::VectorXd& nonlinear_effects(const Model& model, Data& data, const VecRef& q, const VecRef& dq) {
  joint_rotations(model, data, q);
  rnea_at_rotations(model, data, dq, nullptr, true);
  data.nle = data.tau;
  return data.nle;
}

const Eigen::MatrixXd& crba(const Model& model, Data& data, const VecRef& q) {
  if (const CompiledKernels* ck = compiled_for(data)) {
    joint_angles(model, data, q);
    run_compiled(ck->mass, data, nullptr, nullptr, data.M.data());
    return data.M;
  }
  joint_rotations(model, data, q);
  crba_at_rotations(model, data);
  return data.M;
}

const Eigen::MatrixXd& crba_at_last(const Model& model, Data& data) {
  if (const CompiledKernels* ck = compiled_for(data)) {
    run_compiled(ck->mass, data, nullptr, nullptr, data.M.data());
    return data.M;
  }
  crba_at_rotations(model, data);
  return data.M;
}

const Eigen::VectorXd& gravity(const Model& model, Data& data, const VecRef& q) {
  if (const CompiledKernels* ck = compiled_for(data)) {
    joint_angles(model, data, q);
    run_compiled(ck->gravity, data, nullptr, nullptr, data.g.data());
    return data.g;
  }
  const int k = model.k;
  forward_kinematics(model, data, q);
  // subtree mass and first moment, from the tip: H = Σ m_j c_j, m_sub = Σ m_j
  Eigen::Vector3d H = Eigen::Vector3d::Zero();
  double m_sub = 0.0;
  for (int i = k - 1; i >= 0; --i) {
    H += model.links[i].mass * data.c_w[i];
    m_sub += model.links[i].mass;
    data.h_w[i] = H - m_sub * data.p_w[i];
    // g_i = ∂U/∂q_i = −g0 · (z_i × h_i)
    data.g[i] = -model.gravity.dot(data.z_w[i].cross(data.h_w[i]));
  }
  return data.g;
}

void gravity_and_jacobian(const Model& model, Data& data, const VecRef& q) {
  gravity(model, data, q);
  gravity_jacobian_at_last(model, data);
}

void gravity_jacobian_at_last(const Model& model, Data& data) {
  if (const CompiledKernels* ck = compiled_for(data)) {
    run_compiled(ck->gravity_jacobian, data, nullptr, nullptr, data.dgdq.data());
    return;
  }
  const int k = model.k;
  // ∂g_i/∂q_l = −g0 · (z_i × (z_l × h_l)) for l ≥ i; symmetric (Hessian of U)
  for (int l = 0; l < k; ++l) {
    const Eigen::Vector3d dh = data.z_w[l].cross(data.h_w[l]);
    for (int i = 0; i <= l; ++i) {
      const double v = -model.gravity.dot(data.z_w[i].cross(dh));
      data.dgdq(i, l) = v;
      data.dgdq(l, i) = v;
    }
  }
}

const Eigen::VectorXd& forward_dynamics(const Model& model, Data& data, const VecRef& q, const VecRef& dq,
                                        const VecRef& tau) {
  if (const CompiledKernels* ck = compiled_for(data)) {
    joint_angles(model, data, q);
    run_compiled(ck->forward_dynamics, data, dq.data(), tau.data(), data.ddq.data());
    return data.ddq;
  }
  if (model.k >= aba_min_joints) return aba(model, data, q, dq, tau);
  return forward_dynamics_crba(model, data, q, dq, tau);
}

const Eigen::VectorXd& forward_dynamics_crba(const Model& model, Data& data, const VecRef& q, const VecRef& dq,
                                             const VecRef& tau) {
  // one set of joint rotations for both recursions
  joint_rotations(model, data, q);
  rnea_at_rotations(model, data, dq, nullptr, true);
  crba_at_rotations(model, data);
  data.M_llt.compute(data.M);
  // nle = c + g; q̈ = M⁻¹(τ − nle)
  for (int i = 0; i < model.k; ++i) {
    data.nle[i] = data.tau[i];
    data.ddq[i] = tau[i] - data.tau[i];
  }
  data.M_llt.solve_in_place(data.ddq);
  return data.ddq;
}

// ---------------------------------------------------------------------------------------------
// Articulated-body algorithm (Featherstone, Rigid Body Dynamics Algorithms, 2008, table 7.1) for
// the revolute chain, in body coordinates about each body's origin. Spatial motion (ω; v_o),
// spatial force (n_o; f). Joint i's motion subspace is (s_i; 0). The transform of a motion from
// parent coordinates to body i is X_i = [Rᵀ 0; −Rᵀ S(p) Rᵀ] with R = R_i, p = p0_i; forces go
// back with X_iᵀ: n ← R n + p × R f, f ← R f (the RNEA's wrench step).

// The crossover measured by bench/bench_scaling.cpp (docs/dynamics.md §4; Release, medians of 5,
// random and regular chains, three runs): CRBA + Cholesky is 1.2x faster at k = 4; k = 8 is a tie
// within the noise (the ABA 14 % slower to 4 % faster); from k = 9 on the ABA is faster in every
// run (1.04–1.09x at k = 9, 1.34–1.39x at 16, 2.4–2.5x at 32).
const int aba_min_joints = 9;

namespace {

// R_iᵀ v [3]
inline Eigen::Vector3d rotate_back(const Data& data, int i, const Eigen::Vector3d& v) {
  const double c = data.cos_q[i], s = data.sin_q[i];
  switch (data.coord_axis[i]) {
    case 0: return plane_rotate<0>(c, -s, v);
    case 1: return plane_rotate<1>(c, -s, v);
    case 2: return plane_rotate<2>(c, -s, v);
    default: return data.R[i].transpose() * v;
  }
}

// R_i B R_iᵀ for a general B [3×3]: columns, then rows
inline void rotate_general(const Data& data, int i, const Eigen::Matrix3d& B, Eigen::Matrix3d& out) {
  Eigen::Matrix3d T;
  for (int c = 0; c < 3; ++c) T.col(c) = rotate(data, i, B.col(c));
  for (int r = 0; r < 3; ++r) out.row(r) = rotate(data, i, T.row(r).transpose()).transpose();
}

// S(p) X for X [3×3]: p × each column
inline Eigen::Matrix3d skew_times(const Eigen::Vector3d& p, const Eigen::Matrix3d& X) {
  Eigen::Matrix3d out;
  for (int c = 0; c < 3; ++c) out.col(c) = p.cross(X.col(c));
  return out;
}

}  // namespace

const Eigen::VectorXd& aba(const Model& model, Data& data, const VecRef& q, const VecRef& dq, const VecRef& tau) {
  const int k = model.k;
  joint_rotations(model, data, q);
  // Pass 1, base to tip: velocities, velocity-product accelerations c_i = v_i × (s_i q̇_i), and
  // each body's own spatial inertia [I_o S(h); S(h)ᵀ m 1] and bias force v ×* (I v).
  Eigen::Vector3d w_p = Eigen::Vector3d::Zero(), vl_p = Eigen::Vector3d::Zero();
  for (int i = 0; i < k; ++i) {
    const Link& L = model.links[i];
    ArticulatedLink& b = data.ab[i];
    const Eigen::Vector3d sdq = L.axis * dq[i];
    const Eigen::Vector3d w = rotate_back(data, i, w_p) + sdq;
    b.vl = data.p0_zero[i] ? rotate_back(data, i, vl_p) : rotate_back(data, i, vl_p + w_p.cross(L.p0));
    b.ca = w.cross(sdq);
    b.cl = b.vl.cross(sdq);
    const Eigen::Vector3d h = L.mass * L.com;
    // momentum: n = I_o ω + h × v_o, f = m v_o + ω × h; bias force (ω × n + v_o × f; ω × f)
    const Eigen::Vector3d n = data.I_o[i] * w + h.cross(b.vl);
    const Eigen::Vector3d f = L.mass * b.vl + w.cross(h);
    b.pn = w.cross(n) + b.vl.cross(f);
    b.pf = w.cross(f);
    b.A = data.I_o[i];
    b.B << 0, -h.z(), h.y(), h.z(), 0, -h.x(), -h.y(), h.x(), 0;
    b.C = L.mass * Eigen::Matrix3d::Identity();
    w_p = w;
    vl_p = b.vl;
  }
  // Pass 2, tip to base: U = IA s, D = sᵀ U, u = τ − sᵀ p; the articulated inertia with joint i
  // free, IA − U D⁻¹ Uᵀ, and bias p + Ia c + U D⁻¹ u, carried into the parent: X_iᵀ Ia X_i.
  for (int i = k - 1; i >= 0; --i) {
    const Eigen::Vector3d& s = model.links[i].axis;
    ArticulatedLink& b = data.ab[i];
    b.Ua.noalias() = b.A * s;
    b.Ul.noalias() = b.B.transpose() * s;
    b.Dinv = 1.0 / s.dot(b.Ua);
    b.u = tau[i] - s.dot(b.pn);
    if (i == 0) break;
    const Eigen::Vector3d Ua_D = b.Ua * b.Dinv, Ul_D = b.Ul * b.Dinv;
    // Ia = IA − U D⁻¹ Uᵀ, blockwise (A and C stay symmetric)
    Eigen::Matrix3d A = b.A, B = b.B, C = b.C;
    A.noalias() -= Ua_D * b.Ua.transpose();
    B.noalias() -= Ua_D * b.Ul.transpose();
    C.noalias() -= Ul_D * b.Ul.transpose();
    // pa = p + Ia c + U D⁻¹ u
    Eigen::Vector3d pn = b.pn + Ua_D * b.u, pf = b.pf + Ul_D * b.u;
    pn.noalias() += A * b.ca + B * b.cl;
    pf.noalias() += B.transpose() * b.ca + C * b.cl;
    // into parent axes: R Ia Rᵀ blockwise, R pa
    ArticulatedLink& P = data.ab[i - 1];
    Eigen::Matrix3d Ar, Br, Cr;
    rotate_symmetric(data, i, A, Ar);
    rotate_general(data, i, B, Br);
    rotate_symmetric(data, i, C, Cr);
    const Eigen::Vector3d pnr = rotate(data, i, pn), pfr = rotate(data, i, pf);
    if (data.p0_zero[i]) {
      P.A += Ar;
      P.B += Br;
      P.pn += pnr;
    } else {
      // shift from body i's origin to the parent's by p: [1 S(p); 0 1] Ia [1 0; S(p)ᵀ 1]
      //   A ← A − B S(p) + S(p) (B + S(p) C)ᵀ,  B ← B + S(p) C,  C ← C
      const Eigen::Vector3d& p = model.links[i].p0;
      const Eigen::Matrix3d Bs = Br + skew_times(p, Cr);
      P.A += Ar + skew_times(p, Bs.transpose()) + skew_times(p, Br.transpose()).transpose();
      P.B += Bs;
      P.pn += pnr + p.cross(pfr);
    }
    P.C += Cr;
    P.pf += pfr;
  }
  // Pass 3, base to tip: a'_i = X_i a_p + c_i, q̈_i = D⁻¹ (u − Uᵀ a'_i), a_i = a'_i + s q̈_i; gravity
  // as an upward acceleration of the base, a_0 = (0; −g0).
  Eigen::Vector3d al_p = -model.gravity, aw_p = Eigen::Vector3d::Zero();
  for (int i = 0; i < k; ++i) {
    const Link& L = model.links[i];
    const ArticulatedLink& b = data.ab[i];
    const Eigen::Vector3d aw = rotate_back(data, i, aw_p) + b.ca;
    const Eigen::Vector3d al =
        (data.p0_zero[i] ? rotate_back(data, i, al_p) : rotate_back(data, i, al_p + aw_p.cross(L.p0))) + b.cl;
    const double ddq = b.Dinv * (b.u - b.Ua.dot(aw) - b.Ul.dot(al));
    data.ddq[i] = ddq;
    aw_p = aw + L.axis * ddq;
    al_p = al;
  }
  return data.ddq;
}

double potential_energy(const Model& model, Data& data, const VecRef& q) {
  forward_kinematics(model, data, q);
  double U = 0.0;
  for (int i = 0; i < model.k; ++i) U -= model.links[i].mass * model.gravity.dot(data.c_w[i]);
  return U;
}

double kinetic_energy(const Model& model, Data& data, const VecRef& q, const VecRef& dq) {
  crba(model, data, q);
  data.tmp.noalias() = data.M * dq;
  return 0.5 * dq.dot(data.tmp);
}

}  // namespace psmc
