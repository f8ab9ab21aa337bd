#!/usr/bin/env python3
"""Two demcal_bench binaries timed against each other on the same packings, in alternation.

This VM's rate at 50,000 spheres moves by 20-30 % between consecutive runs, so a change to the
engine is judged by the median of alternated single runs (A, B, A, B, ...), never by one run each.
Each run replays a packing that `demcal_bench dense N STEPS FILE` wrote, with fixed walls, and
prints its particle-steps per second and its final-state hash; the hashes of A and B must agree
(a layout change must not change a bit), else the script says so and exits 1.

  bench/ab_replay.py --a OLD_BINARY --b NEW_BINARY --rounds 6 dense1000.data dense50000.data

Cost growth is rate(smallest) / rate(largest) - 1 per binary, from the medians.
"""
import argparse
import json
import statistics
import subprocess
import sys


def replay(binary, data, warmup, steps):
    out = subprocess.run([binary, "replay", data, str(warmup), str(steps)], check=True, capture_output=True, text=True)
    r = json.loads(out.stdout.strip().splitlines()[-1])
    return r["particles"], r["particle_steps_per_s"], r["state_hash"]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--a", required=True, help="the reference binary")
    ap.add_argument("--b", required=True, help="the changed binary")
    ap.add_argument("--rounds", type=int, default=6)
    ap.add_argument("--particle-steps", type=float, default=2e7, help="per run (steps = this / N, at least 50)")
    ap.add_argument("data", nargs="+", help="packings written by demcal_bench dense")
    args = ap.parse_args()

    rates = {}  # (label, particles) -> [rates]
    hashes = {}
    sizes = []
    for data in args.data:
        n, _, _ = replay(args.a, data, 0, 1)
        sizes.append((n, data))
    sizes.sort()
    for rnd in range(args.rounds):
        for n, data in sizes:
            steps = max(50, int(args.particle_steps / n))
            order = [("a", args.a), ("b", args.b)] if rnd % 2 == 0 else [("b", args.b), ("a", args.a)]
            for label, binary in order:
                _, rate, h = replay(binary, data, 20, steps)
                rates.setdefault((label, n), []).append(rate)
                hashes.setdefault((label, n), set()).add(h)
        print(f"round {rnd + 1}/{args.rounds} done", file=sys.stderr, flush=True)

    ok = True
    print("| N | A median | B median | B / A | B faster in |")
    print("|---|---|---|---|---|")
    for n, _ in sizes:
        a, b = rates[("a", n)], rates[("b", n)]
        wins = sum(1 for x, y in zip(a, b) if y > x)
        print(f"| {n} | {statistics.median(a):.4g} | {statistics.median(b):.4g} | "
              f"{statistics.median(b) / statistics.median(a):.3f} | {wins} of {len(a)} |")
        if hashes[("a", n)] != hashes[("b", n)] or len(hashes[("a", n)]) != 1:
            ok = False
            print(f"N = {n}: final-state hashes differ: A {sorted(hashes[('a', n)])}, B {sorted(hashes[('b', n)])}")
    lo, hi = sizes[0][0], sizes[-1][0]
    for label in ("a", "b"):
        growth = statistics.median(rates[(label, lo)]) / statistics.median(rates[(label, hi)]) - 1
        print(f"cost growth {lo} -> {hi}, {label.upper()}: {100 * growth:.0f} %")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
