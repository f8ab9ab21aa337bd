#!/usr/bin/env python3
"""Repeatability of a calibration: one cross-engine target calibrated at several first seeds.

The target is made as bench/calibration/pooled_coverage.py makes it (the mean curve of 6 fresh YADE
runs, seeds B+1..B+6, loose or dense); it is then calibrated once per --first-seeds value, each with
--pool K and a fresh database. With K > 1 the first seeds must be at least 1000 K apart, so that no two
calibrations share a seed. The gate: every two 90 % intervals overlap, and the sd of the medians over
the first seeds is at most the mean posterior sd.

  /usr/bin/python3 bench/calibration/repeatability.py --base 500 --first-seeds 1001,4001,7001,10001,13001 \\
      --pool 3 --out bench/out/repeatability

Calibrations already in --out are reused. About K x 75 s of demcal per first seed on 2 cores.
"""
import argparse
import csv
import itertools
import os
import statistics
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from loose_yade_coverage import LOOSE_SETS, TRUTH, make_target  # noqa: E402
from pooled_coverage import DENSE_SETS, DENSE_TRUTH, calibrate  # noqa: E402


def summary(cal):
    with open(os.path.join(cal, "bayes", "posterior_summary.csv")) as f:
        return {row["parameter"]: row for row in csv.DictReader(f)}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--base", type=int, required=True, help="the target's YADE seeds are base+1..base+6")
    ap.add_argument("--first-seeds", required=True, help="comma-separated --first-seed values")
    ap.add_argument("--pool", type=int, default=3)
    ap.add_argument("--kind", choices=("loose", "dense"), default="loose")
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    seeds = [int(s) for s in args.first_seeds.split(",")]
    if len(seeds) < 2:
        ap.error("--first-seeds: at least two values")
    for a, b in itertools.combinations(sorted(seeds), 2):
        if b - a < 1000 * args.pool:
            ap.error(f"--first-seeds {a} and {b}: with --pool {args.pool} they must be at least {1000 * args.pool} apart")
    out = os.path.abspath(args.out)
    os.makedirs(out, exist_ok=True)
    truth = TRUTH if args.kind == "loose" else DENSE_TRUTH
    target = os.path.join(out, f"yade_{args.kind}_50kpa_seeds{args.base + 1}.csv")
    make_target(args.base, target, LOOSE_SETS if args.kind == "loose" else DENSE_SETS)
    rows = {}
    for n, seed in enumerate(seeds):
        print(f"calibration {n + 1}/{len(seeds)}: --first-seed {seed} --pool {args.pool}", file=sys.stderr, flush=True)
        cal = os.path.join(out, f"cal_{seed}")
        calibrate(args.kind, target, cal, args.pool, seed)
        rows[seed] = summary(cal)

    scale = {"material.friction_deg": 1.0, "material.young_pa": 1e6}
    print(f"target: YADE seeds {args.base + 1}-{args.base + 6} ({args.kind}); --pool {args.pool}\n")
    print("| --first-seed | " + " | ".join(f"{p}: median [90 %] (sd)" for p in truth) + " |")
    print("|---|" + "---|" * len(truth))
    for seed in seeds:
        cells = []
        for p, t in truth.items():
            r, s = rows[seed][p], scale[p]
            miss = "" if float(r["q05"]) <= t <= float(r["q95"]) else ", miss"
            cells.append(f"{float(r['q50']) / s:.2f} [{float(r['q05']) / s:.2f}, {float(r['q95']) / s:.2f}] "
                         f"({float(r['sd']) / s:.2f}){miss}")
        print(f"| {seed} | " + " | ".join(cells) + " |")
    print()
    passed = True
    for p in truth:
        s = scale[p]
        medians = [float(rows[k][p]["q50"]) / s for k in seeds]
        mean_sd = statistics.fmean(float(rows[k][p]["sd"]) / s for k in seeds)
        spread = statistics.stdev(medians)
        disjoint = [(a, b) for a, b in itertools.combinations(seeds, 2)
                    if float(rows[a][p]["q95"]) < float(rows[b][p]["q05"]) or float(rows[b][p]["q95"]) < float(rows[a][p]["q05"])]
        ok = not disjoint and spread <= mean_sd
        passed &= ok
        print(f"{p}: sd of the medians {spread:.3f}, mean posterior sd {mean_sd:.3f} (ratio {spread / mean_sd:.2f}); "
              f"pairs of intervals that do not overlap: {len(disjoint)} of {len(seeds) * (len(seeds) - 1) // 2}"
              f"{' ' + str(disjoint) if disjoint else ''}: {'pass' if ok else 'FAIL'}")
    return 0 if passed else 1


if __name__ == "__main__":
    sys.exit(main())
