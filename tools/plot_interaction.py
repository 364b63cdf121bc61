#!/usr/bin/env python3
"""Draws the interaction figure of `psmc paper` (docs/interaction.md).

usage: plot_interaction.py DIR

Reads DIR/{wall,push,clamp}_{pd,pid,psmc,tomei}.csv (the simulator's log) and the matching
*_force.csv (t, force1: the contact force magnitude at every sample) and writes
DIR/fig_interaction.png: one column per scenario; rows: the position of the joint the
interaction loads most (with the reference), the contact force, and that joint's motor torque.
Torques are clipped to +-80 N m so that a diverging torque loop does not flatten the others
(the table of report.md has the true peaks). Exit status 0 on success.
"""
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from psmc_csv import read_csv, save_figure  # noqa: E402

EXPERIMENTS = [("wall", 1, "wall: arm into a wall, reference returns at 2.5 s"),
               ("push", 2, "push: 60 N half-sine on the forearm at 1.0 s"),
               ("clamp", 1, "clamp: forearm held 0.8-2.5 s")]
STYLES = [("pd", "PD", "black", "-"), ("pid", "PID", "tab:orange", "--"),
          ("psmc", "PSMC λ=0.1 (same K_I)", "tab:blue", "-"), ("tomei", "Tomei", "tab:gray", ":")]
TAU_CLIP = 80.0


def decimate(data, every=4):
    """Every 4th sample: 4 ms is plenty for the eye and keeps the figure quick to draw."""
    return {k: v[::every] for k, v in data.items()}


def main(argv):
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    directory = argv[1]
    fig, axes = plt.subplots(3, len(EXPERIMENTS), figsize=(15, 9), squeeze=False)
    drawn = 0
    for c, (exp, joint, title) in enumerate(EXPERIMENTS):
        for suffix, label, colour, style in STYLES:
            path = os.path.join(directory, f"{exp}_{suffix}.csv")
            fpath = os.path.join(directory, f"{exp}_{suffix}_force.csv")
            if not (os.path.exists(path) and os.path.exists(fpath)):
                continue
            d, f = decimate(read_csv(path)), decimate(read_csv(fpath))
            axes[0][c].plot(d["t"], d[f"q{joint}"], color=colour, linestyle=style, linewidth=1.2, label=label)
            axes[1][c].plot(f["t"], f["force1"], color=colour, linestyle=style, linewidth=1.2, label=label)
            tau = [max(-TAU_CLIP, min(TAU_CLIP, v)) for v in d[f"tau_m{joint}"]]
            axes[2][c].plot(d["t"], tau, color=colour, linestyle=style, linewidth=1.0, label=label)
            ref = d
            drawn += 1
        if drawn:
            axes[0][c].plot(ref["t"], ref[f"qd{joint}"], color="red", linewidth=1.0, label="reference", zorder=0)
        axes[0][c].set_title(title, fontsize=10)
        axes[0][c].set_ylabel(f"q{joint} [rad]")
        axes[1][c].set_ylabel("contact force [N]")
        axes[2][c].set_ylabel(f"τ_m{joint} [N·m] (clipped ±{TAU_CLIP:.0f})")
        axes[2][c].set_xlabel("time [s]")
        for r in range(3):
            axes[r][c].grid(True, alpha=0.3)
    if drawn == 0:
        print(f"plot_interaction.py: no interaction logs in {directory}", file=sys.stderr)
        return 1
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", ncol=len(labels), frameon=False, fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    save_figure(fig, os.path.join(directory, "fig_interaction.png"), dpi=100)
    plt.close(fig)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
