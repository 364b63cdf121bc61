#!/usr/bin/env python3
"""The shipped λ × K_D study (studies/lambda_kd_map.yaml, docs/studies.md) end to end, runs
shortened to 1.5 s (the step's overshoot peaks before 1 s), and property (v) of docs/psmc.md
checked on its results: on joints 1 and 3, PSMC overshoots no more than PD with the same gains
where λ ≥ 1.5 K_D/K_P, and no less where λ ≤ 0.5 K_D/K_P. The --versus figure is drawn.
Usage: check_lambda_kd_map.py PSMC_CLI STUDY OUT_DIR"""
import csv
import json
import os
import shutil
import subprocess
import sys

# the paper's K_P of joints 1 and 3 (docs/psmc.md); the study varies K_D only
K_P = {1: 200.0, 3: 100.0}
# overshoot [%] within which PSMC and PD count as equal (the peak is sampled at 1 kHz)
SLACK = 0.1


def main(cli, study, out):
    shutil.rmtree(out, ignore_errors=True)
    subprocess.run([cli, "sweep", study, "--out", out, "--set", "duration=1.5", "-j", "2",
                    "--versus", "controller.kind=pd"], check=True)
    with open(os.path.join(out, "results.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 112 and all(r["status"] == "ok" for r in rows), "every run a row and ok"
    for ext in ("png", "svg"):
        path = os.path.join(out, f"plot_overshoot_pct_1_versus.{ext}")
        assert os.path.getsize(path) > 1000, path
    checked = 0
    for j, kp in K_P.items():
        pd = {r["controller.K_D"]: float(r[f"overshoot_pct_{j}"]) for r in rows if r["controller.kind"] == "pd"}
        for r in rows:
            if r["controller.kind"] != "psmc":
                continue
            lam = float(r["controller.lambda"])
            ratio = json.loads(r["controller.K_D"])[j - 1] / kp
            psmc, ref = float(r[f"overshoot_pct_{j}"]), pd[r["controller.K_D"]]
            if lam >= 1.5 * ratio:
                assert psmc <= ref + SLACK, f"joint {j}, lambda {lam}, K_D/K_P {ratio}: PSMC {psmc} > PD {ref}"
                checked += 1
            elif lam <= 0.5 * ratio:
                assert psmc >= ref - SLACK, f"joint {j}, lambda {lam}, K_D/K_P {ratio}: PSMC {psmc} < PD {ref}"
                checked += 1
    assert checked >= 60, checked
    print(f"property (v) holds on {checked} cells of joints 1 and 3")
    return 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:4]))
