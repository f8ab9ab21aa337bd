#!/usr/bin/python3
"""Simulation-based calibration of `demcal calibrate --method bayes` on the DEM itself (the
acceptance gate of BAYES.md 3): K truths drawn from the prior box, each made into a lab CSV by demcal
runs at the truth with their own seeds, each calibrated by the whole Bayesian method; counts how
many nominal 90 % intervals cover the truth (the gate: at least 23 of 30 per parameter) and writes the
ranks of the truths among the posterior draws (a U-shaped histogram means overconfidence).

The reduced cell: the dense calibration spec of the README made loose (compaction friction 20
degrees) at 500 spheres, sigma3 = 50 kPa, friction in [10, 40] degrees and E in [5, 200] MPa on a log
scale (the loose problem); each target is the mean curve of 3 specimens (runs of 3 seeds at
the truth; --target-replicas 3), since one 500-sphere loose specimen scatters q_peak by 14 %. Every
calibration uses the same replicate and design seeds, but each target's last strain point differs a
little and sets the runs' final strain, so no run is shared: every truth is a whole, independent
calibration (about 55 runs and 3 target runs; 1540 runs for 30 truths, 18 minutes on 2 cores).

With --own-seeds each calibration draws its own replicates and design (first seed 1001 + 10000 (k + 1)),
so that the count carries the calibration's own draw as the cross-engine gate does; --pool K pools K
calibrations per truth (calibrate --pool K).

Usage (from the repository root, after building):
  /usr/bin/python3 bench/calibration/dem_coverage.py [--truths 30] [--particles 500] [--out bench/out/dem_coverage]
      [--demcal build/demcal] [--own-seeds] [--pool K] [--need 23]
"""
import argparse, csv, math, os, random, subprocess, sys

SPEC = 'experiments/jimenez/dense_calibration.toml'
BOX = [('material.friction_deg', 10.0, 40.0, False), ('material.young_pa', 5e6, 2e8, True)]


def physical(u, lo, hi, log):
    return lo * (hi / lo) ** u if log else lo + u * (hi - lo)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--truths', type=int, default=30)
    ap.add_argument('--particles', type=int, default=500)
    ap.add_argument('--out', default='bench/out/dem_coverage')
    ap.add_argument('--first', type=int, default=0, help='first truth index (to extend a study)')
    ap.add_argument('--specimens', type=int, default=3, help='runs averaged into each target')
    ap.add_argument('--demcal', default='./build/demcal', help='the demcal binary')
    ap.add_argument('--own-seeds', action='store_true',
                    help='each calibration at its own first seed (1001 + 10000 (k + 1) for truth k): its own replicates and design')
    ap.add_argument('--pool', type=int, default=1, help='calibrations pooled per truth (calibrate --pool K)')
    ap.add_argument('--need', type=int, default=23, help='the gate: intervals of 30 that must cover (scaled to the truths run)')
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    db = os.path.join(a.out, 'demcal.sqlite')
    sets = ['--set', f'sample.particles={a.particles}', '--set', 'triaxial.compaction_friction_deg=20']
    rng = random.Random(20261215)
    truths = [[rng.random() for _ in BOX] for _ in range(a.first + a.truths)]
    rows = []
    for k in range(a.first, a.first + a.truths):
        u = truths[k]
        x = [physical(ui, lo, hi, log) for ui, (_, lo, hi, log) in zip(u, BOX)]
        tdir = os.path.join(a.out, f'truth_{k:02d}')
        target = os.path.join(tdir, 'target.csv')
        if not os.path.exists(target):
            seeds = [7000 + a.specimens * k + i for i in range(a.specimens)]
            curves = []
            for seed in seeds:
                run = [a.demcal, 'run', SPEC] + sets + ['--set', f'{BOX[0][0]}={x[0]:.10g}', '--set', f'{BOX[1][0]}={x[1]:.10g}',
                                                              '--set', 'triaxial.final_axial_strain=0.055', '--seed', str(seed),
                                                              '--db', db, '--out', os.path.join(tdir, f'target_{seed}')]
                done = subprocess.run(run, capture_output=True, text=True)
                if done.returncode != 0:
                    break
                curves.append(list(csv.DictReader(open(os.path.join(tdir, f'target_{seed}', 'curve.csv')))))
            if len(curves) != len(seeds):
                print(f'truth {k}: a target run failed ({done.returncode}): {done.stderr[-500:]}', file=sys.stderr)
                continue
            n = min(len(c) for c in curves)
            mean = lambda i, key: sum(float(c[i][key]) for c in curves) / len(curves)
            with open(target, 'w') as f:
                f.write(f'# mean of demcal runs, seeds {seeds}, at {BOX[0][0]}={x[0]:.6g} {BOX[1][0]}={x[1]:.6g} '
                        f'({a.particles} spheres, loose)\n')
                f.write('axial_strain,q_pa,volumetric_strain\n')
                for i in range(1, n, 2):
                    eps = mean(i, 'axial_strain')
                    if eps > 0.05:
                        break
                    f.write(f"{eps:.6g},{mean(i, 'q_pa'):.6g},{mean(i, 'volumetric_strain'):.6g}\n")
        cal = [a.demcal, 'calibrate', SPEC] + sets + ['--method', 'bayes', '--predictive-runs', '0', '--target', f'{target}@50e3',
                                                            '--target-replicas', str(a.specimens), '--db', db, '--out', os.path.join(tdir, 'bayes')]
        if a.own_seeds:
            cal += ['--first-seed', str(1001 + 10000 * (k + 1))]
        if a.pool > 1:
            cal += ['--pool', str(a.pool)]
        for name, lo, hi, log in BOX:
            cal += ['--param', f'{name}:{lo:g}:{hi:g}' + (':log' if log else '')]
        done = subprocess.run(cal, capture_output=True, text=True)
        if done.returncode != 0:
            print(f'truth {k}: calibration failed ({done.returncode}): {done.stderr[-800:]}', file=sys.stderr)
            continue
        summary = {r['parameter']: r for r in csv.DictReader(open(os.path.join(tdir, 'bayes', 'posterior_summary.csv')))}
        draws = list(csv.DictReader(open(os.path.join(tdir, 'bayes', 'posterior_samples.csv'))))
        row = {'truth': k}
        for (name, lo, hi, log), xi in zip(BOX, x):
            s = summary[name]
            v = sorted(float(d[name]) for d in draws[::8])
            row[name] = xi
            row[name + '_q05'], row[name + '_q95'] = float(s['q05']), float(s['q95'])
            row[name + '_covered'] = int(float(s['q05']) <= xi <= float(s['q95']))
            row[name + '_rank_decile'] = min(9, sum(1 for d in v if d < xi) * 10 // (len(v) + 1))
            row[name + '_verdict'] = s['identification'] if a.pool == 1 else f"identified in {s['identified_in']} of {a.pool}"
        singles = [os.path.join(tdir, 'bayes', f'calibration_{j + 1}', 'posterior_summary.csv') for j in range(a.pool)] if a.pool > 1 else \
            [os.path.join(tdir, 'bayes', 'posterior_summary.csv')]
        row['dem_runs'] = sum(int(next(csv.DictReader(open(f)))['dem_runs']) for f in singles)
        if a.pool > 1:  # the first calibration alone is the unpooled one at that first seed
            first = {r['parameter']: r for r in csv.DictReader(open(singles[0]))}
            for name, xi in zip((b[0] for b in BOX), x):
                row[name + '_single_covered'] = int(float(first[name]['q05']) <= xi <= float(first[name]['q95']))
        rows.append(row)
        print(f"truth {k}: " + ', '.join(f"{n} {row[n]:.4g} in [{row[n + '_q05']:.4g}, {row[n + '_q95']:.4g}] "
                                         f"{'yes' if row[n + '_covered'] else 'NO'}" for n, *_ in BOX), flush=True)
    if not rows:
        sys.exit('no calibration finished')
    with open(os.path.join(a.out, 'coverage.csv'), 'w', newline='') as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    n = len(rows)
    for name, *_ in BOX:
        cov = sum(r[name + '_covered'] for r in rows)
        hist = [sum(1 for r in rows if r[name + '_rank_decile'] == b) for b in range(10)]
        need = math.ceil(a.need / 30 * n)
        print(f'{name}: {cov} of {n} nominal 90 % intervals cover the truth (gate: at least {need}); rank deciles {hist}')
        if a.pool > 1:
            print(f"{name}, the first calibration alone: {sum(r[name + '_single_covered'] for r in rows)} of {n}")
    print(f"mean DEM runs per calibration {sum(r['dem_runs'] for r in rows) / n:.1f}")


if __name__ == '__main__':
    main()
