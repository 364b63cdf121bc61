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

__all__ = ["Controller", "Error", "GainDesign", "InputError", "JointGainDesign", "LqDesign", "Result", "Robot", "StudyTable",
           "design_gains", "design_lq", "run", "sweep"]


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


class StudyTable:
    """The results of a study (psmc.sweep): .columns (results.csv's header), .rows (one list per
    run, in run order: run, point and draw as int, the other numbers as float, an empty cell as
    None, text as str), .csv (the exact text of results.csv), .to_pandas() (pandas must be
    installed)."""

    def __init__(self, csv_text):
        import csv as _csv
        import io as _io

        self.csv = csv_text
        lines = list(_csv.reader(_io.StringIO(csv_text)))
        self.columns = lines[0] if lines else []
        self.rows = [[int(c) if i < 3 else _cell(c) for i, c in enumerate(line)] for line in lines[1:]]

    def column(self, name):
        """One column by its header name, e.g. "overshoot_pct_1"."""
        i = self.columns.index(name)
        return [r[i] for r in self.rows]

    def to_pandas(self):
        """The table as a pandas DataFrame (pandas must be installed)."""
        import pandas

        return pandas.DataFrame(self.rows, columns=self.columns)

    def __len__(self):
        return len(self.rows)


def _cell(text):
    if text == "":
        return None
    try:
        return float(text)
    except ValueError:
        return text


# the plans of this process, by study file, its text and the sets (a Dask worker plans a study once)
_plans = {}


def _study_plan(path, sets):
    with open(path, "rb") as f:
        text = f.read()
    key = (_os.path.abspath(path), text, tuple(sets))
    plan = _plans.get(key)
    if plan is not None:
        # the scenario file changed since: plan again
        try:
            with open(plan.scenario, "rb") as f:
                if f.read() != plan.scenario_text:
                    plan = None
        except OSError:
            plan = None
    if plan is None:
        plan = _plans[key] = _psmc._StudyPlan(path, list(sets))
    return plan


def _study_rows(path, sets, runs):
    """A Dask task: the rows of `runs` (run indices) of the study, planned once per worker process."""
    return _study_plan(path, sets).rows(list(runs))


def sweep(study, client=None, out=None, threads=0, force=False, sets=None, chunk=None):
    """Runs a study file (docs/studies.md) and returns its StudyTable, identical to the
    results.csv of `psmc sweep STUDY --out DIR`.

    client=None: in this process on `threads` C++ threads (0: every core). client: a
    dask.distributed.Client; the runs are spread over its workers in chunks of `chunk` runs
    (default: about four chunks per worker thread), each worker process planning the study once
    (it needs the psmc module and the study's files at the same paths). out: a directory written
    as `psmc sweep --out` writes it (results.csv, study.json, runs/; an earlier sweep of the same
    study there is resumed, another study's refused unless force). sets: `--set` style
    assignments for every run."""
    import tempfile as _tempfile
    import time as _time

    path = _os.path.abspath(_os.fspath(study))
    sets = list(sets or [])
    if client is None:
        plan = _study_plan(path, sets)
        if out is not None:
            plan.sweep(_os.fspath(out), threads, force)
            with open(_os.path.join(_os.fspath(out), "results.csv"), encoding="utf-8", newline="") as f:
                return StudyTable(f.read())
        with _tempfile.TemporaryDirectory(prefix="psmc-sweep-") as tmp:
            plan.sweep(tmp, threads, False)
            with open(_os.path.join(tmp, "results.csv"), encoding="utf-8", newline="") as f:
                return StudyTable(f.read())
    t0 = _time.monotonic()
    plan = _study_plan(path, sets)
    rows = plan.open(_os.fspath(out), force) if out is not None else [""] * plan.runs
    todo = [r for r in range(plan.runs) if not rows[r]]
    if chunk is None:
        workers = sum(client.nthreads().values()) or 1
        chunk = max(1, -(-len(todo) // (4 * workers)))
    chunks = [todo[i:i + chunk] for i in range(0, len(todo), chunk)]
    futures = client.map(_study_rows, [path] * len(chunks), [sets] * len(chunks), chunks, pure=False)
    task_time = sim_time = 0.0
    for runs, result in zip(chunks, client.gather(futures)):
        for r, (row, _status, sim_s, task_s) in zip(runs, result):
            rows[r] = row
            sim_time += sim_s
            task_time += task_s
    if out is not None:
        plan.write(_os.fspath(out), rows, todo, _time.monotonic() - t0, task_time, sim_time,
                   sum(client.nthreads().values()))
    return StudyTable(plan.header + "\n" + "".join(row + "\n" for row in rows))
