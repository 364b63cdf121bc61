#!/usr/bin/env python3
"""Draws the paper's Fig. 5-8 from the CSV logs `psmc paper` writes.

usage: plot_paper.py DIR

Reads DIR/step_*.csv and DIR/sine_*.csv (header: t, then per joint i qd{i} q{i} dq{i} theta{i}
dtheta{i} qbar{i} p{i} tau_r{i} tau_t{i} tau_m{i}) and writes DIR/fig5_step, fig6_positions,
fig7_velocities and fig8_torques, each as .png and .svg: one panel per joint, one line per
controller, styled after the paper's captions (reference red; PD solid with squares; PSMC
lambda = 0.1 solid with stars, 0.5 dash-dot with triangles, 1.0 dashed with circles). Tomei,
which the paper does not show, is dotted with crosses. Exit status 0 on success.
"""
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from psmc_csv import read_csv, save_figure  # noqa: E402

# controller suffix of the run name -> (label, colour, line style, marker)
STYLES = [
    ("pd", "PD", "black", "-", "s"),
    ("psmc_lambda0.1", "PSMC λ=0.1", "tab:blue", "-", "*"),
    ("psmc_lambda0.5", "PSMC λ=0.5", "tab:green", "-.", "^"),
    ("psmc_lambda1", "PSMC λ=1.0", "tab:purple", "--", "o"),
    ("tomei", "Tomei", "tab:gray", ":", "x"),
]
JOINT_NAMES = ["joint 1 (shoulder flexion)", "joint 2 (shoulder abduction)",
               "joint 3 (upper-arm rotation)", "joint 4 (elbow flexion)"]
MARKERS_PER_LINE = 10


def joints_of(data):
    return sum(1 for k in data if k.startswith("qd"))


def load_runs(directory, experiment):
    """[(label, colour, style, marker, data)] in the paper's order, only the runs present."""
    runs = []
    for suffix, label, colour, style, marker in STYLES:
        path = os.path.join(directory, f"{experiment}_{suffix}.csv")
        if os.path.exists(path):
            runs.append((label, colour, style, marker, read_csv(path)))
    return runs


def figure(runs, signal, ylabel, title, with_reference, xlim, out_base, inset=None):
    """One panel per joint; `signal` is the column prefix (q, dq, tau_m). inset: (t0, t1), a
    zoomed copy of the panel over that time window in its upper right corner."""
    k = joints_of(runs[0][4])
    ncols = 2
    nrows = (k + ncols - 1) // ncols
    fig, axes = plt.subplots(nrows, ncols, figsize=(12, 3.9 * nrows), sharex=True, squeeze=False)
    for j in range(k):
        ax = axes[j // ncols][j % ncols]
        for i, (label, colour, style, marker, d) in enumerate(runs):
            t = d["t"]
            n = len(t)
            every = max(1, n // MARKERS_PER_LINE)
            # stagger the markers of the lines so they do not sit on top of each other
            start = (i * every) // (len(runs) + 1)
            ax.plot(t, d[f"{signal}{j + 1}"], color=colour, linestyle=style, linewidth=1.3, marker=marker,
                    markersize=6 if marker != "*" else 8, markevery=(start, every), markerfacecolor="none",
                    label=label)
        if with_reference:
            d = runs[0][4]
            ax.plot(d["t"], d[f"qd{j + 1}"], color="red", linewidth=1.1, label="reference", zorder=0)
        ax.set_title(JOINT_NAMES[j] if j < len(JOINT_NAMES) else f"joint {j + 1}", fontsize=10)
        ax.set_ylabel(ylabel)
        ax.set_xlim(*xlim)
        ax.grid(True, alpha=0.3)
        if inset is not None:
            draw_inset(ax, runs, signal, j, inset)
        if j // ncols == nrows - 1:
            ax.set_xlabel("time [s]")
    for j in range(k, nrows * ncols):
        axes[j // ncols][j % ncols].set_visible(False)
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", ncol=len(labels), frameon=False, fontsize=10,
               bbox_to_anchor=(0.5, 1.0))
    fig.suptitle(title, y=1.04, fontsize=12)
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    for ext in ("png", "svg"):
        save_figure(fig, f"{out_base}.{ext}", dpi=130, bbox_inches="tight")
    plt.close(fig)


def draw_inset(ax, runs, signal, j, window):
    """Zoom of one panel over the time window (no markers), upper right."""
    sub = ax.inset_axes([0.6, 0.52, 0.38, 0.44])
    lo, hi = float("inf"), float("-inf")
    for label, colour, style, marker, d in runs:
        t = d["t"]
        i0 = next((i for i, v in enumerate(t) if v >= window[0]), 0)
        i1 = next((i for i, v in enumerate(t) if v > window[1]), len(t))
        y = d[f"{signal}{j + 1}"][i0:i1]
        sub.plot(t[i0:i1], y, color=colour, linestyle=style, linewidth=1.0)
        if label != "Tomei":
            lo, hi = min(lo, min(y)), max(hi, max(y))
    pad = 0.08 * (hi - lo) if hi > lo else 1.0
    sub.set_ylim(lo - pad, hi + pad)
    sub.set_xlim(*window)
    sub.tick_params(labelsize=7)
    sub.grid(True, alpha=0.3)
    sub.set_title("zoom (Tomei clipped)" if any(r[0] == "Tomei" for r in runs) else "zoom", fontsize=7, pad=2)


def main(argv):
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    directory = argv[1]
    step = load_runs(directory, "step")
    sine = load_runs(directory, "sine")
    if not step or not sine:
        print(f"plot_paper.py: no step_*.csv or sine_*.csv in {directory}", file=sys.stderr)
        return 1
    t_step = (0.0, step[0][4]["t"][-1])
    t_sine = (0.0, sine[0][4]["t"][-1])
    figure(step, "q", "q [rad]", "Fig. 5: step response, link positions", True, t_step,
           os.path.join(directory, "fig5_step"))
    figure(sine, "q", "q [rad]", "Fig. 6: sine tracking with a +0.6 rad jump at 2.7 s, link positions", True, t_sine,
           os.path.join(directory, "fig6_positions"))
    figure(sine, "dq", "q̇ [rad/s]", "Fig. 7: link velocities", False, t_sine,
           os.path.join(directory, "fig7_velocities"))
    figure(sine, "tau_m", "τ_m [N·m]", "Fig. 8: motor torques (inset: the 0.25 s after the jump)", False, t_sine,
           os.path.join(directory, "fig8_torques"), inset=(2.68, 2.95))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
