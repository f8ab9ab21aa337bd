#!/usr/bin/env python3
"""Coverage of the Bayesian calibration with an external stand-in engine whose truth is exact.

tests/simulators/hyperbolic.py is the engine (through [simulator]): q(eps) hyperbolic with its
strength from the friction angle and its stiffness from E, a dilatancy from the friction, each
with a seeded scatter of a few per cent per run, as a packing's. Each target is the mean of 6 of
its runs (seeds B+1..B+6) at friction 27 degrees, E = 22 MPa; each is calibrated by `demcal
calibrate` (default options, --target-replicas 6, friction in [15, 40], E in [10, 100] MPa log).
The count is of nominal 90 % intervals that hold the truth, with the mean width and the mean
posterior sd against the spread of the medians.

  /usr/bin/python3 bench/calibration/standin_coverage.py --targets 30 --out bench/out/standin_cov [--pool K]

Seconds per target on 2 cores. Needs build/demcal (or DEMCAL=path).
"""
import argparse
import csv
import os
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SIMS = os.path.join(ROOT, "tests", "simulators")
TRUTH = {"material.friction_deg": 27.0, "material.young_pa": 22e6}


def make_target(base, path):
    curves = []
    for seed in range(base + 1, base + 7):
        out = tempfile.mkdtemp()
        subprocess.run([sys.executable, os.path.join(SIMS, "hyperbolic.py"), os.path.join(SIMS, "hyperbolic.toml"), str(seed), out],
                       check=True)
        with open(os.path.join(out, "curve.csv")) as f:
            curves.append(list(csv.DictReader(f)))
    with open(path, "w") as f:
        f.write("axial_strain,q_pa,volumetric_strain\n")
        for k in range(1, len(curves[0])):
            mean = lambda c: sum(float(run[k][c]) for run in curves) / len(curves)  # noqa: E731
            f.write(f"{curves[0][k]['axial_strain']},{mean('q_pa')},{mean('volumetric_strain')}\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--targets", type=int, default=30)
    ap.add_argument("--out", required=True)
    ap.add_argument("--pool", type=int, default=1)
    args = ap.parse_args()
    out = os.path.abspath(args.out)
    os.makedirs(out, exist_ok=True)
    demcal = os.environ.get("DEMCAL", os.path.join(ROOT, "build", "demcal"))
    rows = []
    for t in range(args.targets):
        base = 1000 + 10 * t
        target = os.path.join(out, f"target_{base + 1}.csv")
        cal = os.path.join(out, f"cal_{base + 1}_pool{args.pool}")
        if not os.path.exists(target):
            make_target(base, target)
        summary = os.path.join(cal, "posterior_summary.csv")
        if not os.path.exists(summary):
            subprocess.run([demcal, "calibrate", os.path.join(SIMS, "hyperbolic.toml"), "--param", "material.friction_deg:15:40",
                            "--param", "material.young_pa:1e7:1e8:log", "--target", f"{target}@50e3", "--target-replicas", "6",
                            "--pool", str(args.pool), "--db", os.path.join(out, "demcal.sqlite"), "--out", cal],
                           check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        with open(summary) as f:
            rows.append({r["parameter"]: r for r in csv.DictReader(f)})
    for p, truth in TRUTH.items():
        inside = sum(float(r[p]["q05"]) <= truth <= float(r[p]["q95"]) for r in rows)
        scale = 1e6 if p == "material.young_pa" else 1
        width = statistics.mean(float(r[p]["q95"]) - float(r[p]["q05"]) for r in rows) / scale
        sd = statistics.mean(float(r[p]["sd"]) for r in rows) / scale
        spread = statistics.stdev(float(r[p]["q50"]) for r in rows) / scale
        bias = statistics.mean(float(r[p]["q50"]) for r in rows) / scale - truth / scale
        print(f"{p}: {inside} of {len(rows)} covered; mean 90 % width {width:.4g}, mean sd {sd:.4g}, "
              f"sd of the medians {spread:.4g}, mean median - truth {bias:+.3g}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
