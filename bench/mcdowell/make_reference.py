#!/usr/bin/env python3
"""A demcal-made reference curve at known parameter values, for calibration recovery checks.

Runs `demcal run SPEC --seed S --set ...` for each seed and writes the mean q, volumetric strain and
broken-bond fraction at regular axial strains as a lab CSV, with a header that
records the command, the overrides, the seeds and the broken-bond fractions.

Usage: python3 bench/mcdowell/make_reference.py SPEC OUT.csv --seeds 2001,2002,2003,2004 [--set key=value ...]
       [--step 0.0025] [--jobs 2]
"""
import argparse
import concurrent.futures as cf
import csv
import os
import subprocess
import sys
import tempfile

import numpy as np

root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(sys.argv[0]))))
demcal = os.environ.get("DEMCAL", os.path.join(root, "build", "demcal"))
ap = argparse.ArgumentParser()
ap.add_argument("spec")
ap.add_argument("out")
ap.add_argument("--seeds", required=True)
ap.add_argument("--set", action="append", default=[])
ap.add_argument("--step", type=float, default=0.0025)
ap.add_argument("--jobs", type=int, default=2)
a = ap.parse_args()
seeds = [int(s) for s in a.seeds.split(",")]
work = tempfile.mkdtemp(prefix="demcal_ref_")


def run(seed):
    out = os.path.join(work, f"seed{seed}")
    cmd = [demcal, "run", a.spec, "--seed", str(seed), "--out", out] + sum((["--set", s] for s in a.set), [])
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    with open(os.path.join(out, "curve.csv")) as f:
        return [{k: float(v) for k, v in r.items()} for r in csv.DictReader(f)]


with cf.ThreadPoolExecutor(a.jobs) as pool:
    curves = list(pool.map(run, seeds))
end = min(c[-1]["axial_strain"] for c in curves)
strains = np.arange(a.step, end + 1e-12, a.step)
q = np.array([np.interp(strains, [r["axial_strain"] for r in c], [r["q_pa"] for r in c]) for c in curves])
v = np.array([np.interp(strains, [r["axial_strain"] for r in c], [r["volumetric_strain"] for r in c]) for c in curves])
b = np.array([np.interp(strains, [r["axial_strain"] for r in c], [r["broken_bond_fraction"] for r in c]) for c in curves])
with open(a.out, "w") as f:
    f.write(f"# Mean of {len(seeds)} demcal runs of {os.path.relpath(a.spec, root)}\n")
    f.write("# made by: /usr/bin/python3 bench/mcdowell/make_reference.py " + " ".join(sys.argv[1:]) + "\n")
    f.write(f"# seeds: {a.seeds}; broken bond fraction at the end per seed: "
            + " ".join(f"{c[-1]['broken_bond_fraction']:.4f}" for c in curves) + "\n")
    f.write(f"# q_pa sd over seeds at the last point: {q[:, -1].std(ddof=1) if len(seeds) > 1 else 0:.1f} Pa\n")
    f.write("axial_strain,q_pa,volumetric_strain,broken_bond_fraction\n")
    for e, qq, vv, bb in zip(strains, q.mean(axis=0), v.mean(axis=0), b.mean(axis=0)):
        f.write(f"{e:.6g},{qq:.8g},{vv:.8g},{bb:.8g}\n")
print(a.out)
