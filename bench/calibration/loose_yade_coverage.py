#!/usr/bin/env python3
"""The cross-engine loose gate as a coverage count: many YADE targets, each calibrated by demcal.

Each target is the mean curve of 6 fresh YADE runs (seeds B+1..B+6) of the dense calibration spec
made loose (compaction friction 20 degrees) at friction 30 degrees and E = 60 MPa, made by
bench/yade/make_reference.py exactly as experiments/jimenez/reference/yade_loose_50kpa_seeds101.csv
was. Each is then calibrated by bench/calibration/loose_yade.sh with METHODS=bayes (the loose box,
1000 spheres, --target-replicas 6). The count is of the nominal 90 % intervals that hold the truth.

  /usr/bin/python3 bench/calibration/loose_yade_coverage.py --bases 500,600,...,1600 --out bench/out/loose_cov

Targets and calibrations already in --out are reused (a rerun after an interruption continues).
About 2.5 min per target on 2 cores (1 min of YADE, 75 s of demcal). Needs yade and build/demcal.
"""
import argparse
import csv
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TRUTH = {"material.friction_deg": 30.0, "material.young_pa": 60e6}
SPEC = "experiments/jimenez/dense_calibration.toml"


LOOSE_SETS = ("material.friction_deg=30", "material.young_pa=60e6", "triaxial.compaction_friction_deg=20")


def make_target(base, path, sets=LOOSE_SETS, max_strain=0.05):
    if os.path.exists(path):
        return
    seeds = ",".join(str(base + k) for k in range(1, 7))
    command = ["/usr/bin/python3", "bench/yade/make_reference.py", SPEC, path, "--seeds", seeds, "--max-strain", str(max_strain),
               "--jobs", "2"]
    for s in sets:
        command += ["--set", s]
    subprocess.run(command, cwd=ROOT, check=True, stdout=subprocess.DEVNULL)


def calibrate(target, out):
    summary = os.path.join(out, "bayes", "posterior_summary.csv")
    if not os.path.exists(summary):
        subprocess.run(["bench/calibration/loose_yade.sh", out, target], cwd=ROOT, check=True,
                       env=dict(os.environ, METHODS="bayes"), stdout=subprocess.DEVNULL)
    with open(summary) as f:
        return {row["parameter"]: row for row in csv.DictReader(f)}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bases", required=True, help="comma-separated seed bases B (seeds B+1..B+6 per target)")
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    out = os.path.abspath(args.out)
    os.makedirs(out, exist_ok=True)
    bases = [int(b) for b in args.bases.split(",")]
    rows = []
    for n, base in enumerate(bases):
        target = os.path.join(out, f"yade_loose_50kpa_seeds{base + 1}.csv")
        print(f"target {n + 1}/{len(bases)}: YADE seeds {base + 1}-{base + 6}", file=sys.stderr, flush=True)
        make_target(base, target)
        post = calibrate(target, os.path.join(out, f"cal_{base + 1}"))
        rows.append((base, post))

    # One verdict per target and parameter, used by the CSV, the table and the counts.
    verdicts = [(base, post, {p: float(post[p]["q05"]) <= truth <= float(post[p]["q95"]) for p, truth in TRUTH.items()})
                for base, post in rows]
    with open(os.path.join(out, "coverage.csv"), "w") as f:
        f.write("seeds,parameter,truth,q05,q50,q95,covered\n")
        for base, post, inside in verdicts:
            for p, truth in TRUTH.items():
                f.write(f"{base + 1}-{base + 6},{p},{truth},{post[p]['q05']},{post[p]['q50']},{post[p]['q95']},{int(inside[p])}\n")
    print("| target (YADE seeds) | friction q05, q50, q95 (deg) | E q05, q50, q95 (MPa) |")
    print("|---|---|---|")
    for base, post, inside in verdicts:
        fr, e = post["material.friction_deg"], post["material.young_pa"]
        miss = {p: "" if inside[p] else " (miss)" for p in TRUTH}
        print(f"| {base + 1}-{base + 6} | {float(fr['q05']):.2f}, {float(fr['q50']):.2f}, {float(fr['q95']):.2f}"
              f"{miss['material.friction_deg']} | {float(e['q05']) / 1e6:.1f}, {float(e['q50']) / 1e6:.1f}, "
              f"{float(e['q95']) / 1e6:.1f}{miss['material.young_pa']} |")
    for p, truth in TRUTH.items():
        covered = sum(inside[p] for _, _, inside in verdicts)
        below = sum(float(post[p]["q50"]) < truth for _, post, _ in verdicts)
        print(f"{p}: {covered} of {len(rows)} nominal 90 % intervals cover the truth; "
              f"median below the truth in {below} of {len(rows)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
