#!/usr/bin/env python3
"""McDowell & Li's breakage study (seed 003, Table 2 and Figs. 6-8) with demcal.

Runs experiments/mcdowell/scaled_ballast.toml at sigma3 = 15 and 200 kPa for clumps without
asperities and with 8 asperities at bond strengths 5e8, 5e7, 5e6, 5e5 Pa (normal = shear), and,
with --asperity-counts, the 1-, 3- and 6-asperity clumps at 5e7 Pa. Prints a markdown table:
e0, peak mobilised friction angle, volumetric strain at the peak and at the end (compression
positive), dilatancy at the end (d eps_v / d eps_a, negative = dilating), and the percentage of
broken asperity bonds at the start of shearing and at the end.

Usage: python3 bench/mcdowell/breakage.py [--seeds 1] [--jobs 2] [--out bench/out/mcdowell]
       [--particles 750] [--final-strain 0.10] [--asperity-counts]
"""
import argparse
import concurrent.futures as cf
import csv
import json
import math
import os
import subprocess
import sys

root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(sys.argv[0]))))
spec = os.path.join(root, "experiments", "mcdowell", "scaled_ballast.toml")
demcal = os.environ.get("DEMCAL", os.path.join(root, "build", "demcal"))  # a copy, so that rebuilding cannot change a running study

ap = argparse.ArgumentParser()
ap.add_argument("--seeds", type=int, default=1)
ap.add_argument("--jobs", type=int, default=2)
ap.add_argument("--out", default=os.path.join(root, "bench", "out", "mcdowell"))
ap.add_argument("--particles", type=int, default=750)
ap.add_argument("--final-strain", type=float, default=0.10)
ap.add_argument("--asperity-counts", action="store_true")
ap.add_argument("--spec", default=spec, help="spec file (default: experiments/mcdowell/scaled_ballast.toml)")
args = ap.parse_args()
os.makedirs(args.out, exist_ok=True)
spec = args.spec

sys.path.insert(0, os.path.dirname(os.path.abspath(sys.argv[0])))
from bare_core import write_bare_core_spec  # noqa: E402

with open(spec) as f:
    no_bonds_spec = write_bare_core_spec(f.read(), os.path.join(args.out, "scaled_ballast_no_asperities.toml"))

cases = [("none", 0, None)]
cases += [("a8", 8, s) for s in (5e8, 5e7, 5e6, 5e5)]
if args.asperity_counts:
    cases += [(f"a{n}", n, 5e7) for n in (1, 3, 6)]
runs = []
for sigma3 in (15e3, 200e3):
    for label, count, strength in cases:
        for seed in range(1, args.seeds + 1):
            runs.append((sigma3, label, count, strength, seed))


def run(case):
    sigma3, label, count, strength, seed = case
    name = f"s{int(sigma3 / 1e3)}k_{label}" + (f"_{strength:.0e}" if strength else "") + f"_seed{seed}"
    out = os.path.join(args.out, name)
    cmd = [demcal, "run", spec if count else no_bonds_spec, "--seed", str(seed), "--out", out,
           "--set", f"sample.particles={args.particles}", "--set", f"triaxial.confining_pa={sigma3}",
           "--set", f"triaxial.final_axial_strain={args.final_strain}"]
    if count:
        cmd += ["--set", f'sample.clump_template="mcdowell_tetra10_a{count}"',
                "--set", f"bonds.normal_strength_pa={strength}", "--set", f"bonds.shear_strength_pa={strength}"]
    if not os.path.exists(os.path.join(out, "summary.json")):
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    with open(os.path.join(out, "summary.json")) as f:
        summary = json.load(f)
    with open(os.path.join(out, "curve.csv")) as f:
        rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(f)]
    return case, " ".join(cmd), summary, rows


def stats(values):
    n = len(values)
    m = sum(values) / n
    if n < 2:
        return f"{m:.3g}"
    sd = math.sqrt(sum((v - m) ** 2 for v in values) / (n - 1))
    from scipy.stats import t
    return f"{m:.3g} +- {t.ppf(0.975, n - 1) * sd / math.sqrt(n):.2g}"


results = {}
with cf.ThreadPoolExecutor(args.jobs) as pool:
    for case, cmd, summary, rows in pool.map(run, runs):
        sigma3, label, count, strength, seed = case
        if summary["status"] != "ok":
            print(f"# {cmd}: {summary['status']}", file=sys.stderr)
            continue
        peak = max(rows, key=lambda r: r["phi_mob_deg"])
        tail = [r for r in rows if r["axial_strain"] >= rows[-1]["axial_strain"] - 0.02]
        slope = (tail[-1]["volumetric_strain"] - tail[0]["volumetric_strain"]) / (tail[-1]["axial_strain"] - tail[0]["axial_strain"])
        results.setdefault((sigma3, label, strength), []).append({
            "e0": summary["e0"], "phi_peak": peak["phi_mob_deg"], "eps_a_peak": peak["axial_strain"],
            "eps_v_peak": peak["volumetric_strain"], "eps_v_end": rows[-1]["volumetric_strain"], "dilatancy": slope,
            "broken_start": 100 * rows[0]["broken_bond_fraction"], "broken_end": 100 * rows[-1]["broken_bond_fraction"],
            "seconds": summary["wall_seconds"]})

print(f"Command: python3 bench/mcdowell/breakage.py --seeds {args.seeds} --particles {args.particles} "
      f"--final-strain {args.final_strain}" + (" --asperity-counts" if args.asperity_counts else ""))
print()
print("| sigma3 (kPa) | asperities | strength (Pa) | e0 | phi_peak (deg) | eps_a at peak | eps_v at peak | eps_v at end | "
      "d eps_v/d eps_a at end | broken at shear start (%) | broken at end (%) | run time (s) |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|")
for (sigma3, label, strength), rs in sorted(results.items(), key=lambda kv: (kv[0][0], kv[0][1] != "none", kv[0][1], -(kv[0][2] or 0))):
    col = lambda k: stats([r[k] for r in rs])
    print(f"| {sigma3 / 1e3:g} | {label[1:] if label != 'none' else 0} | {strength or '-':} | {col('e0')} | {col('phi_peak')} | "
          f"{col('eps_a_peak')} | {col('eps_v_peak')} | {col('eps_v_end')} | {col('dilatancy')} | {col('broken_start')} | "
          f"{col('broken_end')} | {col('seconds')} |")
