"""psmc.Controller against the command line: fed the states of a `psmc run` log, it must give
that log's τ_m to the last bit (docs/python.md)."""
import os
import subprocess

import numpy as np
import pytest

import psmc
from log_replay import replay

SRC = os.environ.get("PSMC_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
CLI = os.environ.get("PSMC_CLI", "psmc")


def run_log(tmp_path, sets):
    out = tmp_path / "run"
    cmd = [CLI, "run", os.path.join(SRC, "scenarios", "step.yaml"), "--out", str(out), "--set", "duration=0.3"]
    for s in sets:
        cmd += ["--set", s]
    subprocess.run(cmd, check=True, capture_output=True)
    with open(out / "step.csv") as f:
        cols = f.readline().strip().split(",")
    return cols, np.loadtxt(out / "step.csv", delimiter=",", skiprows=1)


@pytest.mark.parametrize("kind", ["psmc", "pd", "tomei"])
def test_the_controller_reproduces_the_command_lines_torques(tmp_path, kind):
    cols, data = run_log(tmp_path, [f"controller.kind={kind}"])
    robot = psmc.Robot.load()
    params = {"lambda": 0.1} if kind == "psmc" else {}
    c = psmc.Controller(robot, kind=kind, **params)
    k = robot.k
    replay(c, cols, data, k)
    if kind != "tomei":
        assert np.all(np.isfinite(c.qbar)) and c.qbar.shape == (k,)


def test_controller_parameters_are_checked_like_the_scenario_file():
    robot = psmc.Robot.load()
    with pytest.raises(psmc.InputError) as e:
        psmc.Controller(robot, kind="psmc", **{"lambda": -1.0})
    assert "lambda" in str(e.value)
    with pytest.raises(psmc.InputError) as e:
        psmc.Controller(robot, K_Q=[1, 2, 3, 4])
    assert "K_Q" in str(e.value)
    c = psmc.Controller(robot, kind="pd")
    with pytest.raises(psmc.InputError) as e:
        c.reset(np.zeros(3), np.zeros(4), np.zeros(4), np.zeros(4))
    assert e.value.key == "theta"
