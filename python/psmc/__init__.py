"""psmc: Proxy-based Sliding Mode Control of compliant-joint robot arms (docs/python.md).

The C++ core over NumPy arrays: the robot model and its dynamics, the equivalent link position
q̄ and the LQ torque-loop design. Errors in the input raise psmc.InputError (a ValueError) with
the file, the key and the message the command line would print.
"""
import json as _json
import os as _os

from ._psmc import Controller, Error, InputError, LqDesign, Robot, design_lq
from . import _psmc

__all__ = ["Controller", "Error", "InputError", "LqDesign", "Result", "Robot", "design_lq", "run"]


class Result:
    """One run: .columns (the CSV header), .data (rows × columns, the CSV's numbers), .metrics
    (the run's metrics.json entry as a dict), .status ("ok", "faulted", "diverged"), .name."""

    def __init__(self, raw):
        self.name = raw.name
        self.columns = list(raw.columns)
        self.data = raw.data
        self.metrics = _json.loads(raw.metrics_json)
        self.status = raw.status

    def to_pandas(self):
        """The log as a pandas DataFrame (pandas must be installed)."""
        import pandas

        return pandas.DataFrame(self.data, columns=self.columns)


def run(scenario, overrides=None):
    """Runs a scenario file (a path) with `--set` style overrides ("key=value" strings, or a dict
    of key: value) and returns a Result. The loop guard of `psmc run` is not applied here."""
    if isinstance(overrides, dict):
        overrides = [f"{k}={_json.dumps(v) if not isinstance(v, str) else v}" for k, v in overrides.items()]
    return Result(_psmc._run_file(_os.fspath(scenario), list(overrides or [])))
