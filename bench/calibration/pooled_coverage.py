#!/usr/bin/env python3
"""Coverage of pooled calibrations on cross-engine targets, loose or dense.

--kind loose (the default): each target is made as bench/calibration/loose_yade_coverage.py makes it
(the mean curve of 6 fresh YADE runs at friction 30 degrees, E = 60 MPa, the dense calibration spec
compacted at 20 degrees), then calibrated once by `demcal calibrate --pool K`
(bench/calibration/loose_yade.sh with METHODS=bayes).
--kind dense: the README's main job on fresh targets: each the mean of 6 fresh YADE runs of
experiments/jimenez/dense_calibration.toml at its truth (friction 27 degrees, E = 22 MPa, as
reference/yade_dense_50kpa.csv), calibrated by `demcal calibrate` on that spec's own [calibration]
table with --target in place of its reference and --pool K.
--kind dense20: the same, sheared to 20 % axial strain (YADE's runs and demcal's end at 20.5 %), so
that the volumetric summary is read past the peak, where the dense sample dilates.
From the same runs it counts, for k = 1 .. K, how often the nominal 90 % interval of the first k
calibrations pooled (an equal mixture of their posterior draws) holds the truth, and the mean width.
k = 1 is the single calibration of the default first seed.

  /usr/bin/python3 bench/calibration/pooled_coverage.py --bases 500,600,700 --pool 3 --out bench/out/pooled_cov

--least-squares also runs least squares on each target (3 replicas, budget 60, the same database) and
counts its 95 % intervals beside. Targets and calibrations already in --out are reused. About 1 min of YADE and K x 75 s of demcal per
target on 2 cores. Needs yade and build/demcal.
"""
import argparse
import csv
import json
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from loose_yade_coverage import LOOSE_SETS, ROOT, SPEC, TRUTH, make_target  # noqa: E402

DENSE_TRUTH = {"material.friction_deg": 27.0, "material.young_pa": 22e6}
DENSE_SETS = ("material.friction_deg=27", "material.young_pa=22e6")
MAX_STRAIN = {"loose": 0.05, "dense": 0.05, "dense20": 0.2}  # the targets' last point


def kind_args(kind):
    """What a kind adds to the spec's own problem, for demcal calibrate by either method."""
    if kind == "dense20":
        # As make_reference.py writes it (Python repr), so that both engines stop at the same strain.
        return ["--set", f"triaxial.final_axial_strain={MAX_STRAIN[kind] + 0.005}"]
    if kind == "loose":  # loose_yade.sh's problem
        return ["--set", "triaxial.compaction_friction_deg=20", "--param", "material.friction_deg:10:40",
                "--param", "material.young_pa:5e6:2e8:log", "--target-replicas", "6"]
    return []


def calibrate(kind, target, cal, pool, first_seed=None, predictive_runs=10):
    if os.path.exists(os.path.join(cal, "bayes", "posterior_summary.csv")):
        return
    extra = ["--pool", str(pool), "--predictive-runs", str(predictive_runs)] + \
        (["--first-seed", str(first_seed)] if first_seed is not None else [])
    if kind == "loose":
        subprocess.run(["bench/calibration/loose_yade.sh", cal, target, *extra], cwd=ROOT, check=True,
                       env=dict(os.environ, METHODS="bayes"), stdout=subprocess.DEVNULL)
        return
    os.makedirs(cal, exist_ok=True)
    subprocess.run([os.environ.get("DEMCAL", "./build/demcal"), "calibrate", SPEC, "--target", f"{target}@50e3", *extra, *kind_args(kind),
                    "--db", os.path.join(cal, "demcal.sqlite"), "--out", os.path.join(cal, "bayes")],
                   cwd=ROOT, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def least_squares(kind, target, cal):
    """Least squares on the same target and database (3 replicas, budget 60, as loose_yade.sh); its best.json."""
    best = os.path.join(cal, "least_squares", "best.json")
    if not os.path.exists(best):
        args = [os.environ.get("DEMCAL", "./build/demcal"), "calibrate", SPEC, "--method", "least-squares", "--seeds", "3",
                "--budget", "60", "--target", f"{target}@50e3", "--db", os.path.join(cal, "demcal.sqlite"),
                "--out", os.path.join(cal, "least_squares"), *kind_args(kind)]
        subprocess.run(args, cwd=ROOT, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    with open(best) as f:
        return json.load(f)


def quantile(values, q):
    """Linear interpolation between order statistics, as the calibration's own summary."""
    v = sorted(values)
    pos = q * (len(v) - 1)
    lo = int(pos)
    hi = min(lo + 1, len(v) - 1)
    return v[lo] + (pos - lo) * (v[hi] - v[lo])


def draws(path, parameters):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return {p: [float(r[p]) for r in rows] for p in parameters}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bases", required=True, help="comma-separated seed bases B (YADE seeds B+1..B+6 per target)")
    ap.add_argument("--pool", type=int, default=3)
    ap.add_argument("--kind", choices=("loose", "dense", "dense20"), default="loose")
    ap.add_argument("--out", required=True)
    ap.add_argument("--predictive-runs", type=int, default=10,
                    help="each calibration's runs at posterior draws (0 saves them: they do not enter the posterior)")
    ap.add_argument("--least-squares", action="store_true",
                    help="also least squares on each target (3 replicas, budget 60), its 95 %% intervals counted beside")
    args = ap.parse_args()
    out = os.path.abspath(args.out)
    os.makedirs(out, exist_ok=True)
    bases = [int(b) for b in args.bases.split(",")]
    truth = TRUTH if args.kind == "loose" else DENSE_TRUTH
    results = []  # (base, {k: {parameter: (q05, q50, q95)}})
    fits = {}  # base: least squares' best.json
    for n, base in enumerate(bases):
        target = os.path.join(out, f"yade_{args.kind}_50kpa_seeds{base + 1}.csv")
        cal = os.path.join(out, f"cal_{base + 1}")
        print(f"target {n + 1}/{len(bases)}: YADE seeds {base + 1}-{base + 6}", file=sys.stderr, flush=True)
        make_target(base, target, LOOSE_SETS if args.kind == "loose" else DENSE_SETS, MAX_STRAIN[args.kind])
        calibrate(args.kind, target, cal, args.pool, predictive_runs=args.predictive_runs)
        each = [draws(os.path.join(cal, "bayes", f"calibration_{k + 1}", "posterior_samples.csv"), truth) for k in range(args.pool)]
        by_k = {}
        for k in range(1, args.pool + 1):
            # An equal mixture: as many draws from each calibration, picked evenly (as --pool writes them).
            fewest = min(len(e["material.friction_deg"]) for e in each[:k])
            pick = lambda v: [v[(2 * i + 1) * len(v) // (2 * fewest)] for i in range(fewest)]  # noqa: E731
            by_k[k] = {p: tuple(quantile(sum((pick(e[p]) for e in each[:k]), []), q) for q in (0.05, 0.5, 0.95)) for p in truth}
        results.append((base, by_k))
        if args.least_squares:
            fits[base] = least_squares(args.kind, target, cal)

    with open(os.path.join(out, "coverage.csv"), "w") as f:
        f.write("seeds,calibrations,parameter,truth,q05,q50,q95,covered\n")
        for base, by_k in results:
            for k, post in by_k.items():
                for p, t in truth.items():
                    lo, mid, hi = post[p]
                    f.write(f"{base + 1}-{base + 6},{k},{p},{t},{lo},{mid},{hi},{int(lo <= t <= hi)}\n")
    print("| calibrations pooled | friction covered | mean friction 90 % width (deg) | E covered | mean E 90 % width (MPa) |")
    print("|---|---|---|---|---|")
    for k in range(1, args.pool + 1):
        cells = []
        for p, t in truth.items():
            inside = sum(by_k[k][p][0] <= t <= by_k[k][p][2] for _, by_k in results)
            width = sum(by_k[k][p][2] - by_k[k][p][0] for _, by_k in results) / len(results)
            cells += [f"{inside} of {len(results)}", f"{width / (1e6 if p == 'material.young_pa' else 1):.2f}"]
        print(f"| {k} | " + " | ".join(cells) + " |")
    if fits:
        # Least squares: best +- its Student-t 95 % halfwidth; a parameter it calls not identified
        # has no interval to count (it is counted apart, as the honesty the gate keeps).
        with open(os.path.join(out, "least_squares.csv"), "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["seeds", "parameter", "truth", "best", "halfwidth95", "identification", "covered"])
            for base, b in fits.items():
                for p, t in truth.items():
                    best, hw = b["parameters"][p], b["interval_95_halfwidths"][p]
                    w.writerow([f"{base + 1}-{base + 6}", p, t, best, hw, b["identification"][p], int(hw is not None and abs(best - t) <= hw)])
        print("| least squares | friction: 95 % intervals covering | not identified | mean 95 % width (deg) | "
              "E: covering | not identified | mean width (MPa) |")
        print("|---|---|---|---|---|---|---|")
        cells = []
        for p, t in truth.items():
            hws = [(b["parameters"][p], b["interval_95_halfwidths"][p], b["identification"][p]) for b in fits.values()]
            given = [(x, hw) for x, hw, _ in hws if hw is not None]
            inside = sum(abs(x - t) <= hw for x, hw in given)
            unidentified = sum(not ident.startswith("identified") for _, _, ident in hws)
            width = sum(2 * hw for _, hw in given) / max(1, len(given))
            cells += [f"{inside} of {len(fits)}", str(unidentified), f"{width / (1e6 if p == 'material.young_pa' else 1):.2f}"]
        print("| 3 replicas, budget 60 | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
