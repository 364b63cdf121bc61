#!/usr/bin/env python3
"""Figures of a study folder (`psmc sweep`, docs/studies.md).

Usage: plot_study.py STUDY_DIR METRIC [--versus KEY=VALUE]

Reads STUDY_DIR/study.json and STUDY_DIR/results.csv and writes, PNG and SVG:
  STUDY_DIR/plot_METRIC          two or more grid axes: a heatmap of METRIC's median over the draws
                                 on the first two axes, one panel per combination of the further
                                 axes' values, cells with a run that faulted, diverged, was refused or
                                 invalid marked with its status letter; one axis: METRIC against it;
                                 no axis: the draws' histogram
  STUDY_DIR/plot_METRIC_versus   with --versus KEY=VALUE (KEY a third or later grid axis): per other
                                 value of KEY, the heatmap of METRIC minus METRIC of the same cell with
                                 KEY=VALUE (negative: less than the reference)
  STUDY_DIR/plot_METRIC_cdf      Monte Carlo studies: the CDF of METRIC over the draws per grid point
  STUDY_DIR/plot_ok_fraction     Monte Carlo studies: the fraction of runs with status ok per point
Exit status 2 when STUDY_DIR has no study, METRIC is not a column of results.csv or --versus names
no third or later axis and one of its values.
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


def facets(axes, values, fixed=()):
    """Every combination of the values of the axes after the first two (except those in fixed),
    as a list of dicts {axis: value}; one empty dict when there are none."""
    combos = [{}]
    for a, vals in zip(axes[2:], values[2:]):
        if a in fixed:
            continue
        combos = [dict(c, **{a: v}) for c in combos for v in vals]
    return combos


def cell_median(rows, metric):
    return median(number(r[metric]) for r in rows if r["status"] == "ok")


def heatmap_panel(ax, fig, grid, marks, x_vals, y_vals, axes, label, diverging):
    """One heatmap on ax: grid[y][x] with its values written in the cells and status letters."""
    finite = [abs(v) for row in grid for v in row if not math.isnan(v)]
    scale = max(finite) if finite else 1.0
    kw = dict(cmap="RdBu_r", vmin=-scale, vmax=scale) if diverging else dict(cmap="viridis")
    im = ax.imshow(grid, origin="lower", aspect="auto", **kw)
    fig.colorbar(im, ax=ax, label=label)
    for j in range(len(y_vals)):
        for i in range(len(x_vals)):
            v, bad = grid[j][i], marks[j][i]
            text = ("" if math.isnan(v) else f"{v:.3g}") + (" " + "".join(bad) if bad else "")
            colour = "red" if bad else ("black" if diverging else "white")
            ax.text(i, j, text, ha="center", va="center", color=colour, fontsize=7)
    ax.set_xticks(range(len(x_vals)), x_vals, fontsize=7)
    ax.set_yticks(range(len(y_vals)), y_vals, fontsize=7)
    ax.set_xlabel(axes[0])
    ax.set_ylabel(axes[1])


def heatmaps(rows, axes, values, metric, versus, directory, title):
    """The heatmap figure(s) of a study with two or more axes; returns the files written."""
    x_vals, y_vals = values[0], values[1]

    def select(fixed):
        return [r for r in rows if all(r[a] == v for a, v in fixed.items())]

    def cells(sub):
        by = {}
        for r in sub:
            by.setdefault((r[axes[0]], r[axes[1]]), []).append(r)
        return by

    def marks(by):
        return [[sorted({MARK[r["status"]] for r in by.get((x, y), []) if r["status"] in MARK}) for x in x_vals]
                for y in y_vals]

    def figure(panels, stem, label, diverging, note):
        n = len(panels)
        fig, axs = plt.subplots(1, n, figsize=(n * (1.0 * len(x_vals) + 3), 0.6 * len(y_vals) + 2.2), squeeze=False)
        for ax, (name, grid, mk) in zip(axs[0], panels):
            heatmap_panel(ax, fig, grid, mk, x_vals, y_vals, axes, label, diverging)
            ax.set_title(name, fontsize=8)
        fig.suptitle(title + note, fontsize=9)
        fig.text(0.01, 0.01, "red letters: a run of the cell F faulted, D diverged, R was refused, I was invalid",
                 fontsize=7)
        return save(fig, directory, stem)

    def name_of(fixed):
        return ", ".join(f"{a}={v}" for a, v in fixed.items()) or "all runs"

    panels = []
    for fixed in facets(axes, values):
        by = cells(select(fixed))
        grid = [[cell_median(by.get((x, y), []), metric) for x in x_vals] for y in y_vals]
        panels.append((name_of(fixed), grid, marks(by)))
    count = figure(panels, f"plot_{metric}", metric, False, " (median over the ok draws)")
    if not versus:
        return count
    key, ref = versus
    panels = []
    for fixed in facets(axes, values, fixed=(key,)):
        ref_by = cells(select(dict(fixed, **{key: ref})))
        for other in values[axes.index(key)]:
            if other == ref:
                continue
            by = cells(select(dict(fixed, **{key: other})))
            grid = [[cell_median(by.get((x, y), []), metric) - cell_median(ref_by.get((x, y), []), metric)
                     for x in x_vals] for y in y_vals]
            mk = [[sorted(set(a) | set(b)) for a, b in zip(ra, rb)] for ra, rb in zip(marks(by), marks(ref_by))]
            panels.append((name_of(dict(fixed, **{key: other})) + f" minus {key}={ref}", grid, mk))
    return count + figure(panels, f"plot_{metric}_versus", f"{metric} minus the reference", True,
                          f": difference to {key}={ref} (negative: less)")


def main(argv):
    versus = None
    if len(argv) == 5 and argv[3] == "--versus" and "=" in argv[4]:
        versus = tuple(argv[4].split("=", 1))
    elif len(argv) != 3:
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
    if versus and (versus[0] not in axes[2:] or versus[1] not in values[axes.index(versus[0])]):
        print(f"psmc sweep: --versus {versus[0]}={versus[1]}: expected a third or later grid axis of the study "
              f"({', '.join(axes[2:]) or 'it has none'}) and one of its values", file=sys.stderr)
        return 2
    title = f"{study.get('name', '')}: {metric}"
    count = 0
    if len(axes) >= 2:
        count += heatmaps(rows, axes, values, metric, versus, directory, title)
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
