#!/usr/bin/env python3
"""The analytic stand-in's coverage gate (tests/sbc_standin.cpp) on several sets of 200 truths, at
several adaptive batch sizes: how often each set passes, and the coverage pooled over all sets.

One set of 200 truths (the ctest's, --truth-seed 2024) decides a gate whose chance of failing a
correct method is about one in five (two parameters, three checks each); pooling sets separates a
method's fault from a set's draw.

  /usr/bin/python3 bench/calibration/sbc_truth_sets.py --batches 5,32 --truth-seeds 2024,1,7,8,9,10,11,12 \\
      --out bench/out/sbc_batch          # about 2 min per set and batch on one core; 2 at a time

--sbc-args passes more flags to every demcal_sbc run (a variant of the method or of the stand-in, e.g.
--sbc-args="--posterior-replicates 20" or --sbc-args=--heteroscedastic, with the = since the value starts
with a dash); give each variant its own --out.
Sets already in --out (b{batch}_s{seed}.txt) are read, not run again. Needs build/tests/demcal_sbc.
"""
import argparse
import concurrent.futures as cf
import os
import re
import subprocess
import sys

from scipy import stats

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
NAMES = ("friction", "modulus")


def run_set(sbc, out, batch, seed, extra):
    path = os.path.join(out, f"b{batch}_s{seed}.txt")
    if not os.path.exists(path):
        with open(path + ".tmp", "w") as f:
            subprocess.run([sbc, "--truths", "200", "--batch", str(batch), "--truth-seed", str(seed), *extra], stdout=f,
                           stderr=subprocess.STDOUT, env=dict(os.environ, OMP_NUM_THREADS="1"))
        os.replace(path + ".tmp", path)
    return path


def parse(path):
    text = open(path).read()
    head = re.search(r"(\d+) truths, ([\d.]+) runs and ([\d.]+) adaptive rounds", text)
    out = {"truths": int(head.group(1)), "runs": float(head.group(2)), "rounds": float(head.group(3)),
           "passed": "gate passed" in text}
    for name in NAMES:
        m = re.search(rf"{name}\s+90 % coverage ([\d.]+) .*?50 % coverage ([\d.]+) .*?rank chi2 p ([\d.e+-]+), mean 90 % width ([\d.]+)", text)
        hist = re.search(rf"{name}\s+rank histogram:((?: \d+)+)", text)
        out[name] = {"c90": float(m.group(1)), "c50": float(m.group(2)), "p": float(m.group(3)), "width": float(m.group(4)),
                     "hist": [int(x) for x in hist.group(1).split()]}
    for half in ("lower", "upper"):  # absent from the output of older builds: counted as no truths
        m = re.search(rf"friction in the {half} half of the box \((\d+)\): 90 % coverage friction ([\d.]+), modulus ([\d.]+)", text)
        out[half] = (int(m.group(1)), float(m.group(2)), float(m.group(3))) if m else (0, 0.0, 0.0)
    return out


def band(p, n):
    """Exact two-sided 95 % binomial acceptance band, as the ctest's."""
    lo = next(k for k in range(n + 1) if stats.binom.cdf(k, n, p) >= 0.025)
    hi = next(k for k in range(n, -1, -1) if stats.binom.sf(k - 1, n, p) >= 0.025)
    return lo / n, hi / n


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--batches", default="5,32")
    ap.add_argument("--truth-seeds", default="2024,1,7,8,9,10,11,12")
    ap.add_argument("--out", required=True)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--sbc", default=os.path.join(ROOT, "build", "tests", "demcal_sbc"))
    ap.add_argument("--sbc-args", default="", help="more demcal_sbc flags for every set, space-separated")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    batches = [int(b) for b in a.batches.split(",")]
    seeds = [int(s) for s in a.truth_seeds.split(",")]
    with cf.ThreadPoolExecutor(a.jobs) as ex:
        paths = {(b, s): ex.submit(run_set, a.sbc, a.out, b, s, a.sbc_args.split()) for b in batches for s in seeds}
        sets = {k: parse(f.result()) for k, f in paths.items()}

    print("| batch | sets passing the gate | runs per calibration | adaptive rounds | " +
          " | ".join(f"{n}: 90 % / 50 % coverage pooled, rank chi2 p pooled" for n in NAMES) + " |")
    print("|---|---|---|---|" + "---|" * len(NAMES))
    for b in batches:
        rows = [sets[(b, s)] for s in seeds]
        n = sum(r["truths"] for r in rows)
        cells = [f"{sum(r['passed'] for r in rows)} of {len(rows)} "
                 f"(failing: {', '.join(str(s) for s in seeds if not sets[(b, s)]['passed']) or 'none'})",
                 f"{sum(r['runs'] for r in rows) / len(rows):.1f}", f"{sum(r['rounds'] for r in rows) / len(rows):.2f}"]
        for name in NAMES:
            c90 = sum(r[name]["c90"] * r["truths"] for r in rows) / n
            c50 = sum(r[name]["c50"] * r["truths"] for r in rows) / n
            hist = [sum(r[name]["hist"][k] for r in rows) for k in range(10)]
            p = stats.chisquare(hist).pvalue
            b90, b50 = band(0.9, n), band(0.5, n)
            cells.append(f"{c90:.3f} [{b90[0]:.3f}, {b90[1]:.3f}] / {c50:.3f} [{b50[0]:.3f}, {b50[1]:.3f}], p {p:.2g}")
        print(f"| {b} | " + " | ".join(cells) + " |")
    print(f"\n{len(seeds)} sets of 200 truths each ({', '.join(map(str, seeds))}); pooled bands: exact binomial 95 %.")
    # Where the noise varies over the box, one S for the whole box errs in opposite directions on
    # the two halves; the pooled coverage hides that.
    print("\n| batch | 90 % coverage, truths in the lower / upper friction half: friction | modulus |\n|---|---|---|")
    for b in batches:
        rows = [sets[(b, s)] for s in seeds]
        cov = {h: [sum(r[h][0] * r[h][k] for r in rows) / max(1, sum(r[h][0] for r in rows)) for k in (1, 2)] for h in ("lower", "upper")}
        print(f"| {b} | {cov['lower'][0]:.3f} / {cov['upper'][0]:.3f} | {cov['lower'][1]:.3f} / {cov['upper'][1]:.3f} |")
    print("\n| batch | set | " + " | ".join(f"{n} 90 % / 50 % / p" for n in NAMES) + " | gate |")
    print("|---|---|" + "---|" * len(NAMES) + "---|")
    for b in batches:
        for s in seeds:
            r = sets[(b, s)]
            print(f"| {b} | {s} | " + " | ".join(f"{r[n]['c90']:.3f} / {r[n]['c50']:.3f} / {r[n]['p']:.2g}" for n in NAMES) +
                  f" | {'pass' if r['passed'] else 'FAIL'} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
