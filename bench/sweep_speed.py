"""Speed of a study (docs/studies.md, "Speed"): `psmc sweep -j 1` and `-j 2`, and psmc.sweep over a
Dask LocalCluster of two worker processes, on bench/studies/bench200.yaml (200 runs of 3 s).
Prints the wall times, the overhead fraction of study.json and the ratios; checks that every
results.csv is the same file.

    PYTHONPATH=build/python /usr/bin/python3 bench/sweep_speed.py build/psmc [STUDY]
"""
import json
import os
import subprocess
import sys
import tempfile
import time


def cli(psmc, study, out, jobs):
    t0 = time.monotonic()
    subprocess.run([psmc, "sweep", study, "--out", out, "-j", str(jobs), "--no-plot", "--force"], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wall = time.monotonic() - t0
    with open(os.path.join(out, "study.json")) as f:
        timings = json.load(f)["timings"]
    with open(os.path.join(out, "results.csv")) as f:
        return wall, timings, f.read()


def main():
    import psmc
    from distributed import Client, LocalCluster

    binary = sys.argv[1]
    here = os.path.dirname(os.path.abspath(__file__))
    study = sys.argv[2] if len(sys.argv) > 2 else os.path.join(here, "studies", "bench200.yaml")
    with tempfile.TemporaryDirectory() as tmp:
        w1, t1, csv1 = cli(binary, study, os.path.join(tmp, "j1"), 1)
        w2, t2, csv2 = cli(binary, study, os.path.join(tmp, "j2"), 2)
        with LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None,
                          silence_logs=40) as cluster, Client(cluster) as client:
            client.run(lambda: __import__("psmc"))  # the workers' start-up and import, not timed
            t0 = time.monotonic()
            table = psmc.sweep(study, client=client)
            wd = time.monotonic() - t0
    print(f"-j 1: {w1:.2f} s (overhead fraction {t1['overhead_fraction']:.3f})")
    print(f"-j 2: {w2:.2f} s (overhead fraction {t2['overhead_fraction']:.3f}); -j 2 against -j 1: {w1 / w2:.2f}x")
    print(f"Dask, 2 local worker processes: {wd:.2f} s; against -j 2: {wd / w2:.2f} of its time")
    same = csv1 == csv2 == table.csv
    print("results.csv identical on -j 1, -j 2 and Dask:", same)
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
