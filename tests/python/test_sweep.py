"""psmc.sweep (docs/python.md, docs/studies.md): the results table in-process and over a Dask
cluster of two worker processes, against the results.csv of `psmc sweep` on the same study."""
import os
import subprocess

import pytest

import psmc

SOURCE = os.environ.get("PSMC_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
CLI = os.environ.get("PSMC_CLI", os.path.join(SOURCE, "build", "psmc"))


def small_study(tmp_path, draws=5, duration=0.5):
    """PSMC and PD × `draws` plant draws of `duration` s runs (two grid points)."""
    path = tmp_path / "small.yaml"
    path.write_text(
        "name: small\n"
        f"scenario: {os.path.join(os.path.abspath(SOURCE), 'scenarios', 'step.yaml')}\n"
        f"set: {{duration: {duration}}}\n"
        "grid:\n  controller.kind: [psmc, pd]\n"
        f"monte_carlo:\n  draws: {draws}\n  seed: 11\n  plant_model:\n"
        "    B: {relative: 0.2}\n    link_mass: {relative: 0.2}\n    K_t: {relative: 0.1}\n")
    return path


def cli_results(study, out):
    subprocess.run([CLI, "sweep", str(study), "--out", str(out), "-j", "1", "--no-plot"], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return (out / "results.csv").read_text()


def test_sweep_in_process_equals_the_cli(tmp_path):
    study = small_study(tmp_path, draws=3, duration=0.3)
    want = cli_results(study, tmp_path / "cli")
    table = psmc.sweep(study, threads=2)
    assert table.csv == want
    assert table.columns == want.splitlines()[0].split(",")
    assert len(table.rows) == 6
    # the cells as numbers, text and None, in run order
    run, point, draw, status, kind = table.rows[4][:5]
    assert (run, point, draw, status, kind) == (4, 1, 1, "ok", "pd")
    assert isinstance(table.column("overshoot_pct_1")[0], float)
    # out=: the layout of `psmc sweep --out`, resumable
    out = tmp_path / "py"
    again = psmc.sweep(study, out=out, threads=1)
    assert (out / "results.csv").read_text() == want
    assert again.csv == want
    assert (out / "study.json").exists() and len(list((out / "runs").iterdir())) == 6
    # another study into it is refused, as by the CLI
    with pytest.raises(psmc.InputError):
        psmc.sweep(study, out=out, sets=["duration=0.2"])


def test_to_pandas_when_pandas_is_there(tmp_path):
    pandas = pytest.importorskip("pandas")
    table = psmc.sweep(small_study(tmp_path, draws=1, duration=0.2))
    frame = table.to_pandas()
    assert isinstance(frame, pandas.DataFrame)
    assert list(frame.columns) == table.columns and len(frame) == 2


@pytest.mark.dask
def test_sweep_on_a_dask_cluster_equals_the_cli(tmp_path):
    distributed = pytest.importorskip("distributed")
    study = small_study(tmp_path, draws=5, duration=0.5)
    want = cli_results(study, tmp_path / "cli")
    # the workers import psmc from PYTHONPATH (set by ctest before the cluster starts)
    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None,
                                  silence_logs=40) as cluster, distributed.Client(cluster) as client:
        table = psmc.sweep(study, client=client, out=tmp_path / "dask")
        pids = client.run(os.getpid)
        # a worker plans the study once, whatever the number of chunks it runs
        planned = client.run(lambda: len(__import__("psmc")._plans))
    assert table.csv == want
    assert (tmp_path / "dask" / "results.csv").read_text() == want
    assert len(set(pids.values())) == 2 and os.getpid() not in pids.values()
    assert all(n <= 1 for n in planned.values()) and sum(planned.values()) >= 1, planned
