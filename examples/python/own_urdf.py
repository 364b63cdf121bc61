#!/usr/bin/env python3
"""Your own robot: a URDF and an actuator file, gains designed for it, a controller run on it.

By default the 6-DOF sea6 of models/ (UR5 kinematics with series elastic actuators,
docs/robots.md); pass --urdf and --actuators for your own files (docs/model.md describes the
actuator file). psmc.design_gains chooses K_P, K_D, D_a and λ per joint for the sample period
(docs/gain_design.md, as `psmc tune`); its .params then serve as a scenario's controller block,
and every joint steps by 0.2 rad from a bent pose. Writes OUT/own_urdf.png and OUT/gains.yaml
(the `controller:` block `psmc tune --out` would write).

    PYTHONPATH=build/python /usr/bin/python3 examples/python/own_urdf.py out/own_urdf
"""
import argparse
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import psmc  # noqa: E402

MODELS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "models")
STEP, T_STEP = 0.2, 0.1  # [rad], [s]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", help="output directory")
    ap.add_argument("--urdf", default=os.path.join(MODELS, "sea6.urdf"))
    ap.add_argument("--actuators", default=os.path.join(MODELS, "sea6.yaml"))
    ap.add_argument("--q0", type=float, nargs="+", help="initial pose [rad] (default: sea6's bent pose, else the range centre)")
    ap.add_argument("--T", type=float, default=1e-3, help="sample period [s]")
    ap.add_argument("--poses", type=int, default=64, help="poses the design checks (default 64)")
    ap.add_argument("--duration", type=float, default=3.0, help="run length [s] (default 3)")
    ap.add_argument("--check", action="store_true", help="assert the design and the step response (tests)")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)

    robot = psmc.Robot.load(args.urdf, args.actuators)
    if args.q0 is not None:
        q0 = np.asarray(args.q0, dtype=float)
    elif robot.name == "sea6":
        q0 = np.array([0, -1.2, 1.4, -1.77, -1.5708, 0])  # scenarios/sea6_step.yaml, away from singular poses
    else:
        q0 = np.where(np.isfinite(robot.q_min + robot.q_max), 0.5 * (robot.q_min + robot.q_max), 0.0)
    print(f"{robot.name}: {robot.k} joints {robot.joint_names}")

    # the design, checked also at the initial and the final pose of the run
    d = psmc.design_gains(robot, T=args.T, poses=args.poses, extra_poses=[q0, q0 + STEP])
    print(f"designed in {d.seconds:.2f} s: worst spectral radius {d.spectral_radius:.6f} over {len(d.poses)} poses "
          f"(gains x2: {d.spectral_radius_high:.6f}, x0.5: {d.spectral_radius_low:.6f}), min zeta {d.min_damping:.3f}")
    print(f"{'joint':<14} {'K_P':>10} {'K_D':>10} {'D_a':>10} {'lambda':>8} {'omega':>8}")
    for name, j in zip(robot.joint_names, d.joints):
        print(f"{name:<14} {j.K_P:10.4g} {j.K_D:10.4g} {j.D_a:10.4g} {j.lambda_:8.3g} {j.omega:8.3g}")
    gains = os.path.join(args.out, "gains.yaml")
    with open(gains, "w") as f:
        f.write(d.controller_block([f"psmc.design_gains for {robot.name}"]))

    # a controller of these gains, in a scenario of the robot's files
    r = psmc.run({"name": robot.name + "_step", "model": {"urdf": os.path.abspath(args.urdf),
                                                         "actuators": os.path.abspath(args.actuators)},
                  "controller": d.params, "initial": {"q": q0.tolist()},
                  "reference": [[float(v), {"type": "step", "time": T_STEP, "size": STEP}] for v in q0],
                  "duration": args.duration})
    t = r.column("t")
    q = np.column_stack([r.column(f"q{i}") for i in range(1, robot.k + 1)])
    e = q - (q0 + STEP)

    fig, ax = plt.subplots(figsize=(7, 4))
    for i, name in enumerate(robot.joint_names):
        ax.plot(t, q[:, i] - q0[i], label=name)
    ax.axhline(STEP, color="k", ls=":", lw=0.8)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("q − q0 [rad]")
    ax.set_title(f"{robot.name}, designed gains, every joint steps {STEP} rad")
    ax.legend(fontsize=7)
    fig.tight_layout()
    png = os.path.join(args.out, "own_urdf.png")
    fig.savefig(png, dpi=100)
    print(f"wrote {png}, {gains}; run status {r.status}, final |e| per joint [rad]: "
          f"{np.array2string(np.abs(e[-1]), precision=2)}")

    if args.check:
        assert d.ok and d.spectral_radius < 1 and d.min_damping >= 0.5
        assert os.path.getsize(png) > 10_000, "the figure is missing or empty"
        assert r.status == "ok", r.status
        # the written block is the one a scenario file can include: a file scenario with it runs the same
        scenario = os.path.join(args.out, "step.yaml")
        with open(scenario, "w") as f:
            f.write(f"name: {robot.name}_step\nmodel: {{urdf: '{os.path.abspath(args.urdf)}', "
                    f"actuators: '{os.path.abspath(args.actuators)}'}}\n")
            f.write(f"initial: {{q: {q0.tolist()}}}\nduration: {args.duration!r}\nreference:\n")
            f.writelines(f"  - [{float(v)!r}, {{type: step, time: {T_STEP}, size: {STEP}}}]\n" for v in q0)
            with open(gains) as g:
                f.write(g.read())
        assert np.array_equal(psmc.run(scenario).data, r.data)
        # every joint reached the step: within 5 % of it at the end
        assert np.max(np.abs(e[-1])) < 0.05 * STEP, np.abs(e[-1])
        print("check: ok")


if __name__ == "__main__":
    main()
