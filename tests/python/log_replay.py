"""Feeds a controller the states of a `psmc run` log and checks that it commands that log's τ_m
to the last bit (the `tau_m_cmd` columns: the controller's command, before the actuator limits)."""
import numpy as np


def replay(controller, cols, data, k):
    """Runs `controller` over every row of the log (`cols`, `data`) and asserts bit equality."""
    col = lambda s: [cols.index(f"{s}{i}") for i in range(1, k + 1)]
    q, dq, th, dth, qd, tau = (data[:, col(s)] for s in ("q", "dq", "theta", "dtheta", "qd", "tau_m_cmd"))
    T = controller.period
    controller.reset(th[0], dth[0], q[0], dq[0])
    for n in range(data.shape[0]):
        got = controller.update(n * T, T, th[n], dth[n], q[n], dq[n], qd[n], np.zeros(k))
        assert np.array_equal(got, tau[n]), (n, got, tau[n])
    assert controller.faults == 0
    return tau
