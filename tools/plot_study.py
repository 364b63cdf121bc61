#!/usr/bin/env python3
"""Figures of a study folder (`psmc sweep`, docs/studies.md).

Usage: plot_study.py STUDY_DIR METRIC

Reads STUDY_DIR/study.json and STUDY_DIR/results.csv and writes, PNG and SVG:
  STUDY_DIR/plot_METRIC          two or more grid axes: a heatmap of METRIC's median over the draws
                                 (and any further axes) on the first two axes, cells with a run that
                                 faulted, diverged, was refused or invalid marked with its status
                                 letter; one axis: METRIC against it; no axis: the draws' histogram
  STUDY_DIR/plot_METRIC_cdf      Monte Carlo studies: the CDF of METRIC over the draws per grid point
  STUDY_DIR/plot_ok_fraction     Monte Carlo studies: the fraction of runs with status ok per point
Exit status 2 when STUDY_DIR has no study or METRIC is not a column of results.csv.
"""
import csv
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from psmc_csv import save_figure  # noqa: E402

MARK = {"faulted": "F", "diverged": "D", "refused": "R", "invalid": "I"}


def number(text):
    try:
        return float(text)
    except ValueError:
        return math.nan


def median(values):
    v = sorted(x for x in values if not math.isnan(x))
    if not v:
        return math.nan
    n = len(v)
    return v[n // 2] if n % 2 else 0.5 * (v[n // 2 - 1] + v[n // 2])


def save(fig, directory, stem):
    fig.tight_layout()
    for ext in ("png", "svg"):
        save_figure(fig, os.path.join(directory, f"{stem}.{ext}"), dpi=110)
    plt.close(fig)
    return 2


def main(argv):
    if len(argv) != 3:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    directory, metric = argv[1], argv[2]
    try:
        with open(os.path.join(directory, "study.json")) as f:
            study = json.load(f)["study"]
        with open(os.path.join(directory, "results.csv"), newline="") as f:
            rows = list(csv.DictReader(f))
    except (OSError, KeyError, ValueError) as e:
        print(f"psmc sweep: {directory}: no study to plot ({e})", file=sys.stderr)
        return 2
    if not rows or metric not in rows[0]:
        print(f"psmc sweep: {directory}/results.csv has no column '{metric}'", file=sys.stderr)
        return 2
    axes = [a["key"] for a in study.get("grid", [])]
    values = [a["values"] for a in study.get("grid", [])]
    title = f"{study.get('name', '')}: {metric}"
    count = 0
    if len(axes) >= 2:
        x_vals, y_vals = values[0], values[1]
        cells = {}
        for r in rows:
            cells.setdefault((r[axes[0]], r[axes[1]]), []).append(r)
        grid = [[median(number(r[metric]) for r in cells.get((x, y), []) if r["status"] == "ok") for x in x_vals]
                for y in y_vals]
        fig, ax = plt.subplots(figsize=(1.2 * len(x_vals) + 3, 0.8 * len(y_vals) + 2))
        im = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis")
        fig.colorbar(im, ax=ax, label=metric)
        for j, y in enumerate(y_vals):
            for i, x in enumerate(x_vals):
                bad = sorted({MARK[r["status"]] for r in cells.get((x, y), []) if r["status"] in MARK})
                v = grid[j][i]
                label = ("" if math.isnan(v) else f"{v:.3g}") + (" " + "".join(bad) if bad else "")
                ax.text(i, j, label, ha="center", va="center", color="white" if not bad else "red", fontsize=8)
        ax.set_xticks(range(len(x_vals)), x_vals)
        ax.set_yticks(range(len(y_vals)), y_vals)
        ax.set_xlabel(axes[0])
        ax.set_ylabel(axes[1])
        ax.set_title(title + " (median over the ok draws)", fontsize=9)
        fig.text(0.01, 0.01, "red letters: a run of the cell F faulted, D diverged, R was refused, I was invalid",
                 fontsize=7)
        count += save(fig, directory, f"plot_{metric}")
    elif len(axes) == 1:
        fig, ax = plt.subplots(figsize=(7, 4))
        xs = values[0]
        med = [median(number(r[metric]) for r in rows if r[axes[0]] == x and r["status"] == "ok") for x in xs]
        ax.plot(range(len(xs)), med, "o-")
        ax.set_xticks(range(len(xs)), xs)
        ax.set_xlabel(axes[0])
        ax.set_ylabel(metric)
        ax.set_title(title + " (median over draws)", fontsize=9)
        ax.grid(True, alpha=0.3)
        count += save(fig, directory, f"plot_{metric}")
    else:
        fig, ax = plt.subplots(figsize=(7, 4))
        ax.hist([number(r[metric]) for r in rows if r["status"] == "ok"], bins=30)
        ax.set_xlabel(metric)
        ax.set_ylabel("runs")
        ax.set_title(title, fontsize=9)
        count += save(fig, directory, f"plot_{metric}")
    if int(study.get("draws", 1)) > 1:
        points = sorted({int(r["point"]) for r in rows})
        label = {}
        for r in rows:
            label[int(r["point"])] = ", ".join(f"{a}={r[a]}" for a in axes) or "all runs"
        fig, ax = plt.subplots(figsize=(7, 4.5))
        for p in points:
            v = sorted(x for x in (number(r[metric]) for r in rows if int(r["point"]) == p and r["status"] == "ok")
                       if not math.isnan(x))
            if v:
                ax.step(v, [(i + 1) / len(v) for i in range(len(v))], where="post", label=label[p])
        ax.set_xlabel(metric)
        ax.set_ylabel("fraction of ok draws ≤ x")
        ax.set_title(title + ": distribution over the draws", fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
        count += save(fig, directory, f"plot_{metric}_cdf")
        fig, ax = plt.subplots(figsize=(7, 4))
        frac = [sum(1 for r in rows if int(r["point"]) == p and r["status"] == "ok") /
                max(1, sum(1 for r in rows if int(r["point"]) == p)) for p in points]
        ax.bar(range(len(points)), frac)
        ax.set_xticks(range(len(points)), [label[p] for p in points], rotation=30, ha="right", fontsize=7)
        ax.set_ylim(0, 1.05)
        ax.set_ylabel("fraction of runs ok")
        ax.set_title(f"{study.get('name', '')}: runs that stayed ok", fontsize=9)
        count += save(fig, directory, "plot_ok_fraction")
    print(f"wrote {count} figures to {directory}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
