"""psmc.run against the command line: the same log to the last bit, the same metrics (docs/python.md)."""
import json
import os
import subprocess

import numpy as np
import pytest

import psmc

SRC = os.environ.get("PSMC_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
CLI = os.environ.get("PSMC_CLI", "psmc")
STEP = os.path.join(SRC, "scenarios", "step.yaml")


def test_run_gives_the_command_lines_log_and_metrics(tmp_path):
    sets = ["duration=0.5", "controller.lambda=0.5"]
    r = psmc.run(STEP, sets)
    cmd = [CLI, "run", STEP, "--out", str(tmp_path / "run")]
    for s in sets:
        cmd += ["--set", s]
    subprocess.run(cmd, check=True, capture_output=True)
    with open(tmp_path / "run" / "step.csv") as f:
        header = f.readline().strip().split(",")
    csv = np.loadtxt(tmp_path / "run" / "step.csv", delimiter=",", skiprows=1)
    assert r.columns == header
    assert r.data.shape == csv.shape == (501, 1 + 11 * 4)
    assert np.array_equal(r.data, csv)
    cli = json.loads((tmp_path / "run" / "metrics.json").read_text())["runs"]["step"]
    for key in ("controller", "status", "joints", "nr_iterations_max", "substeps", "faults"):
        assert r.metrics[key] == cli[key], key
    assert r.status == "ok" and r.name == "step"


def test_run_takes_overrides_as_a_dict():
    r = psmc.run(STEP, {"duration": 0.2, "controller.kind": "pd"})
    assert r.data.shape[0] == 201
    assert r.metrics["controller"].startswith("pd")


def test_bad_runs_raise_input_error_naming_the_key():
    with pytest.raises(psmc.InputError) as e:
        psmc.run(STEP, ["duration=-1"])
    assert "duration" in str(e.value)
    with pytest.raises(psmc.InputError) as e:
        psmc.run(STEP, ["controller.lambdaa=0.1"])
    assert "lambdaa" in str(e.value)
    with pytest.raises(psmc.InputError):
        psmc.run(os.path.join(SRC, "scenarios", "missing.yaml"))
