#pragma once
// The paper's experiments (docs/method.md §8) as data, and the numbers the report of `psmc paper`
// derives from them: extra per-joint measures that are not in metrics.json, and the verdict on
// each claim of the paper's §4.2, computed from the metrics so that it stays true when the
// numbers change. No files are read or written here (the report writer is experiments/report.hpp).
#include <optional>
#include <string>
#include <vector>

#include "psmc/control/controller.hpp"
#include "psmc/analysis/metrics.hpp"
#include "psmc/experiments/batch.hpp"
#include "psmc/experiments/scenario.hpp"

namespace psmc {

/// The nine runs of `psmc paper`, in report order: step_{pd, psmc_lambda0.1, psmc_lambda0.5,
/// psmc_lambda1, tomei} of step.yaml (experiment "step", Fig. 5), then sine_{pd, psmc_lambda0.1,
/// psmc_lambda0.5, tomei} of sine.yaml ("sine", Fig. 6–8); the overrides are name=…,
/// controller.kind=… and, for PSMC, controller.lambda=… (all joints).
const std::vector<ExperimentRun>& paper_runs();

/// Per-joint measures of the report beyond docs/method.md §9 (all on the controller samples; W, n_e and
/// the band as in compute_metrics).
struct PaperJointExtras {
  double rms_error_before_event = 0.0;      ///< RMS of q_d − q over the samples n < n_e [rad] (0 if none)
  std::optional<int> error_crossings;       ///< sign changes of e = q_d − q over W, ignoring |e| ≤ band·|J| (null where J = 0)
  double tau_m_variation_after_event = 0.0; ///< Σ |τ_m(n) − τ_m(n−1)| over n ∈ W [N m] (total variation)
};

/// Extras of every joint of one run; empty when spec.event_time < 0.
std::vector<PaperJointExtras> paper_extras(const SampleTrace& trace, const MetricsSpec& spec);

/// One finished run of the paper with everything the report needs: the batch's outcome and the
/// extras of its trace (paper_extras).
struct PaperOutcome : ExperimentOutcome {
  std::vector<PaperJointExtras> extras;
};

/// The outcome of a paper run with its extras computed (the outcome is moved from).
PaperOutcome paper_outcome(ExperimentOutcome&& o);

/// Thresholds of the claim verdicts (stated in the report next to each verdict).
struct ClaimThresholds {
  double overdamped_overshoot_pct = 2.0;  ///< overshoot ≤ this (the settling band) counts as none
  double similar_ratio = 1.25;            ///< RMS ratios within [1/r, r] count as "similar"
  double much_smaller_ratio = 0.5;        ///< "much smaller" means ≤ this fraction of PD's
};

enum class Verdict { supported, partly, not_supported, not_evaluated };

/// "supported", "partly supported", "not supported", "not evaluated".
std::string to_string(Verdict v);

/// The verdict on one claim of the paper's §4.2, with the numbers behind it.
struct Claim {
  int number = 0;              ///< 1..5
  std::string statement;       ///< the paper's claim in one sentence
  std::string figure;          ///< the figure that shows it, e.g. "fig5_step.png"
  Verdict verdict = Verdict::not_evaluated;
  std::string rule;            ///< how the verdict is decided, in words
  std::vector<std::string> evidence;  ///< one line per fact, numbers inline
};

/// Decides the five claims from the outcomes (matched by run name; a claim whose runs are
/// missing is not_evaluated).
std::vector<Claim> assess_claims(const std::vector<PaperOutcome>& outcomes, const ClaimThresholds& th = {});

/// The outcome of a run by name, or nullptr.
const PaperOutcome* find_outcome(const std::vector<PaperOutcome>& outcomes, const std::string& name);

}  // namespace psmc
