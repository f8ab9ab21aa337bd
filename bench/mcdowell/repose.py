#!/usr/bin/env python3
"""Angle of repose against the number of asperities (McDowell & Li, seed 003, Fig. 9) with `demcal heap`.

Heaps of the tetrahedral clump with 0, 1, 3, 6 and 8 asperities (bonds of 5e7 Pa) from
experiments/mcdowell/scaled_ballast.toml. Heap stresses are a few kPa, so E and the bond stiffness are
set 10 times lower than the triaxial spec's (overlaps stay below 0.2 % of a radius) for a 3 times
longer time step. Prints a markdown table: angle of the flank fit +- its standard error, the cone
angle atan(H / R), height, toe radius, broken bonds, steps, run time.

Usage: python3 bench/mcdowell/repose.py [--particles 300] [--seeds 1] [--jobs 1] [--out bench/out/repose]
"""
import argparse
import concurrent.futures as cf
import json
import math
import os
import subprocess
import sys

root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(sys.argv[0]))))
demcal = os.environ.get("DEMCAL", os.path.join(root, "build", "demcal"))
ap = argparse.ArgumentParser()
ap.add_argument("--particles", type=int, default=300)
ap.add_argument("--seeds", type=int, default=1)
ap.add_argument("--jobs", type=int, default=1)
ap.add_argument("--out", default=os.path.join(root, "bench", "out", "repose"))
ap.add_argument("--counts", default="0,1,3,6,8", help="asperity counts")
ap.add_argument("--spec", default=os.path.join(root, "experiments", "mcdowell", "scaled_ballast.toml"))
args = ap.parse_args()
os.makedirs(args.out, exist_ok=True)
sys.path.insert(0, os.path.dirname(os.path.abspath(sys.argv[0])))
from bare_core import write_bare_core_spec  # noqa: E402

with open(args.spec) as f:
    no_bonds_spec = write_bare_core_spec(f.read(), os.path.join(args.out, "scaled_ballast_no_asperities.toml"))
soft = ["--set", "material.young_pa=3.7e7"]
runs = [(int(n), seed) for n in args.counts.split(",") for seed in range(1, args.seeds + 1)]


def run(case):
    n, seed = case
    out = os.path.join(args.out, f"a{n}_seed{seed}")
    cmd = [demcal, "heap", args.spec if n else no_bonds_spec, "--seed", str(seed), "--out", out,
           "--set", f"sample.particles={args.particles}"] + soft
    if n:
        cmd += ["--set", f'sample.clump_template="mcdowell_tetra10_a{n}"', "--set", "bonds.normal_stiffness_pa_m=1.8e9",
                "--set", "bonds.shear_stiffness_pa_m=1.8e9"]
    if not os.path.exists(os.path.join(out, "heap.json")) or json.load(open(os.path.join(out, "heap.json")))["status"] != "ok":
        subprocess.run(cmd, stdout=subprocess.DEVNULL)
    return case, " ".join(cmd), json.load(open(os.path.join(out, "heap.json")))


print(f"Command: python3 bench/mcdowell/repose.py --particles {args.particles} --seeds {args.seeds} --counts {args.counts}")
print()
print("| asperities | seed | angle of repose, flank fit (deg) | cone angle (deg) | height (m) | toe radius (m) | broken bonds | touched walls | steps | run time (s) |")
print("|---|---|---|---|---|---|---|---|---|---|")
with cf.ThreadPoolExecutor(args.jobs) as pool:
    for (n, seed), cmd, h in pool.map(run, runs):
        if h["status"] != "ok":
            print(f"| {n} | {seed} | {h['status']} | | | | | | | |")
            continue
        print(f"| {n} | {seed} | {h['angle_of_repose_deg']:.1f} +- {h['angle_standard_error_deg']:.1f} | {h['cone_angle_deg']:.1f} | "
              f"{h['height_m']:.4f} | {h['toe_radius_m']:.4f} | {h['broken_bonds']} | {h['touched_walls']} | "
              f"{h['settle_steps'] + h['release_steps']} | {h['wall_seconds']:.0f} |", flush=True)
