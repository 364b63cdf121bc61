"""psmc.design_gains against `psmc tune` (docs/gain_design.md, docs/python.md): the same gains to
the last bit, the same `controller:` block as `--out` writes, usable as psmc.Controller parameters
and as a scenario's controller block. The robot is compact4 read from its files (the design runs
for it like for any robot from files; the built-in one takes the paper's gains instead), on a
small pose set to keep the suite fast."""
import os
import re
import subprocess

import numpy as np
import pytest
import yaml

import psmc

SRC = os.environ.get("PSMC_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
CLI = os.environ.get("PSMC_CLI", "psmc")
URDF = os.path.join(SRC, "models", "compact4.urdf")
ACT = os.path.join(SRC, "models", "compact4.yaml")
POSES = 8


@pytest.fixture(scope="module")
def robot():
    return psmc.Robot.load(URDF, ACT)


@pytest.fixture(scope="module")
def design(robot):
    return psmc.design_gains(robot, T=1e-3, poses=POSES)


@pytest.fixture(scope="module")
def tuned(tmp_path_factory):
    out = tmp_path_factory.mktemp("tune") / "gains.yaml"
    stdout = subprocess.run([CLI, "tune", "--urdf", URDF, "--actuators", ACT, "--T", "0.001", "--poses", str(POSES),
                             "--out", str(out)], check=True, capture_output=True, text=True).stdout
    return out, stdout


def test_the_design_meets_its_targets(robot, design):
    assert design.ok
    assert len(design.joints) == robot.k == 4
    assert len(design.poses) >= POSES
    assert 0 < design.spectral_radius < 1 and design.spectral_radius_high < 1 and design.spectral_radius_low < 1
    assert design.min_damping >= 0.5
    assert np.all(design.K_P > 0) and np.all(design.K_D > 0) and np.all(design.D_a >= 0)
    # the per-joint rules of docs/gain_design.md: λ = K_D / K_P, K_P = M̄ ω², K_D = 2 M̄ ω
    M = np.array([j.M_max for j in design.joints])
    assert np.allclose(design.lambda_, design.K_D / design.K_P, rtol=1e-12)
    assert np.allclose(design.K_P, M * design.omega ** 2, rtol=1e-12)
    assert np.allclose(design.K_D, 2 * M * design.omega, rtol=1e-12)
    assert design.mu > 0 and design.T == 1e-3


def test_the_design_gives_the_command_lines_gains(design, tuned):
    out, stdout = tuned
    # the --out file, comments apart, is the controller block of the design: the same doubles
    text = "".join(l for l in out.read_text().splitlines(keepends=True) if not l.startswith("#"))
    assert design.controller_block() == text
    cli = yaml.safe_load(text)["controller"]
    p = design.params
    assert set(p) == set(cli)
    for key in ("K_P", "K_I", "K_D", "Gamma", "lambda", "D_a"):
        assert np.array_equal(np.asarray(cli[key], dtype=float), p[key]), key
    assert np.array_equal(p["K_P"], design.K_P) and np.array_equal(p["lambda"], design.lambda_)
    assert float(cli["lq"]["mu"]) == p["lq"]["mu"] == design.mu
    assert float(cli["T"]) == p["T"] and cli["kind"] == p["kind"] == "psmc"
    # the printed checks, to the digits printed
    rho = float(re.search(r"worst spectral radius over the poses: ([0-9.]+)", stdout).group(1))
    assert abs(rho - design.spectral_radius) <= 5e-7
    zeta = float(re.search(r"min zeta ([0-9.]+)", stdout).group(1))
    assert abs(zeta - design.min_damping) <= 5e-4


def test_the_params_drive_a_controller_and_a_scenario(robot, design, tuned, tmp_path):
    c = psmc.Controller(robot, **design.params)
    assert c.period == 1e-3
    # a scenario with the designed block, from a dict and, with the --out block, from a file via the CLI
    body = {"model": {"urdf": URDF, "actuators": ACT}, "reference": {"all": {"type": "step", "time": 0.05, "size": 0.2}},
            "duration": 1.0}
    r = psmc.run(dict(body, name="tuned", controller=design.params))
    assert r.status == "ok"
    scenario = tmp_path / "tuned.yaml"
    scenario.write_text(yaml.safe_dump(body) + tuned[0].read_text())
    subprocess.run([CLI, "run", str(scenario), "--out", str(tmp_path / "run")], check=True, capture_output=True)
    csv = np.loadtxt(tmp_path / "run" / "tuned.csv", delimiter=",", skiprows=1)
    assert np.array_equal(r.data, csv)
    # the step was followed: after 0.95 s every joint has covered 3/4 of it, without overshooting by 1/4
    q_end = np.array([r.column(f"q{i}")[-1] for i in range(1, robot.k + 1)])
    assert np.all(np.abs(q_end - 0.2) < 0.05), q_end


def test_bad_design_input_raises_input_error(robot):
    with pytest.raises(psmc.InputError) as e:
        psmc.design_gains(robot, T=-1.0)
    assert e.value.key == "T"
    with pytest.raises(psmc.InputError) as e:
        psmc.design_gains(robot, poses=0)
    assert e.value.key == "poses"
    with pytest.raises(psmc.InputError) as e:
        psmc.design_gains(robot, poses=1, extra_poses=[np.zeros(3)])
    assert e.value.key == "extra_poses[0]"
    with pytest.raises(psmc.InputError) as e:
        psmc.design_gains(robot, poses=1, min_damping=float("nan"))
    assert e.value.key == "min_damping"


def test_a_design_that_misses_its_targets_raises_or_says_so(robot):
    # ζ ≥ 0.95 of every dominant mode is more than the compact4 loop gives (0.77 with one back-off)
    opts = dict(poses=2, min_damping=0.95, max_backoff=1)
    with pytest.raises(psmc.Error) as e:
        psmc.design_gains(robot, **opts)
    assert "missed its targets" in str(e.value) and not isinstance(e.value, psmc.InputError)
    d = psmc.design_gains(robot, strict=False, **opts)
    assert not d.ok and d.min_damping < 0.95
    assert any("NOT met" in line for line in d.account)
