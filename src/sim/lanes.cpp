// Closed-loop runs in SIMD lanes (docs/simulator.md, "Batches in SIMD lanes"): the portable driver.
// It packs W runs into the struct of arrays of src/sim/lanes/lane_types.hpp, calls the kernels of
// the CPU's instruction set for the controller update and the plant's RK4 interval, and keeps the
// per-run bookkeeping scalar: the reference, the anti-wind-up and the chatter detector of the
// controller (a few comparisons per joint), the run's health and its recorders (RunBook, the
// scalar loop's own).
#include "psmc/sim/lanes.hpp"

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <new>

#include "lanes/lane_types.hpp"
#include "psmc/control/lq_design.hpp"
#include "psmc/control/safety.hpp"
#include "psmc/dynamics/compiled_kernels.hpp"
#include "psmc/dynamics/data.hpp"
#include "psmc/dynamics/flexible_joint.hpp"
#include "psmc/errors.hpp"
#include "psmc/sim/sensors.hpp"
#include "run_book.hpp"

namespace psmc {

namespace {

using lanes::W;
static_assert(W == kLaneWidth);

// [n][W] doubles, 64-byte aligned, zeroed.
class LaneBuffer {
 public:
  explicit LaneBuffer(std::size_t n) : n_(n * W), p_(new (std::align_val_t(64)) double[n_ ? n_ : 1]()) {}
  ~LaneBuffer() { ::operator delete[](p_, std::align_val_t(64)); }
  LaneBuffer(const LaneBuffer&) = delete;
  LaneBuffer& operator=(const LaneBuffer&) = delete;
  double* get() { return p_; }
  double& at(std::size_t row, int lane) { return p_[row * W + static_cast<std::size_t>(lane)]; }

 private:
  std::size_t n_;
  double* p_;
};

// The joint structure both a controller model and a plant model must share with every lane.
bool same_structure(const Model& a, const Model& b) {
  if (a.k != b.k || a.gravity != b.gravity) return false;
  for (int i = 0; i < a.k; ++i) {
    const Link &la = a.links[static_cast<std::size_t>(i)], &lb = b.links[static_cast<std::size_t>(i)];
    if (la.R0 != lb.R0 || la.p0 != lb.p0 || la.axis != lb.axis) return false;
  }
  return true;
}

bool same_qbar(const QbarOptions& a, const QbarOptions& b) {
  return a.tolerance == b.tolerance && a.residual_tolerance == b.residual_tolerance && a.r_max == b.r_max;
}

// W models of one structure in lanes (lane l: models[l], the last one repeated in unused lanes).
struct ModelPack {
  std::vector<lanes::Joint> joint;
  const CompiledKernels* compiled;  // the compiled kernels of every lane's model, or nullptr
  LaneBuffer mass, com, inertia, I_o, K_t, D_t, B, D_m, tau_max, w_max, knee, P;
  lanes::ModelLanes view;

  explicit ModelPack(const std::vector<const Model*>& models)
      : compiled(common_compiled(models)), mass(k_of(models)), com(3 * k_of(models)), inertia(9 * k_of(models)),
        I_o(9 * k_of(models)), K_t(k_of(models)), D_t(k_of(models)), B(k_of(models)), D_m(k_of(models)),
        tau_max(k_of(models)), w_max(k_of(models)), knee(k_of(models)),
        P(compiled ? static_cast<std::size_t>(compiled->derived) : 0) {
    const Model& m0 = *models.front();
    const int k = m0.k;
    // the structure from the first model's Data (its axis classes)
    const Data d(m0);
    joint.resize(static_cast<std::size_t>(k));
    for (int i = 0; i < k; ++i) {
      const Link& L = m0.links[static_cast<std::size_t>(i)];
      lanes::Joint& J = joint[static_cast<std::size_t>(i)];
      J.axis_index = d.axis_index[static_cast<std::size_t>(i)];
      J.axis_sign = d.axis_sign[static_cast<std::size_t>(i)];
      J.coord_axis = d.coord_axis[static_cast<std::size_t>(i)];
      J.R0_identity = d.R0_identity[static_cast<std::size_t>(i)] != 0;
      J.p0_zero = d.p0_zero[static_cast<std::size_t>(i)] != 0;
      for (int r = 0; r < 3; ++r) {
        J.axis[r] = L.axis[r];
        J.p0[r] = L.p0[r];
        for (int c = 0; c < 3; ++c) J.R0[3 * r + c] = L.R0(r, c);
      }
    }
    for (int l = 0; l < W; ++l) {
      const Model& m = *models[std::min<std::size_t>(static_cast<std::size_t>(l), models.size() - 1)];
      const Data d_l(m);
      for (int i = 0; i < k; ++i) {
        const Link& L = m.links[static_cast<std::size_t>(i)];
        const std::size_t row = static_cast<std::size_t>(i);
        mass.at(row, l) = L.mass;
        const Eigen::Matrix3d& Io = d_l.I_o[row];  // the inertia about the body origin, Data's
        for (int r = 0; r < 3; ++r) {
          com.at(3 * row + static_cast<std::size_t>(r), l) = L.com[r];
          for (int c = 0; c < 3; ++c) {
            inertia.at(9 * row + static_cast<std::size_t>(3 * r + c), l) = L.inertia(r, c);
            I_o.at(9 * row + static_cast<std::size_t>(3 * r + c), l) = Io(r, c);
          }
        }
        K_t.at(row, l) = m.K_t[i];
        D_t.at(row, l) = m.D_t[i];
        B.at(row, l) = m.B[i];
        D_m.at(row, l) = m.D_m[i];
        // motor_torque_range's envelope: no speed limit without a finite no-load speed and a knee
        const double tm = m.tau_m_max.size() ? m.tau_m_max[i] : INFINITY;
        const double wm = m.dtheta_max.size() ? m.dtheta_max[i] : INFINITY;
        const bool speed = std::isfinite(wm) && m.dtheta_knee.size();
        tau_max.at(row, l) = tm;
        w_max.at(row, l) = speed ? wm : INFINITY;
        knee.at(row, l) = speed ? m.dtheta_knee[i] : INFINITY;
      }
      // the compiled kernels' derived parameters of this lane's model (Data's)
      if (compiled)
        for (int j = 0; j < compiled->derived; ++j) P.at(static_cast<std::size_t>(j), l) = d_l.compiled_P[static_cast<std::size_t>(j)];
    }
    view.k = k;
    for (int r = 0; r < 3; ++r) view.gravity[r] = m0.gravity[r];
    view.joint = joint.data();
    view.mass = mass.get(), view.com = com.get(), view.inertia = inertia.get(), view.I_o = I_o.get();
    view.K_t = K_t.get(), view.D_t = D_t.get(), view.B = B.get(), view.D_m = D_m.get();
    view.tau_max = tau_max.get(), view.w_max = w_max.get(), view.knee = knee.get();
    view.limited = false;
    for (const Model* m : models) view.limited = view.limited || has_motor_limits(*m);
    view.compiled = -1;
    const std::vector<const CompiledKernels*>& table = compiled_kernel_table();
    for (std::size_t t = 0; t < table.size(); ++t)
      if (table[t] == compiled) view.compiled = static_cast<int>(t);
    view.derived = compiled ? compiled->derived : 0;
    view.P = P.get();
  }
  static std::size_t k_of(const std::vector<const Model*>& models) { return static_cast<std::size_t>(models.front()->k); }
  // the compiled kernels (docs/dynamics.md, "Compiled kernels") when every lane's model has the same
  // ones and the kernels' scratch holds their derived parameters; else the generic kernels run
  static const CompiledKernels* common_compiled(const std::vector<const Model*>& models) {
    const CompiledKernels* ck = find_compiled_kernels(*models.front());
    for (const Model* m : models)
      if (find_compiled_kernels(*m) != ck) return nullptr;
    return ck && ck->derived <= lanes::kMaxDerived ? ck : nullptr;
  }
};

bool has_avx512() {
  return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vl") &&
         __builtin_cpu_supports("avx512bw");
}
bool has_avx2() { return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"); }

// The kernels of `isa` if this CPU runs them, else nullptr.
const lanes::Kernels* kernels_of(const std::string& isa) {
  if (isa == "avx512" && has_avx512()) return &lanes::kernels_avx512();
  if (isa == "avx2" && has_avx2()) return &lanes::kernels_avx2();
  if (isa == "sse2") return &lanes::kernels_sse2();
  return nullptr;
}

// The best kernels of this CPU, or those PSMC_LANES names when the CPU runs them.
const lanes::Kernels& pick_kernels() {
  const char* want = std::getenv("PSMC_LANES");
  if (want)
    if (const lanes::Kernels* k = kernels_of(want)) return *k;
  return has_avx512() ? lanes::kernels_avx512() : has_avx2() ? lanes::kernels_avx2() : lanes::kernels_sse2();
}

const lanes::Kernels& kernels() {
  static const lanes::Kernels& k = pick_kernels();
  return k;
}

}  // namespace

const char* lane_isa() { return kernels().isa; }

bool lanes_enabled() {
  static const bool on = [] {
    const char* v = std::getenv("PSMC_LANES");
    return !(v && std::strcmp(v, "off") == 0);
  }();
  return on;
}

std::vector<std::string> lane_isas() {
  std::vector<std::string> out;
  for (const char* isa : {"avx512", "avx2", "sse2"})
    if (kernels_of(isa)) out.push_back(isa);
  return out;
}

std::string lane_unsupported(const LaneRun& r) {
  if (!r.model || !r.params || !r.plant || !r.reference) return "an incomplete run";
  const ControllerParams& p = *r.params;
  if (p.kind == ControllerParams::Kind::tomei) return "Tomei's controller runs on the scalar path";
  if (p.form != ControllerParams::Form::discrete) return "the continuous form runs on the scalar path";
  if (r.sim.plant.kind != PlantKind::own) return "the MuJoCo plant runs on the scalar path";
  if (r.sim.plant.integrator.method != Integrator::rk4) return "dopri5 runs on the scalar path";
  if (r.sim.plant.integrator.substeps < 1) return "the RK4 sub-steps must be given";
  if (!r.sim.sensors.ideal()) return "sensor models run on the scalar path";
  if (r.model->k < 1 || r.model->k > lanes::kMaxJoints) return "more than 16 joints";
  if (!same_structure(*r.model, *r.plant)) return "the plant's joint frames differ from the controller model's";
  if (r.x0.size() != 4 * r.model->k) return "the initial state is not of size 4k";
  return "";
}

bool lane_compatible(const LaneRun& a, const LaneRun& b) {
  const ControllerParams &p = *a.params, &q = *b.params;
  // the same compiled kernels (or none) for the controller model and the plant, so that a lane
  // runs the same arithmetic in any batch
  return same_structure(*a.model, *b.model) && p.kind == q.kind && p.torque_loop == q.torque_loop && p.T == q.T &&
         same_qbar(p.qbar, q.qbar) && a.sim.duration == b.sim.duration && a.sim.stop == b.sim.stop &&
         find_compiled_kernels(*a.model) == find_compiled_kernels(*b.model) &&
         find_compiled_kernels(*a.plant) == find_compiled_kernels(*b.plant);
}

std::vector<std::optional<SimResult>> run_in_lanes(const std::vector<LaneRun>& runs, const char* isa) {
  const lanes::Kernels* chosen = isa ? kernels_of(isa) : &kernels();
  if (!chosen) throw InputError("", "lanes", std::string("this CPU cannot run the ") + isa + " kernels");
  const int n_runs = static_cast<int>(runs.size());
  if (n_runs < 1 || n_runs > W) throw InputError("", "lanes", "a batch has 1 to " + std::to_string(W) + " runs");
  for (const LaneRun& r : runs) {
    const std::string why = lane_unsupported(r);
    if (!why.empty()) throw InputError("", "lanes", why);
    if (!lane_compatible(runs.front(), r)) throw InputError("", "lanes", "the runs of a batch must be compatible");
    validate_params(*r.model, *r.params);
    if (r.reference->k() != r.model->k) throw InputError("", "reference", "expected " + std::to_string(r.model->k) + " joint references");
  }
  const LaneRun& r0 = runs.front();
  const int k = r0.model->k;
  const ControllerParams& p0 = *r0.params;
  const double T = p0.T;
  const long N = std::lround(r0.sim.duration / T);
  const std::size_t K = static_cast<std::size_t>(k);
  auto lane_run = [&](int l) -> const LaneRun& { return runs[static_cast<std::size_t>(std::min(l, n_runs - 1))]; };
  int m[W];  // each lane's RK4 sub-steps
  for (int l = 0; l < W; ++l) m[l] = lane_run(l).sim.plant.integrator.substeps;

  // the models and the controller's gains in lanes (unused lanes repeat the last run)
  std::vector<const Model*> cms, pms;
  for (const LaneRun& r : runs) cms.push_back(r.model), pms.push_back(r.plant);
  const ModelPack cm(cms), pm(pms);
  LaneBuffer K_P(K), K_I(K), K_D(K), Gamma(K), lambda(K), D_a(K), K_phi(K), K_dphi(K), K_tauI(K), K_T(K), lo(K), hi(K),
      max_speed(1);
  const bool passive = p0.torque_loop == ControllerParams::TorqueLoop::passive;
  std::vector<LqDesign> lq;
  for (const LaneRun& r : runs) lq.push_back(design_lq(r.model->K_t, r.model->D_t, r.model->B, r.params->lq));
  for (int l = 0; l < W; ++l) {
    const LaneRun& r = lane_run(l);
    const ControllerParams& p = *r.params;
    const LqDesign& d = lq[static_cast<std::size_t>(std::min(l, n_runs - 1))];
    const Eigen::VectorXd kt = p.K_T.size() ? p.K_T : passive_torque_gain(*r.model, p.T, p.D_a);
    for (int i = 0; i < k; ++i) {
      const std::size_t row = static_cast<std::size_t>(i);
      K_P.at(row, l) = p.K_P[i], K_I.at(row, l) = p.K_I[i], K_D.at(row, l) = p.K_D[i];
      Gamma.at(row, l) = p.Gamma[i], lambda.at(row, l) = p.lambda[i], D_a.at(row, l) = p.D_a[i];
      K_phi.at(row, l) = d.K_phi[i], K_dphi.at(row, l) = d.K_dphi[i], K_tauI.at(row, l) = d.K_tauI[i];
      K_T.at(row, l) = kt[i];
      lo.at(row, l) = r.model->q_min[i] - p.range_margin;
      hi.at(row, l) = r.model->q_max[i] + p.range_margin;
    }
    max_speed.at(0, l) = p.max_speed;
  }
  lanes::ControlLanes c;
  c.pd = p0.kind == ControllerParams::Kind::pd;
  c.passive = passive;
  c.T = T;
  c.tolerance = p0.qbar.tolerance, c.residual_tolerance = p0.qbar.residual_tolerance, c.r_max = p0.qbar.r_max;
  c.K_P = K_P.get(), c.K_I = K_I.get(), c.K_D = K_D.get(), c.Gamma = Gamma.get(), c.lambda = lambda.get();
  c.D_a = D_a.get(), c.K_phi = K_phi.get(), c.K_dphi = K_dphi.get(), c.K_tauI = K_tauI.get(), c.K_T = K_T.get();
  c.lo = lo.get(), c.hi = hi.get(), c.max_speed = max_speed.get();
  // the controller's state, the sample's command and the plant state in lanes
  LaneBuffer a1(K), da1(K), integral(K), tau_I(K), qbar(K);
  lanes::ControlState st{a1.get(), da1.get(), integral.get(), tau_I.get(), qbar.get()};
  LaneBuffer tau_m(K), cq(K), cdq(K), cp(K), ctau_r(K), ctau_c(K), ctau_t(K), ctau_I(K), cdtau_I(K), nr_it(1), nr_res(1);
  std::uint32_t off[W] = {};
  lanes::CommandLanes cmd{tau_m.get(), cq.get(), cdq.get(), cp.get(), ctau_r.get(), ctau_c.get(), ctau_t.get(),
                          ctau_I.get(), cdtau_I.get(), nr_it.get(), nr_res.get(), off};
  LaneBuffer x(4 * K), q_d(K), dq_d(K);
  for (int l = 0; l < W; ++l)
    for (int e = 0; e < 4 * k; ++e) x.at(static_cast<std::size_t>(e), l) = lane_run(l).x0[e];

  // the scalar side of each run: reference, bookkeeping, chatter detector, buffers
  struct Lane {
    std::unique_ptr<detail::RunBook> book;
    std::unique_ptr<ReferenceSampler> sampler;
    OscillationDetector chatter;
    Reference r;
    Command cmd;
    Eigen::VectorXd x;
    bool live = true;
    bool limited = false;
  };
  std::vector<Lane> ln(static_cast<std::size_t>(n_runs));
  const RunLayout layout{k, T, N};
  const std::string name = std::string(c.pd ? "pd" : "psmc") + (passive ? "(discrete, passive)" : "(discrete)");
  for (int l = 0; l < n_runs; ++l) {
    const LaneRun& r = runs[static_cast<std::size_t>(l)];
    Lane& L = ln[static_cast<std::size_t>(l)];
    L.book = std::make_unique<detail::RunBook>(*r.plant, r.sim, r.recorders, layout, name);
    L.sampler = std::make_unique<ReferenceSampler>(*r.reference, T);
    Eigen::VectorXd A(k);
    for (int i = 0; i < k; ++i)
      A[i] = r.params->oscillation.amplitude * (std::isfinite(r.params->Gamma[i]) ? r.params->Gamma[i] : r.model->Gamma[i]);
    L.chatter = OscillationDetector(A, r.params->oscillation.samples);
    L.r = Reference(k);
    L.cmd = Command(k);
    L.x = r.x0;
    L.limited = has_motor_limits(*r.model) && !passive;
  }
  const lanes::Kernels& kern = *chosen;
  const auto start = std::chrono::steady_clock::now();
  kern.reset(cm.view, c, st, x.get(), off);
  for (int l = 0; l < n_runs; ++l) ln[static_cast<std::size_t>(l)].live = off[l] == 0;
  bool interrupted = false;
  for (long n = 0; n <= N; ++n) {
    const double t = static_cast<double>(n) * T;
    // the references of sample n
    for (int l = 0; l < W; ++l) {
      Lane& L = ln[static_cast<std::size_t>(std::min(l, n_runs - 1))];
      if (l < n_runs) L.sampler->at_sample(n, L.r);
      for (int i = 0; i < k; ++i) q_d.at(static_cast<std::size_t>(i), l) = L.r.q_d[i], dq_d.at(static_cast<std::size_t>(i), l) = L.r.dq_d[i];
    }
    kern.update(cm.view, c, st, x.get(), q_d.get(), dq_d.get(), cmd);
    for (int l = 0; l < n_runs; ++l) {
      Lane& L = ln[static_cast<std::size_t>(l)];
      if (!L.live) continue;
      if (off[l]) {
        L.live = false;
        continue;
      }
      const Model& model = *runs[static_cast<std::size_t>(l)].model;
      Command& o = L.cmd;
      for (int i = 0; i < k; ++i) {
        const std::size_t row = static_cast<std::size_t>(i);
        o.tau_m[i] = tau_m.at(row, l), o.qbar[i] = cq.at(row, l), o.dqbar[i] = cdq.at(row, l), o.p[i] = cp.at(row, l);
        o.tau_r[i] = ctau_r.at(row, l), o.tau_c[i] = ctau_c.at(row, l), o.tau_t[i] = ctau_t.at(row, l);
        o.tau_I[i] = ctau_I.at(row, l);
      }
      o.nr_iterations = static_cast<int>(nr_it.at(0, l));
      o.nr_residual = nr_res.at(0, l);
      o.faults = kFaultNone;
      o.period_mismatch = false;
      // the anti-wind-up of the controller (conditional integration, docs/controllers.md)
      if (L.limited) {
        for (int i = 0; i < k; ++i) {
          const std::size_t row = static_cast<std::size_t>(i);
          const double d = cdtau_I.at(row, l);
          const double push = -model.B[i] * K_tauI.at(row, l) * d;
          if (!integral_pushes_beyond_limit(model, i, x.at(static_cast<std::size_t>(3 * k + i), l), o.tau_m[i], push))
            continue;
          tau_I.at(row, l) -= d;
          o.tau_I[i] = tau_I.at(row, l);
          o.tau_m[i] -= push;
          tau_m.at(row, l) = o.tau_m[i];
        }
      }
      // the chatter detector: when it fires, the scalar controller's fault and safe state
      if (L.chatter.update(o.tau_m)) {
        L.live = false;
        continue;
      }
      for (int e = 0; e < 4 * k; ++e) L.x[e] = x.at(static_cast<std::size_t>(e), l);
      L.book->record(n, t, L.x, L.r, o, kFaultNone);
      if (L.book->unhealthy()) L.live = false;
    }
    if (r0.sim.stop && r0.sim.stop->load(std::memory_order_relaxed)) {
      interrupted = n < N;
      break;
    }
    if (n < N) kern.advance(pm.view, tau_m.get(), x.get(), T, m);
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::vector<std::optional<SimResult>> out(static_cast<std::size_t>(n_runs));
  for (int l = 0; l < n_runs; ++l) {
    Lane& L = ln[static_cast<std::size_t>(l)];
    if (!L.live) continue;
    L.book->result().run_health.interrupted = interrupted;
    for (int e = 0; e < 4 * k; ++e) L.x[e] = x.at(static_cast<std::size_t>(e), l);
    out[static_cast<std::size_t>(l)] = L.book->finish(L.x, kFaultNone, wall / n_runs, 0);
  }
  return out;
}

}  // namespace psmc
