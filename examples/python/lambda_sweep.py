#!/usr/bin/env python3
"""A λ sweep of the paper's step experiment (docs/method.md §8, Fig. 5) with psmc.run.

Every joint of compact4 steps from 0 to 0.5 rad at t = 0.1 s; PSMC runs with several sliding time
constants λ (the sliding error of eq. 14; below saturation the proxy follows q_d through the lag
1/(1 + λs), docs/method.md §3), and the PD controller of the same gains for comparison. The scenario is a dict with
the structure of scenarios/step.yaml. Writes OUT/lambda_sweep.png (joint 1's position and motor
torque) and prints the rise, settling and overshoot of each run from its metrics.
With --check (the test) it asserts that on every joint a larger λ rises more slowly and overshoots
no more.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/lambda_sweep.py out/lambda_sweep
"""
import argparse
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import psmc  # noqa: E402

STEP = 0.5  # [rad]
T_STEP = 0.1  # [s]


def scenario(duration, kind, lam=None):
    controller = {"kind": kind}
    if lam is not None:
        controller["lambda"] = lam
    return {"name": f"{kind}_{lam}" if lam is not None else kind, "controller": controller,
            "reference": {"all": {"type": "step", "time": T_STEP, "size": STEP}}, "duration": duration}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", help="output directory")
    ap.add_argument("--duration", type=float, default=3.0, help="run length [s] (default 3)")
    ap.add_argument("--lambdas", type=float, nargs="+", default=[0.05, 0.1, 0.5, 1.0])
    ap.add_argument("--check", action="store_true", help="assert the runs behave as the paper describes (tests)")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)

    runs = [(f"PSMC λ = {lam:g} s", psmc.run(scenario(args.duration, "psmc", lam))) for lam in args.lambdas]
    runs.append(("PD", psmc.run(scenario(args.duration, "pd"))))

    fig, (ax_q, ax_tau) = plt.subplots(2, 1, sharex=True, figsize=(7, 6))
    t = runs[0][1].column("t")
    ax_q.plot(t, runs[0][1].column("qd1"), "k:", label="q_d")
    for label, r in runs:
        ax_q.plot(r.column("t"), r.column("q1"), label=label)
        ax_tau.plot(r.column("t"), r.column("tau_m1"), label=label)
    ax_q.set_ylabel("q1 [rad]")
    ax_tau.set_ylabel("τ_m,1 [N m]")
    ax_tau.set_xlabel("t [s]")
    ax_q.legend(fontsize=8)
    ax_q.set_title("compact4, every joint steps 0 → 0.5 rad (joint 1 shown)")
    fig.tight_layout()
    png = os.path.join(args.out, "lambda_sweep.png")
    fig.savefig(png, dpi=100)
    print(f"wrote {png}")

    # the metrics of each run (docs/method.md §9), joint 1
    print(f"{'run':<18} {'status':<8} {'rise [s]':>9} {'settling [s]':>13} {'overshoot [%]':>14} {'peak tau_m [N m]':>17}")
    for label, r in runs:
        j = r.metrics["joints"][0]
        settle = f"{j['settling_time_s']:13.3f}" if j["settling_time_s"] is not None else f"{'not settled':>13}"
        rise = f"{j['rise_time_s']:9.3f}" if j["rise_time_s"] is not None else f"{'-':>9}"
        print(f"{label:<18} {r.status:<8} {rise} {settle} {j['overshoot_pct']:14.1f} {j['peak_tau_m']:17.2f}")

    if args.check:
        assert os.path.getsize(png) > 10_000, "the figure is missing or empty"
        assert all(r.status == "ok" for _, r in runs), [r.status for _, r in runs]
        # a larger λ makes the proxy follow the reference more slowly (1/(1 + λs), eq. 14): on every joint
        # the rise is slower and the overshoot no larger
        psmc_runs = sorted(zip(args.lambdas, runs[:-1]))
        for i in range(robot_k(runs)):
            rise = [r.metrics["joints"][i]["rise_time_s"] for _, (_, r) in psmc_runs]
            over = [r.metrics["joints"][i]["overshoot_pct"] for _, (_, r) in psmc_runs]
            assert None not in rise, (i, rise)
            assert all(a < b for a, b in zip(rise, rise[1:])), (i, rise)
            assert all(a >= b for a, b in zip(over, over[1:])), (i, over)
        # the paper's λ = 0.1 s settles within the run
        paper = dict(zip(args.lambdas, runs))
        if 0.1 in paper and args.duration >= 3.0:
            assert all(j["settling_time_s"] is not None for j in paper[0.1][1].metrics["joints"])
        print("check: ok")


def robot_k(runs):
    return len(runs[0][1].metrics["joints"])

if __name__ == "__main__":
    main()
