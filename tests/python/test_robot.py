"""The Python package against independent references (docs/python.md): finite differences,
the equations the functions solve, and the command line's own output."""
import json
import os
import subprocess

import numpy as np
import pytest

import psmc

SRC = os.environ.get("PSMC_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
CLI = os.environ.get("PSMC_CLI", "psmc")
MODELS = os.path.join(SRC, "models")


# the robots: compact4 (built in) and the 7-DOF sea7, with the CLI options that select them
FILES = {"compact4": [], "sea7": ["--urdf", os.path.join(MODELS, "sea7.urdf"), "--actuators", os.path.join(MODELS, "sea7.yaml")]}


@pytest.fixture(params=sorted(FILES))
def case(request):
    args = FILES[request.param]
    return (psmc.Robot.load(args[1], args[3]) if args else psmc.Robot.load()), args


@pytest.fixture
def robot(case):
    return case[0]


def poses(robot, n=4, seed=3):
    rng = np.random.default_rng(seed)
    lo, hi = robot.q_min, robot.q_max
    return [lo + (hi - lo) * rng.random(robot.k) for _ in range(n)]


def test_the_default_robot_is_compact4():
    r = psmc.Robot.load()
    assert r.k == 4
    assert len(r.joint_names) == 4
    for a in (r.K_t, r.D_t, r.B, r.D_m, r.torque_limit):
        assert a.shape == (4,) and np.all(np.isfinite(a))
    assert np.all(r.K_t > 0) and np.all(r.B > 0)


def test_gravity_jacobian_matches_central_differences(robot):
    h = 1e-6
    for q in poses(robot):
        J = robot.gravity_jacobian(q)
        fd = np.column_stack([(robot.gravity(q + h * e) - robot.gravity(q - h * e)) / (2 * h) for e in np.eye(robot.k)])
        assert np.max(np.abs(J - fd)) <= 1e-6 * max(1.0, np.max(np.abs(J)))


def test_forward_dynamics_solves_the_equation_of_motion(robot):
    rng = np.random.default_rng(5)
    for q in poses(robot):
        dq = rng.normal(size=robot.k)
        tau = rng.normal(size=robot.k) * robot.torque_limit
        ddq = robot.forward_dynamics(q, dq, tau)
        M = robot.mass_matrix(q)
        assert np.allclose(M, M.T, atol=1e-12 * np.max(np.abs(M)))
        assert np.all(np.linalg.eigvalsh(M) > 0)
        res = M @ ddq + robot.coriolis(q, dq) + robot.gravity(q) - tau
        assert np.max(np.abs(res)) <= 1e-9 * max(1.0, np.max(np.abs(tau)))


def test_coriolis_is_quadratic_in_the_velocity(robot):
    for q in poses(robot, 2):
        dq = np.linspace(-1.0, 1.0, robot.k)
        assert np.allclose(robot.coriolis(q, 2 * dq), 4 * robot.coriolis(q, dq), rtol=1e-9, atol=1e-12)
        assert np.allclose(robot.coriolis(q, np.zeros(robot.k)), 0.0, atol=1e-14)


def test_equivalent_position_solves_the_static_equation(robot):
    for q in poses(robot):
        theta = q + robot.gravity(q) / robot.K_t
        qbar = robot.equivalent_position(theta)
        assert np.max(np.abs(robot.gravity(qbar) - robot.K_t * (theta - qbar))) <= 1e-9
        assert np.max(np.abs(qbar - q)) <= 1e-9


def test_design_lq_agrees_with_the_command_line(case):
    robot, cli_args = case
    d = psmc.design_lq(robot, mu=1.0)
    assert d.K_phi.shape == (robot.k,)
    assert np.all(d.eigenvalues.real < -1.0)
    assert d.residual < 1e-9
    # the CLI prints shortest round-trip decimals: the same doubles
    out = subprocess.run([CLI, "lq"] + cli_args, check=True, capture_output=True, text=True).stdout
    cli = json.loads(out)
    for key, got in (("K_phi", d.K_phi), ("K_dphi", d.K_dphi), ("K_tauI", d.K_tauI)):
        assert np.array_equal(np.asarray(cli[key], dtype=float), got), key


def test_bad_input_raises_input_error_naming_the_argument():
    r = psmc.Robot.load()
    with pytest.raises(psmc.InputError) as e:
        r.gravity(np.zeros(3))
    assert e.value.key == "q" and isinstance(e.value, ValueError)
    with pytest.raises(psmc.InputError) as e:
        r.forward_dynamics(np.zeros(4), np.zeros(4), np.array([0.0, np.nan, 0.0, 0.0]))
    assert e.value.key == "tau"
    with pytest.raises(psmc.InputError) as e:
        psmc.design_lq(r, mu=-1.0)
    assert "mu" in str(e.value)
    with pytest.raises(psmc.InputError):
        psmc.Robot.load(os.path.join(MODELS, "missing.urdf"), os.path.join(MODELS, "compact4.yaml"))
