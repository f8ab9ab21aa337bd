#!/usr/bin/env python3
"""Kumara et al. (seeds 000/001) against a demcal sweep over sample.fine_mass_fraction x
triaxial.relative_density: void-ratio extremes and the void ratios reached against 001 Table 2
(TARGETS.md a.3, a.8'), and the strength checks (q_peak and phi_peak per fraction and Dr).

    bench/kumara/compare.py OUT_DIR [--particles N] [--clumps]

OUT_DIR is the sweep's --out folder (density.csv, points.csv). Prints a markdown report. With
--clumps the compaction frictions are set beside 000 Table 2's (Kumara & Hayano, clumps) and the
extremes' minimum against 000's 50 % sand.
"""
import csv
import math
import sys

# 001 Table 2 (verbatim) and the extremes derived from it (TARGETS.md a.3).
TABLE2 = {  # sand %: (e at Dr 50 %, e at Dr 80 %, e_max, e_min)
    0: (0.632, 0.566, 0.742, 0.522),
    15: (0.485, 0.429, 0.578, 0.392),
    30: (0.403, 0.342, 0.505, 0.301),
    50: (0.450, 0.396, 0.540, 0.360),
    70: (0.519, 0.460, 0.617, 0.421),
    100: (0.646, 0.574, 0.766, 0.526),
}
FRACTION = "sample.fine_mass_fraction"
DR = "triaxial.relative_density"
# 000 Table 2 (verbatim): phi_iso of the clumps at Dr 50 % and 80 %, degrees.
TABLE2_000 = {0: (17.5, 5.0), 15: (14.0, 5.0), 30: (13.5, 4.5), 50: (12.0, 4.5), 70: (18.0, 8.7), 100: (21.0, 6.0)}


def rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def pct(x):
    return int(round(100 * float(x)))


def stones(n, x, r3=64.0):
    return n * (1 - x) / ((1 - x) + x * r3)


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    out = sys.argv[1]
    particles = int(sys.argv[sys.argv.index("--particles") + 1]) if "--particles" in sys.argv else None
    clumps = "--clumps" in sys.argv
    density = rows(f"{out}/density.csv")
    points = rows(f"{out}/points.csv")
    by = {}  # (sand %, Dr) -> {quantity: row}
    for p in points:
        by.setdefault((pct(p[FRACTION]), float(p[DR])), {})[p["quantity"]] = p

    print("| sand % | e_min | e_min (001) | e_max | e_max (001) | Dr | phi_iso (deg) | e | e (001) | Dr reached |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    extremes = {}
    for d in sorted(density, key=lambda d: (float(d[DR]), float(d[FRACTION]))):
        s, dr = pct(d[FRACTION]), float(d[DR])
        ref = TABLE2.get(s)
        e_ref = (ref[0] if abs(dr - 0.5) < 1e-9 else ref[1] if abs(dr - 0.8) < 1e-9 else math.nan) if ref else math.nan
        extremes[s] = (float(d["e_min"]), float(d["e_max"]))
        print(f"| {s} | {float(d['e_min']):.3f} ± {float(d['e_min_halfwidth95']):.3f} | {ref[3] if ref else 'n/a'} "
              f"| {float(d['e_max']):.3f} ± {float(d['e_max_halfwidth95']):.3f} | {ref[2] if ref else 'n/a'} | {dr:g} "
              f"| {float(d['phi_iso_deg']):.2f} | {float(d['e_reached']):.3f} ± {float(d['e_reached_halfwidth95']):.3f} "
              f"| {e_ref:.3f} | {float(d['relative_density_reached']):.3f} |")
    print()
    fr = sorted(extremes)
    if fr:
        at_min = min(fr, key=lambda s: extremes[s][0])
        at_max = min(fr, key=lambda s: extremes[s][1])
        print(f"- e_min is lowest at {at_min} % sand, e_max at {at_max} % "
              + ("(000's clumps: both at 50 %, as its lab)." if clumps else "(001's DEM: both at 30 %; its lab: 50 %)."))
    if clumps:
        print()
        print("| sand % | phi_iso Dr 50 % (deg) | 000 | phi_iso Dr 80 % (deg) | 000 |")
        print("|---|---|---|---|---|")
        phi = {(pct(d[FRACTION]), float(d[DR])): float(d["phi_iso_deg"]) for d in density}
        for s in sorted({k[0] for k in phi}):
            ref = TABLE2_000.get(s, (math.nan, math.nan))
            print(f"| {s} | {phi.get((s, 0.5), math.nan):.2f} | {ref[0]} | {phi.get((s, 0.8), math.nan):.2f} | {ref[1]} |")
        print()
        within = [s for s in fr if s in TABLE2 and abs(extremes[s][0] - TABLE2[s][3]) <= 0.03]
        if not clumps:
            print(f"- e_min within ±0.03 of 001's derived e_min at: {', '.join(map(str, within)) or 'none'} % sand.")
        print("- e_max - e_min: " + ", ".join(f"{s} %: {extremes[s][1] - extremes[s][0]:.3f}" for s in fr) +
              ("." if clumps else " (001: 0.18 to 0.24)."))
    print()

    print("| sand % | Dr | n | q_peak (kPa) | phi_peak (deg) | E50 (MPa) |"
          + (" stones |" if particles else ""))
    print("|---|---|---|---|---|---|" + ("---|" if particles else ""))
    for (s, dr) in sorted(by, key=lambda k: (k[1], k[0])):
        q, phi, e50 = (by[(s, dr)][k] for k in ("q_peak_pa", "phi_peak_deg", "E50_pa"))
        line = (f"| {s} | {dr:g} | {q['n']} | {float(q['mean']) / 1e3:.1f} ± {float(q['halfwidth95']) / 1e3:.1f} "
                f"| {float(phi['mean']):.2f} ± {float(phi['halfwidth95']):.2f} "
                f"| {float(e50['mean']) / 1e6:.2f} ± {float(e50['halfwidth95']) / 1e6:.2f} |")
        if particles:
            n = stones(particles, s / 100)
            line += f" {n:.0f}{' (< 50)' if 0 < n < 50 else ''} |"
        print(line)
    print()
    for dr in sorted({k[1] for k in by}):
        q = {s: (float(by[(s, dr)]["q_peak_pa"]["mean"]), float(by[(s, dr)]["q_peak_pa"]["halfwidth95"])) for (s, d) in by if d == dr}
        best = max(q, key=lambda s: q[s][0])
        print(f"- Dr {dr:g}: q_peak is highest at {best} % sand (001: 30 %)"
              + (f"; q_peak(0 %) {'>' if q[0][0] > q[100][0] else '<='} q_peak(100 %)"
                 f" ({q[0][0] / 1e3:.1f} ± {q[0][1] / 1e3:.1f} against {q[100][0] / 1e3:.1f} ± {q[100][1] / 1e3:.1f} kPa; 001: >)"
                 if 0 in q and 100 in q else "") + ".")
    drs = sorted({k[1] for k in by})
    if len(drs) == 2:
        lo, hi = drs
        order = [s for s in sorted({k[0] for k in by}) if (s, lo) in by and (s, hi) in by]
        stronger = [s for s in order if float(by[(s, hi)]["q_peak_pa"]["mean"]) > float(by[(s, lo)]["q_peak_pa"]["mean"])]
        print(f"- q_peak at Dr {hi:g} above Dr {lo:g} at {len(stronger)} of {len(order)} fractions "
              f"({', '.join(map(str, stronger))} %; 001: at every fraction).")


if __name__ == "__main__":
    main()
