#!/usr/bin/env python3
"""The dense cross-engine targets' own scatter against demcal's packing noise at the same truth.

Every dense target of `pooled_coverage.py --kind dense` is the mean of 6 YADE runs at one truth
(friction 27 degrees, E = 22 MPa), so the spread of the targets' observed summaries measures YADE's
per-run noise (times 1/sqrt 6). demcal's per-run noise at the same truth is measured here on 40
replicates: `demcal calibrate` on a box 0.02 degrees and 0.1 % wide whose centre is the truth, read
from its design.csv's replicate rows (the calibration itself is not used).

Then, on a linear model of the summaries near the truth (a least-squares plane through every design
run of the targets' calibrations within 4 degrees and 30 % in E of it), it compares the posterior sd
that demcal's noise model gives with the scatter of the estimate that YADE's noise would give, and
prints beside them what the calibrations showed (the sd of the friction medians over the targets,
and their mean posterior sd).

  DEMCAL=build/demcal /usr/bin/python3 bench/calibration/target_scatter.py --gate bench/out/gate30new/dense \\
      --out bench/out/target_scatter        # about 2 min on 2 cores (the 40 replicates)
"""
import argparse
import csv
import glob
import json
import math
import os
import subprocess
import sys

import numpy as np
from scipy import stats

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SPEC = "experiments/jimenez/dense_calibration.toml"
NAMES = ("log_q_peak", "log_E50", "ev_end")
TRUTH_FRICTION, TRUTH_E = 27.0, 22e6
TARGET_RUNS = 6


def demcal_replicates(out, count):
    design = os.path.join(out, "demcal_at_truth", "design.csv")
    if not os.path.exists(design):
        os.makedirs(out, exist_ok=True)
        subprocess.run([os.environ.get("DEMCAL", "./build/demcal"), "calibrate", SPEC,
                        "--param", "material.friction_deg:26.99:27.01", "--param", "material.young_pa:21.99e6:22.01e6:log",
                        "--replicates", str(count), "--initial-runs", "4", "--budget", str(count + 5), "--first-seed", "5001",
                        "--db", os.path.join(out, "demcal_at_truth.sqlite"), "--out", os.path.join(out, "demcal_at_truth")],
                       cwd=ROOT, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    with open(design) as f:
        rows = [r for r in csv.DictReader(f) if r["round"] == "replicate" and r["status"] == "ok"]
    return np.array([[float(r[k]) for k in NAMES] for r in rows])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--gate", required=True, help="a pooled_coverage.py --kind dense output folder")
    ap.add_argument("--out", required=True)
    ap.add_argument("--replicates", type=int, default=40)
    a = ap.parse_args()
    gate = os.path.abspath(a.gate)
    posteriors = sorted(glob.glob(os.path.join(gate, "cal_*", "bayes", "calibration_1", "posterior.json")))
    if len(posteriors) < 3:
        sys.exit(f"target_scatter: {gate} holds {len(posteriors)} calibrated targets; at least 3 are needed")
    targets, medians, sds = [], [], []
    for path in posteriors:
        with open(path) as f:
            post = json.load(f)
        targets.append([s["observed"] for s in post["summaries"]])
        medians.append(post["parameters"]["material.friction_deg"]["q50"])
        sds.append(post["parameters"]["material.friction_deg"]["sd"])
    targets = np.array(targets)
    runs = demcal_replicates(os.path.abspath(a.out), a.replicates)
    yade_sd = targets.std(0, ddof=1) * math.sqrt(TARGET_RUNS)
    demcal_sd = runs.std(0, ddof=1)
    n_t, n_d = len(targets), len(runs)
    print(f"{n_t} YADE targets (each the mean of {TARGET_RUNS} runs) against {n_d} demcal runs at the same truth\n")
    print("| summary | YADE per-run sd (targets' sd x sqrt 6) | demcal per-run sd | ratio | F-test p (two-sided) | "
          "mean: YADE targets, demcal | difference / its se |")
    print("|---|---|---|---|---|---|---|")
    for j, name in enumerate(NAMES):
        f = (yade_sd[j] / demcal_sd[j]) ** 2
        p = 2 * min(stats.f.sf(f, n_t - 1, n_d - 1), stats.f.cdf(f, n_t - 1, n_d - 1))
        diff = targets[:, j].mean() - runs[:, j].mean()
        se = math.sqrt(targets[:, j].var(ddof=1) / n_t + runs[:, j].var(ddof=1) / n_d)
        print(f"| {name} | {yade_sd[j]:.4g} | {demcal_sd[j]:.4g} | {yade_sd[j] / demcal_sd[j]:.2f} | {p:.2g} | "
              f"{targets[:, j].mean():.5g}, {runs[:, j].mean():.5g} | {diff / se:+.1f} |")
    corr_y, corr_d = np.corrcoef(targets.T), np.corrcoef(runs.T)
    print("\ncorrelations (YADE targets / demcal runs): " + ", ".join(
        f"{NAMES[i]}-{NAMES[j]} {corr_y[i, j]:+.2f} / {corr_d[i, j]:+.2f}" for i in range(3) for j in range(i + 1, 3)))

    # The linear model: the summaries' plane in (friction, log E) near the truth.
    x, y = [], []
    for path in glob.glob(os.path.join(gate, "cal_*", "bayes", "calibration_*", "design.csv")):
        with open(path) as f:
            for r in csv.DictReader(f):
                if r["round"] == "replicate" or r["status"] != "ok":
                    continue
                df, dl = float(r["material.friction_deg"]) - TRUTH_FRICTION, math.log(float(r["material.young_pa"]) / TRUTH_E)
                if abs(df) < 4 and abs(dl) < 0.3:
                    x.append([1, df, dl]), y.append([float(r[k]) for k in NAMES])
    coef = np.linalg.lstsq(np.array(x), np.array(y), rcond=None)[0]
    jac = coef[1:].T  # summaries x (friction, log E)
    inflation = (n_d - 1) / (n_d - len(NAMES) - 2)  # as the likelihood's, were S measured on these runs
    c_model = np.cov(runs.T) * inflation / TARGET_RUNS
    ci = np.linalg.inv(c_model)
    post = np.linalg.inv(jac.T @ ci @ jac)
    gain = post @ jac.T @ ci
    c_yade = np.diag(yade_sd) @ corr_y @ np.diag(yade_sd) / TARGET_RUNS
    print(f"\nlinear model through {len(x)} design runs near the truth; friction (degrees):")
    print(f"- posterior sd under demcal's noise: {math.sqrt(post[0, 0]):.2f}")
    print(f"- scatter of the estimate under demcal's noise: {math.sqrt((gain @ (np.cov(runs.T) / TARGET_RUNS) @ gain.T)[0, 0]):.2f}")
    print(f"- scatter of the estimate under YADE's noise: {math.sqrt((gain @ c_yade @ gain.T)[0, 0]):.2f}")
    print(f"- the calibrations: friction medians' sd over the targets {np.std(medians, ddof=1):.2f}, "
          f"mean posterior sd {np.mean(sds):.2f} (first calibration of each target)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
