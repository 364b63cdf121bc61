#!/usr/bin/env python3
"""Figures of any run folder (`psmc plot RUN_DIR [--out DIR]`, docs/plots.md).

Usage: plot_run.py RUN_DIR OUT_DIR

For every run in RUN_DIR/metrics.json whose log RUN_DIR/NAME.csv exists, writes PNG and SVG
figures to OUT_DIR:
  NAME_positions   q and q_d per joint
  NAME_qbar        q̄ (eq. 7) against q, and the proxy p
  NAME_velocities  q̇ and θ̇
  NAME_torques     τ_r, τ_t, the applied and the commanded τ_m, with ±Γ dashed
  NAME_interaction contact force and contact point speed (interaction runs: NAME_force.csv)
The first fault and the first divergence are marked on every panel. Exit status 2 when RUN_DIR
holds no run (no metrics.json, or none of its runs has a log).
"""
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from psmc_csv import read_csv, save_figure  # noqa: E402

MAX_POINTS = 20000  # longer logs are plotted every n-th row


def joints(log):
    k = 0
    while f"q{k + 1}" in log:
        k += 1
    return k


def thin(values, step):
    return values[::step]


def save_png_and_svg(fig, out_dir, stem):
    """OUT_DIR/STEM.png and .svg (written atomically), then the figure is closed; returns the paths."""
    fig.tight_layout()
    written = []
    for ext in ("png", "svg"):
        path = os.path.join(out_dir, f"{stem}.{ext}")
        save_figure(fig, path, dpi=110)
        written.append(path)
    plt.close(fig)
    return written


def mark_events(ax, run):
    """Vertical lines at the first fault and the first divergence."""
    for key, colour, label in (("fault_time_s", "tab:orange", "fault"), ("divergence_time_s", "tab:red", "diverged")):
        t = run.get(key)
        if t is not None:
            ax.axvline(t, color=colour, linestyle=":", linewidth=1.2, label=label)


def panel_figure(name, run, log, k, step, out_dir, title, series, ylabel, gamma=None):
    """One figure with a panel per joint: series = [(column prefix, label, style), ...]."""
    t = thin(log["t"], step)
    fig, axes = plt.subplots(k, 1, sharex=True, figsize=(8, 1.6 * k + 1.0), squeeze=False)
    for j in range(k):
        ax = axes[j][0]
        for prefix, label, style in series:
            col = f"{prefix}{j + 1}"
            if col in log:
                ax.plot(t, thin(log[col], step), style, label=label, linewidth=1.0)
        if gamma is not None and j < len(gamma) and gamma[j] is not None and math.isfinite(gamma[j]):
            for s in (1, -1):
                ax.axhline(s * gamma[j], color="grey", linestyle="--", linewidth=0.8, label="±Γ" if s > 0 else None)
        mark_events(ax, run)
        ax.set_ylabel(f"{ylabel}\njoint {j + 1}", fontsize=8)
        ax.grid(True, alpha=0.3)
    axes[0][0].legend(loc="upper right", fontsize=7, ncol=3)
    axes[-1][0].set_xlabel("t [s]")
    fig.suptitle(f"{name}: {title} ({run.get('controller', '')}, status {run.get('status', '?')})", fontsize=10)
    return save_png_and_svg(fig, out_dir, f"{name}_{title.split()[0].lower()}")


def interaction_figure(name, run, force, step, out_dir):
    t = thin(force["t"], step)
    n_items = sum(1 for c in force if c.startswith("force"))
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(8, 5), squeeze=False)
    for i in range(1, n_items + 1):
        axes[0][0].plot(t, thin(force[f"force{i}"], step), label=f"item {i}", linewidth=1.0)
        if f"speed{i}" in force:
            axes[1][0].plot(t, thin(force[f"speed{i}"], step), label=f"item {i}", linewidth=1.0)
    axes[0][0].set_ylabel("contact force [N]")
    axes[1][0].set_ylabel("point speed [m/s]")
    axes[1][0].set_xlabel("t [s]")
    for ax in (axes[0][0], axes[1][0]):
        mark_events(ax, run)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=7)
    fig.suptitle(f"{name}: interaction ({run.get('controller', '')}, status {run.get('status', '?')})", fontsize=10)
    return save_png_and_svg(fig, out_dir, f"{name}_interaction")


def main(argv):
    if len(argv) != 3:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    run_dir, out_dir = argv[1], argv[2]
    metrics_path = os.path.join(run_dir, "metrics.json")
    if not os.path.isfile(metrics_path):
        print(f"psmc plot: {run_dir}: no metrics.json: not the output folder of psmc run or psmc paper", file=sys.stderr)
        return 2
    with open(metrics_path) as f:
        runs = json.load(f).get("runs", {})
    names = [n for n in runs if os.path.isfile(os.path.join(run_dir, f"{n}.csv"))]
    if not names:
        print(f"psmc plot: {run_dir}: metrics.json lists no run whose log NAME.csv is there", file=sys.stderr)
        return 2
    os.makedirs(out_dir, exist_ok=True)
    count = 0
    for name in names:
        run = runs[name]
        log = read_csv(os.path.join(run_dir, f"{name}.csv"))
        k = joints(log)
        step = max(1, len(log["t"]) // MAX_POINTS)
        gamma = run.get("Gamma")
        figures = [
            ("positions q, q_d", [("q", "q", "-"), ("qd", "q_d", "k--")], "rad", None),
            ("qbar q̄, q, proxy", [("q", "q", "-"), ("qbar", "q̄", "-"), ("p", "proxy p", ":")], "rad", None),
            ("velocities q̇, θ̇", [("dq", "q̇", "-"), ("dtheta", "θ̇", "-")], "rad/s", None),
            ("torques τ_r, τ_t, τ_m", [("tau_r", "τ_r", "-"), ("tau_t", "τ_t", "-"), ("tau_m", "τ_m applied", "-"),
                                       ("tau_m_cmd", "τ_m commanded", ":")], "N m", gamma),
        ]
        for title, series, unit, g in figures:
            count += len(panel_figure(name, run, log, k, step, out_dir, title, series, unit, g))
        force_path = os.path.join(run_dir, f"{name}_force.csv")
        if os.path.isfile(force_path):
            count += len(interaction_figure(name, run, read_csv(force_path), step, out_dir))
    print(f"wrote {count} figures for {len(names)} run(s) to {out_dir}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
