// The built-in recorders of a run (docs/simulator.md, "Recorders").
#include "psmc/sim/recorder.hpp"

#include "psmc/dynamics/flexible_joint.hpp"

namespace psmc {

std::vector<std::string> log_columns(int k) {
  static const char* names[kLogSignals] = {"qd", "q", "dq", "theta", "dtheta", "qbar", "p", "tau_r", "tau_t", "tau_m", "tau_m_cmd"};
  std::vector<std::string> cols{"t"};
  for (int i = 1; i <= k; ++i)
    for (const char* n : names) cols.push_back(std::string(n) + std::to_string(i));
  return cols;
}

void log_row(const Model& model, const SampleRecord& s, VecMut tau_t, double* row) {
  const int k = model.k;
  const Eigen::VectorXd& x = s.x;
  const Command& c = s.command;
  // τ_t of the plant state (eq. 5)
  transmission_torque(model, x.segment(0, k), x.segment(k, k), x.segment(2 * k, k), x.segment(3 * k, k), tau_t);
  row[0] = s.t;
  for (int j = 0; j < k; ++j) {
    double* v = row + 1 + kLogSignals * j;
    v[0] = s.reference.q_d[j];
    v[1] = x[j];
    v[2] = x[2 * k + j];
    v[3] = x[k + j];
    v[4] = x[3 * k + j];
    v[5] = c.qbar.size() > j ? c.qbar[j] : 0.0;
    v[6] = c.p.size() > j ? c.p[j] : 0.0;
    v[7] = c.tau_r.size() > j ? c.tau_r[j] : 0.0;
    v[8] = tau_t[j];
    v[9] = s.tau_m_applied[j];
    v[10] = c.tau_m[j];
  }
}

void SampleTrace::resize(long n_samples, int k) {
  q_d.setZero(n_samples, k);
  q.setZero(n_samples, k);
  dq.setZero(n_samples, k);
  tau_m.setZero(n_samples, k);
  tau_m_cmd.setZero(n_samples, k);
  nr_iterations.assign(static_cast<std::size_t>(n_samples), 0);
}

LogRecorder::LogRecorder(const Model& model, int every)
    : model_(&model), every_(every), tau_t_(Eigen::VectorXd::Zero(model.k)) {
  log_.k = model.k;
}

void LogRecorder::begin(const RunLayout& run) {
  // one row per `every` samples, sample 0 included
  log_.k = run.k;
  log_.rows = run.last_sample / every_ + 1;
  log_.values.assign(static_cast<std::size_t>(log_.rows * log_.cols()), 0.0);
}

void LogRecorder::record(const SampleRecord& s) {
  if (s.n % every_ != 0) return;
  log_row(*model_, s, tau_t_, log_.values.data() + (s.n / every_) * log_.cols());
}

LogStreamRecorder::LogStreamRecorder(const Model& model, int every, Sink sink)
    : model_(&model), every_(every), sink_(std::move(sink)), tau_t_(Eigen::VectorXd::Zero(model.k)),
      row_(static_cast<std::size_t>(1 + kLogSignals * model.k), 0.0) {}

void LogStreamRecorder::record(const SampleRecord& s) {
  if (s.n % every_ != 0) return;
  log_row(*model_, s, tau_t_, row_.data());
  sink_(row_.data(), static_cast<int>(row_.size()));
}

void TraceRecorder::begin(const RunLayout& run) {
  trace_.T = run.T;
  trace_.resize(run.last_sample + 1, run.k);
}

void TraceRecorder::record(const SampleRecord& s) {
  const int k = trace_.k();
  const auto q = s.x.segment(0, k), dq = s.x.segment(2 * k, k);
  trace_.q_d.row(s.n) = s.reference.q_d.transpose();
  trace_.q.row(s.n) = q.transpose();
  trace_.dq.row(s.n) = dq.transpose();
  trace_.tau_m.row(s.n) = s.tau_m_applied.transpose();
  trace_.tau_m_cmd.row(s.n) = s.command.tau_m.transpose();
  trace_.nr_iterations[static_cast<std::size_t>(s.n)] = s.command.nr_iterations;
}

}  // namespace psmc
