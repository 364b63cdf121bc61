"""psmc.run against the command line: the same log to the last bit, the same metrics (docs/python.md)."""
import json
import os
import subprocess

import numpy as np
import pytest
import yaml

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


def test_a_dict_with_the_files_content_gives_the_files_log():
    with open(STEP) as f:
        content = yaml.safe_load(f)
    sets = ["duration=1.0"]
    from_file = psmc.run(STEP, sets)
    from_dict = psmc.run(content, sets)
    assert from_dict.name == "step" and from_dict.columns == from_file.columns
    assert from_dict.data.shape == (1001, 1 + 11 * 4)
    assert np.array_equal(from_dict.data, from_file.data)
    for m in (from_dict.metrics, from_file.metrics):
        del m["wall_time_s"]
    assert from_dict.metrics == from_file.metrics


def test_a_dict_takes_numpy_values_and_overrides():
    d = {"controller": {"kind": "psmc", "lambda": np.full(4, 0.5)}, "duration": np.float64(0.2),
         "reference": {"all": {"type": "step", "time": 0.1, "size": 0.5}}}
    r = psmc.run(d, {"controller.lambda": 0.5})
    assert r.name == "scenario" and r.data.shape[0] == 201
    ref = psmc.run(STEP, ["duration=0.2", "controller.lambda=0.5"])
    assert np.array_equal(r.data, ref.data)


def test_relative_paths_in_a_dict_resolve_against_base_dir_or_the_current_directory(monkeypatch):
    d = {"model": {"urdf": "sea6.urdf", "actuators": "sea6.yaml"}, "duration": 0.05,
         "controller": {"K_P": 100.0, "K_D": 20.0, "D_a": 0.0, "lambda": 0.2, "lq": {"mu": 100}},
         "initial": {"q": [0, -1.2, 1.4, -1.77, -1.5708, 0]}, "reference": [0, -1.2, 1.4, -1.77, -1.5708, 0]}
    models = os.path.join(SRC, "models")
    a = psmc.run(d, base_dir=models)
    assert a.data.shape == (51, 1 + 11 * 6)
    monkeypatch.chdir(models)
    b = psmc.run(d)
    assert np.array_equal(a.data, b.data)
    monkeypatch.chdir(SRC)
    with pytest.raises(psmc.InputError) as e:
        psmc.run(d)
    assert "sea6.urdf" in str(e.value)


def test_bad_dicts_raise_input_error_naming_the_key():
    with open(STEP) as f:
        good = yaml.safe_load(f)
    cases = [
        (dict(good, durationn=1.0), "durationn"),
        (dict(good, duration=float("nan")), "duration"),
        (dict(good, controller={"kind": "psmc", "lambda": -0.1}), "lambda"),
        (dict(good, controller={"kind": "psmc", "lambda": object()}), "controller.lambda"),
        (dict(good, reference={1: "x"}), "reference"),
    ]
    for d, key in cases:
        with pytest.raises(psmc.InputError) as e:
            psmc.run(d)
        assert key in str(e.value), (key, str(e.value))
        assert e.value.file == "<dict>", (key, e.value.file)
    with pytest.raises(TypeError):
        psmc.run(STEP, base_dir=SRC)
