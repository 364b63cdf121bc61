#!/usr/bin/env python3
"""A controller loop against a plant model of your own, written in NumPy.

The plant is the flexible-joint arm of eq. (3)–(5) (docs/method.md §1):

    M(q) q̈ + c(q, q̇) + g(q) = τ_t,     B θ̈ + D_m θ̇ + τ_t = τ_m,     τ_t = K_t (θ − q) + D_t (θ̇ − q̇),

with M, c and g from the robot (robot.mass_matrix, robot.coriolis, robot.gravity), integrated by
RK4 with τ_m held over each sample (zero-order hold). psmc.Controller runs at T = 1 ms on the
plant's θ, θ̇, q, q̇. Every joint of compact4 steps by 0.3 rad at t = 0.1 s; the script checks that
the step settles and compares the trajectory with psmc.run's own plant for the same scenario.
Replace `derivative` with your model (friction, backlash, a different transmission, ...).
Writes OUT/numpy_plant.png.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/numpy_plant.py out/numpy_plant
"""
import argparse
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import psmc  # noqa: E402

T = 1e-3  # controller sample period [s]
SUBSTEPS = 10  # RK4 steps per sample
STEP, T_STEP = 0.3, 0.1  # [rad], [s]


def derivative(robot, x, tau_m):
    """ẋ of x = [q, θ, q̇, θ̇] under the motor torque τ_m (eq. 3–5)."""
    k = robot.k
    q, theta, dq, dtheta = x[:k], x[k:2 * k], x[2 * k:3 * k], x[3 * k:]
    tau_t = robot.K_t * (theta - q) + robot.D_t * (dtheta - dq)
    M = robot.mass_matrix(q)
    ddq = np.linalg.solve(M, tau_t - robot.coriolis(q, dq) - robot.gravity(q))
    ddtheta = (tau_m - robot.D_m * dtheta - tau_t) / robot.B
    return np.concatenate([dq, dtheta, ddq, ddtheta])


def rk4(robot, x, tau_m, h, n):
    for _ in range(n):
        k1 = derivative(robot, x, tau_m)
        k2 = derivative(robot, x + 0.5 * h * k1, tau_m)
        k3 = derivative(robot, x + 0.5 * h * k2, tau_m)
        k4 = derivative(robot, x + h * k3, tau_m)
        x = x + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", help="output directory")
    ap.add_argument("--duration", type=float, default=2.5, help="run length [s] (default 2.5)")
    ap.add_argument("--check", action="store_true", help="assert the step settles and matches psmc.run (tests)")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)

    robot = psmc.Robot.load()
    k = robot.k
    c = psmc.Controller(robot, kind="psmc", **{"lambda": 0.1, "T": T})
    # at rest at q = 0, the motors holding the links against gravity: θ0 = q0 + K_t⁻¹ g(q0) (eq. 6)
    q0 = np.zeros(k)
    x = np.concatenate([q0, q0 + robot.gravity(q0) / robot.K_t, np.zeros(2 * k)])
    N = int(round(args.duration / T))
    log_t, log_q, log_qd, log_tau = [], [], [], []
    c.reset(x[k:2 * k], x[3 * k:], x[:k], x[2 * k:3 * k])
    zero = np.zeros(k)
    for n in range(N + 1):
        t = n * T
        q_d = np.full(k, STEP if n >= round(T_STEP / T) else 0.0)
        tau_m = c.update(t, T, x[k:2 * k], x[3 * k:], x[:k], x[2 * k:3 * k], q_d, zero)
        log_t.append(t)
        log_q.append(x[:k].copy())
        log_qd.append(q_d)
        log_tau.append(tau_m.copy())
        if n < N:
            x = rk4(robot, x, tau_m, T / SUBSTEPS, SUBSTEPS)
    t, q, qd, tau = map(np.asarray, (log_t, log_q, log_qd, log_tau))

    # the same experiment on psmc's own plant (C++, RK4 with the same sub-steps)
    ref = psmc.run({"name": "numpy_plant", "controller": {"kind": "psmc", "lambda": 0.1, "T": T},
                    "reference": {"all": {"type": "step", "time": T_STEP, "size": STEP}},
                    "duration": args.duration, "integrator": "rk4", "substeps": SUBSTEPS})
    q_ref = np.column_stack([ref.column(f"q{i}") for i in range(1, k + 1)])
    diff = np.max(np.abs(q - q_ref))

    fig, (ax_q, ax_tau) = plt.subplots(2, 1, sharex=True, figsize=(7, 6))
    for i in range(k):
        ax_q.plot(t, q[:, i], label=f"q{i + 1} (NumPy plant)")
        ax_q.plot(ref.column("t"), q_ref[:, i], "k:", lw=0.8)
        ax_tau.plot(t, tau[:, i], label=f"τ_m,{i + 1}")
    ax_q.plot(t, qd[:, 0], "k--", lw=0.8, label="q_d")
    ax_q.set_ylabel("q [rad]")
    ax_tau.set_ylabel("τ_m [N m]")
    ax_tau.set_xlabel("t [s]")
    ax_q.legend(fontsize=7, ncol=2)
    ax_q.set_title("psmc.Controller against a NumPy plant (dotted: psmc.run's plant)")
    fig.tight_layout()
    png = os.path.join(args.out, "numpy_plant.png")
    fig.savefig(png, dpi=100)

    err = np.abs(q[-1] - STEP)
    print(f"wrote {png}")
    print(f"final |q - q_d| per joint [rad]: {np.array2string(err, precision=2)}")
    print(f"largest |q_numpy - q_psmc.run| over the run: {diff:.2e} rad")
    if args.check:
        assert os.path.getsize(png) > 10_000, "the figure is missing or empty"
        assert c.faults == 0, c.fault_names
        # settled: every joint within 2 % of the step over the last 0.3 s
        tail = t >= t[-1] - 0.3
        assert np.max(np.abs(q[tail] - STEP)) < 0.02 * STEP, np.max(np.abs(q[tail] - STEP))
        # the NumPy model is the plant psmc integrates: the same trajectory up to round-off
        assert diff < 1e-6, diff
        print("check: ok")


if __name__ == "__main__":
    main()
