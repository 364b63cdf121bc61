"""The package on the 6-DOF sea6 of models/ against the command line: `psmc dynamics`' JSON for M,
c, g, ∂g/∂q and q̄, and a `psmc run` log of scenarios/sea6_step.yaml that psmc.Controller must
reproduce to the last bit, as psmc.run's log must (docs/python.md)."""
import json
import os
import subprocess

import numpy as np
import pytest
import yaml

import psmc
from log_replay import replay

SRC = os.environ.get("PSMC_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
CLI = os.environ.get("PSMC_CLI", "psmc")
URDF = os.path.join(SRC, "models", "sea6.urdf")
ACT = os.path.join(SRC, "models", "sea6.yaml")
STEP = os.path.join(SRC, "scenarios", "sea6_step.yaml")


@pytest.fixture(scope="module")
def robot():
    return psmc.Robot.load(URDF, ACT)


def arg(v):
    # shortest round-trip decimals: the CLI parses the same doubles
    return ",".join(repr(float(x)) for x in v)


def test_sea6_is_loaded_from_its_files(robot):
    assert robot.k == 6 and robot.name == "sea6"
    assert robot.joint_names == ["shoulder_pan", "shoulder_lift", "elbow", "wrist_1", "wrist_2", "wrist_3"]
    assert np.array_equal(robot.K_t, [4000, 4000, 2500, 400, 400, 400])
    assert np.array_equal(robot.torque_limit, [150, 150, 150, 28, 28, 28])


@pytest.mark.parametrize("seed", [1, 2])
def test_the_dynamics_agree_with_the_command_line(robot, seed):
    rng = np.random.default_rng(seed)
    q = robot.q_min + (robot.q_max - robot.q_min) * rng.random(robot.k)
    q = np.clip(q, -3.0, 3.0)
    dq = rng.normal(size=robot.k)
    theta = q + robot.gravity(q) / robot.K_t + 1e-3 * rng.normal(size=robot.k)
    out = subprocess.run([CLI, "dynamics", "--urdf", URDF, "--actuators", ACT, "--q", arg(q), "--dq", arg(dq),
                          "--theta", arg(theta)], check=True, capture_output=True, text=True).stdout
    cli = json.loads(out)
    # the same C++ calls: the same doubles
    assert np.array_equal(np.asarray(cli["M"], dtype=float), robot.mass_matrix(q))
    assert np.array_equal(np.asarray(cli["g"], dtype=float), robot.gravity(q))
    assert np.array_equal(np.asarray(cli["dgdq"], dtype=float), robot.gravity_jacobian(q))
    assert cli["qbar_converged"]
    assert np.array_equal(np.asarray(cli["qbar"], dtype=float), robot.equivalent_position(theta))
    # the CLI takes c as RNEA(q, dq) with gravity minus g, the binding RNEA without gravity: round-off apart
    c = robot.coriolis(q, dq)
    assert np.max(np.abs(np.asarray(cli["c"], dtype=float) - c)) <= 1e-12 * max(1.0, np.max(np.abs(robot.gravity(q))))
    # forward dynamics solves the equation with the CLI's M, c and g
    tau = rng.normal(size=robot.k) * robot.torque_limit * 0.1
    ddq = robot.forward_dynamics(q, dq, tau)
    res = np.asarray(cli["M"]) @ ddq + np.asarray(cli["c"]) + np.asarray(cli["g"]) - tau
    assert np.max(np.abs(res)) <= 1e-9 * max(1.0, np.max(np.abs(tau)))


def test_design_lq_agrees_with_the_command_line(robot):
    d = psmc.design_lq(robot, mu=100.0)
    cli = json.loads(subprocess.run([CLI, "lq", "--urdf", URDF, "--actuators", ACT, "--mu", "100"], check=True,
                                    capture_output=True, text=True).stdout)
    for key in ("K_phi", "K_dphi", "K_tauI"):
        assert np.array_equal(np.asarray(cli[key], dtype=float), getattr(d, key)), key


def test_the_controller_reproduces_a_sea6_run(robot, tmp_path):
    out = tmp_path / "run"
    subprocess.run([CLI, "run", STEP, "--out", str(out), "--set", "duration=0.25"], check=True, capture_output=True)
    with open(out / "sea6_step.csv") as f:
        cols = f.readline().strip().split(",")
    data = np.loadtxt(out / "sea6_step.csv", delimiter=",", skiprows=1)
    # psmc.run of the same scenario: the CLI's log to the last bit
    r = psmc.run(STEP, ["duration=0.25"])
    assert r.columns == cols and np.array_equal(r.data, data)
    with open(STEP) as f:
        block = yaml.safe_load(f)["controller"]
    c = psmc.Controller(robot, **block)
    tau = replay(c, cols, data, robot.k)
    # the step at 0.1 s moved the references: the controller pushed
    assert np.max(np.abs(tau[-1] - tau[0])) > 0
