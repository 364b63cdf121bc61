"""psmc: Proxy-based Sliding Mode Control of compliant-joint robot arms (docs/python.md).

The C++ core over NumPy arrays: the robot model and its dynamics, the equivalent link position
q̄, the LQ torque-loop design, the gain design, the controllers and scenario runs. Errors in the
input raise psmc.InputError (a ValueError) with the file, the key and the message the command
line would print.
"""
import json as _json
import os as _os

from ._psmc import (Controller, Error, GainDesign, InputError, JointGainDesign, LqDesign, Robot, design_gains,
                    design_lq)
from . import _psmc

__all__ = ["Controller", "Error", "GainDesign", "InputError", "JointGainDesign", "LqDesign", "Result", "Robot",
           "design_gains", "design_lq", "run"]


class Result:
    """One run: .columns (the CSV header), .data (rows × columns, the CSV's numbers), .metrics
    (the run's metrics.json entry as a dict), .status ("ok", "faulted", "diverged"), .name."""

    def __init__(self, raw):
        self.name = raw.name
        self.columns = list(raw.columns)
        self.data = raw.data
        self.metrics = _json.loads(raw.metrics_json)
        self.status = raw.status

    def column(self, name):
        """One column of the log by its CSV header name, e.g. "q1" or "t"."""
        return self.data[:, self.columns.index(name)]

    def to_pandas(self):
        """The log as a pandas DataFrame (pandas must be installed)."""
        import pandas

        return pandas.DataFrame(self.data, columns=self.columns)


def run(scenario, overrides=None, base_dir=None):
    """Runs a scenario and returns a Result. scenario: a scenario file (a path), or a dict with the
    structure of a scenario file (the same keys; relative paths in it resolve against base_dir,
    default the current directory; messages name the file "<dict>"). overrides: `--set` style
    assignments ("key=value" strings, or a dict of key: value) applied before validation.
    The loop guard of `psmc run` is not applied here."""
    if isinstance(overrides, dict):
        overrides = [f"{k}={_json.dumps(v) if not isinstance(v, str) else v}" for k, v in overrides.items()]
    overrides = list(overrides or [])
    if isinstance(scenario, dict):
        base = _os.fspath(base_dir) if base_dir is not None else _os.getcwd()
        return Result(_psmc._run_dict(scenario, _os.path.abspath(base), overrides))
    if base_dir is not None:
        raise TypeError("base_dir is for a scenario given as a dict (a file's paths resolve against its directory)")
    return Result(_psmc._run_file(_os.fspath(scenario), overrides))
