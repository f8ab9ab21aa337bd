#!/usr/bin/env python3
"""Clump grains against plain spheres, per sphere: the shear phase's sphere-steps per second.

A clump spec (default Ngo's library ballast, 25 to 40 spheres a grain) is run on one thread to a small
axial strain by `demcal_bench shear`; then the same spec with plain spheres (the clump keys dropped,
sample.shape = "sphere") at the clump run's sphere count. Rounds alternate the two, so that a slow
spell of the shared machine hits both; the ratio is of the medians. Also prints where the clump run's
shear time goes, by engine stage.

  /usr/bin/python3 bench/clump_rate.py --rounds 3 --out bench/out/clump_rate
  /usr/bin/python3 bench/clump_rate.py --rounds 3 --spec experiments/jimenez/dense_calibration.toml --set sample.particles=500 \
      --clump-set 'sample.shape="clump"' --clump-set 'sample.clump_template="kumara_clump4"' --out bench/out/clump_rate4
"""
import argparse
import json
import os
import re
import statistics
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CLUMP_KEYS = ("clump_template", "clump_choice", "clump_placement")


def sphere_spec(clump_spec_path, out_path):
    """The spec with its clump keys dropped and sample.shape = "sphere" (a line filter: the bench's specs are flat TOML)."""
    lines = []
    with open(clump_spec_path) as f:
        for line in f:
            key = line.split("=")[0].strip()
            if key in CLUMP_KEYS:
                continue
            if key == "shape":
                line = 'shape = "sphere"\n'
            lines.append(line)
    with open(out_path, "w") as f:
        f.writelines(lines)


def run(bench, spec, strain, seed, overrides):
    out = subprocess.run([bench, "shear", spec, str(strain), str(seed), *overrides], cwd=ROOT, check=True,
                         capture_output=True, text=True).stdout
    return json.loads(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--spec", default="experiments/ngo/ballast_triaxial.toml")
    ap.add_argument("--strain", type=float, default=0.02)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--set", action="append", default=[], help="KEY=VALUE for both runs")
    ap.add_argument("--clump-set", action="append", default=[],
                    help="KEY=VALUE for the clump run only (a sphere spec made clumps: sample.shape=\"clump\" ...)")
    ap.add_argument("--bench", default=os.path.join(ROOT, "build", "demcal_bench"))
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    spheres_path = os.path.join(os.path.abspath(args.out), "spheres.toml")
    sphere_spec(os.path.join(ROOT, args.spec), spheres_path)
    clumps, spheres = [], []
    for k in range(args.rounds):
        clumps.append(run(args.bench, args.spec, args.strain, args.seed, args.set + args.clump_set))
        n = clumps[0]["spheres"]
        spheres.append(run(args.bench, spheres_path, args.strain, args.seed, args.set + [f"sample.particles={n}"]))
        print(f"round {k + 1}/{args.rounds}: clumps {clumps[-1]['shear_sphere_steps_per_s']:.3g}, "
              f"spheres {spheres[-1]['shear_sphere_steps_per_s']:.3g} sphere-steps/s", file=sys.stderr, flush=True)
    with open(os.path.join(args.out, "runs.json"), "w") as f:
        json.dump({"clumps": clumps, "spheres": spheres}, f, indent=1)
    rate_c = statistics.median(r["shear_sphere_steps_per_s"] for r in clumps)
    rate_s = statistics.median(r["shear_sphere_steps_per_s"] for r in spheres)
    c0 = clumps[0]
    print(f"clumps: {c0['grains']} grains, {c0['spheres']} spheres ({c0['spheres'] / c0['grains']:.1f} a grain), "
          f"dt {c0['dt_s']:.3g} s; spheres: {spheres[0]['spheres']}, dt {spheres[0]['dt_s']:.3g} s")
    print(f"shear phase, median of {args.rounds}: clumps {rate_c:.3g}, plain spheres {rate_s:.3g} sphere-steps/s; "
          f"plain / clumps {rate_s / rate_c:.2f}")
    for name, runs in (("clumps", clumps), ("spheres", spheres)):
        total = {s: statistics.median(r["shear_stage_seconds"][s] / r["shear_wall_seconds"] for r in runs)
                 for s in runs[0]["shear_stage_seconds"]}
        per_step = statistics.median(r["shear_wall_seconds"] / r["shear_steps"] / r["spheres"] * 1e9 for r in runs)
        shares = ", ".join(f"{s} {100 * v:.0f} %" for s, v in total.items() if v >= 0.005)
        print(f"{name}: {per_step:.1f} ns per sphere-step; shear time by stage: {shares}; "
              f"neighbour builds {runs[0]['shear_neighbor_builds']} in {runs[0]['shear_steps']} steps")
    return 0


if __name__ == "__main__":
    sys.exit(main())
