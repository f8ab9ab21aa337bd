#!/usr/bin/python3
"""Runs the same triaxial spec in demcal and in YADE over several seeds and prints the means and
95 % Student-t intervals of e0, q_peak, E0, q_ult, E50 and the end volumetric strain side by side, with the YADE reference
runs of ../shared/reference/yade_jimenez_base/ as a third column when they are there.

Every quantity is computed from the curves by the same code here (E0 and q_ult: least-squares fit
of q = eps / (1/E0 + eps/q_ult) over the whole curve), so the engines are compared, not two
post-processors.

Usage (from the repository root, after building and `scripts/install-deps.sh --bench`):
  /usr/bin/python3 bench/yade/compare.py [--spec experiments/jimenez/clean_ballast.toml] [--seeds 5] [--first-seed 1]
                                [--jobs 2] [--out bench/out/compare] [--set section.key=value ...]
Besides the table of quantities it prints the whole curve strain by strain (q and eps_v of each engine
with 95 % t intervals, their difference with its Welch band and p) and writes OUT/parity.csv, the
mean curves and the band of their difference on a 200-point strain grid. Last, the per-run noise of
the Bayesian calibration's summaries (log q_peak, log E50, end eps_v; calibrate/summaries.hpp) in each
engine, with the F-test of their ratio: what a calibration's replicates measure in demcal and what a
YADE target's runs scatter by. --summary-to STRAIN reads those on each curve up to that strain only,
as a calibration reads a target that ends there.
"""
import argparse, concurrent.futures as cf, csv, glob, json, math, os, subprocess, sys, time

import numpy as np
from scipy import optimize, stats

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def read_curve(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    col = lambda *names: np.array([float(r[next(n for n in names if n in r)]) for r in rows])
    out = {'eps': col('axial_strain'), 'q': col('q_pa', 'q'), 'e': col('void_ratio')}
    if rows and 'volumetric_strain' in rows[0]:
        out['ev'] = col('volumetric_strain')
    return out


def secant_e50(eps, q):
    """q_peak / 2 over the strain where q first reaches it, along straight lines from the origin
    through the points (as calibrate/summaries.cpp reads it)."""
    k = int(np.argmax(q))
    half = q[k] / 2
    j = next(i for i in range(k + 1) if q[i] >= half)
    e_prev, q_prev = (eps[j - 1], q[j - 1]) if j > 0 else (0.0, 0.0)
    t = (half - q_prev) / (q[j] - q_prev) if q[j] > q_prev else 1.0
    return half / (e_prev + t * (eps[j] - e_prev))


def metrics(curve):
    eps, q = curve['eps'], curve['q']
    k = int(np.argmax(q))
    out = {'e0': curve['e'][0], 'q_peak': q[k], 'E50': secant_e50(eps, q)}
    model = lambda x, e0, qu: x / (1 / e0 + x / qu)
    (e0, qu), _ = optimize.curve_fit(model, eps, q, p0=(2 * q[k] / max(eps[k], 1e-3) * 5, q[k]), maxfev=20000)
    out['E0'], out['q_ult'] = e0, qu
    out['ev_end'] = curve['ev'][-1] if 'ev' in curve else float('nan')  # compression positive, demcal's sign
    return out


def table_of_summaries(paths, summary_to, step=0.0025):
    """Per run: log q_peak, log E50, end eps_v. With summary_to, on the curve read at the strains a
    target made by bench/yade/make_reference.py has (step, 2 step, .. summary_to), as a calibration
    reads a run against that target; otherwise on the whole curve."""
    rows = []
    for p in paths:
        c = read_curve(p)
        if summary_to is not None:
            points = np.arange(1, int(round(summary_to / step)) + 1) * step
            c = {'eps': points, 'q': np.interp(points, c['eps'], c['q']), 'ev': np.interp(points, c['eps'], c['ev'])}
        rows.append([math.log(c['q'].max()), math.log(secant_e50(c['eps'], c['q'])), c['ev'][-1]])
    return np.array(rows)


def noise_table(d, y, summary_to):
    names = ('log q_peak', 'log E50', 'end eps_v')
    upto = f', curves read to {summary_to:g} axial strain' if summary_to is not None else ''
    print(f'\nper-run noise of the calibration summaries (demcal n={len(d)}, YADE n={len(y)}{upto})\n')
    print('| summary | sd demcal | sd YADE | ratio YADE / demcal (95 % F interval) | F-test p (two-sided) |\n|---|---|---|---|---|')
    for j, name in enumerate(names):
        sd_d, sd_y = d[:, j].std(ddof=1), y[:, j].std(ddof=1)
        f = (sd_y / sd_d) ** 2
        dfy, dfd = len(y) - 1, len(d) - 1
        p = 2 * min(stats.f.sf(f, dfy, dfd), stats.f.cdf(f, dfy, dfd))
        lo, hi = math.sqrt(f / stats.f.ppf(0.975, dfy, dfd)), math.sqrt(f / stats.f.ppf(0.025, dfy, dfd))
        print(f'| {name} | {sd_d:.4g} | {sd_y:.4g} | {sd_y / sd_d:.2f} [{lo:.2f}, {hi:.2f}] | {p:.2g} |')
    cd, cy = np.corrcoef(d.T), np.corrcoef(y.T)
    print('\ncorrelations (demcal / YADE): ' + ', '.join(
        f'{names[i]}-{names[j]} {cd[i, j]:+.2f} / {cy[i, j]:+.2f}' for i in range(3) for j in range(i + 1, 3)))


def interval(values):
    v = np.asarray(values, float)
    n = len(v)
    mean, sd = v.mean(), v.std(ddof=1)
    return mean, stats.t.ppf(0.975, n - 1) * sd / math.sqrt(n), n


def run(cmd, log):
    t = time.time()
    with open(log, 'w') as f:
        code = subprocess.call(cmd, stdout=f, stderr=subprocess.STDOUT)
    if code != 0:
        raise SystemExit(f'failed ({code}): {" ".join(cmd)}; see {log}')
    return time.time() - t


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--spec', default='experiments/jimenez/clean_ballast.toml')
    ap.add_argument('--seeds', type=int, default=5)
    ap.add_argument('--first-seed', type=int, default=1, help='seeds first-seed .. first-seed + seeds - 1 in each engine')
    ap.add_argument('--jobs', type=int, default=2)
    ap.add_argument('--out', default='bench/out/compare')
    ap.add_argument('--set', action='append', default=[])
    ap.add_argument('--no-run', action='store_true', help='only compare the runs already in --out')
    ap.add_argument('--summary-to', type=float, default=None, help='read the noise table on each curve up to this axial strain')
    ap.add_argument('--reference', default=os.path.join(ROOT, '..', 'shared', 'reference', 'yade_jimenez_base'))
    ap.add_argument('--demcal', default=os.path.join(ROOT, 'build', 'demcal'), help='the demcal binary to compare')
    a = ap.parse_args()
    demcal = os.path.abspath(a.demcal)
    if not a.no_run and not os.access(demcal, os.X_OK):
        raise SystemExit(f'{demcal}: not found or not executable (build first, or pass --demcal)')
    jobs = []
    for s in range(a.first_seed, a.first_seed + a.seeds):
        d_out, y_out = os.path.join(a.out, 'demcal', f'seed{s}'), os.path.join(a.out, 'yade', f'seed{s}')
        os.makedirs(d_out, exist_ok=True)
        os.makedirs(y_out, exist_ok=True)
        sets = sum((['--set', x] for x in a.set), [])
        jobs.append((os.path.join(d_out, 'log.txt'), [demcal, 'run', a.spec, '--seed', str(s), '--out', d_out] + sets))
        jobs.append((os.path.join(y_out, 'log.txt'),
                     ['yade', '-j1', '-n', '-x', os.path.join(ROOT, 'simulators', 'yade', 'triaxial.py'), a.spec, str(s), y_out] + a.set))
    t0 = time.time()
    if not a.no_run:
        with cf.ThreadPoolExecutor(a.jobs) as pool:
            list(pool.map(lambda j: run(j[1], j[0]), jobs))
        print(f'# {len(jobs)} runs in {time.time() - t0:.0f} s ({a.jobs} at a time)\n')

    sources = {'demcal': sorted(glob.glob(os.path.join(a.out, 'demcal', 'seed*', 'curve.csv'))),
               'YADE (this run)': sorted(glob.glob(os.path.join(a.out, 'yade', 'seed*', 'curve.csv')))}
    ref = sorted(glob.glob(os.path.join(a.reference, 'seed*.csv')))
    if ref and not a.set and a.spec.endswith('clean_ballast.toml'):
        sources['YADE reference'] = ref
    table = {name: [metrics(read_curve(p)) for p in paths] for name, paths in sources.items()}
    names = list(table)
    units = {'e0': ('e0', 1, '{:.4f} +- {:.4f}'), 'q_peak': ('q_peak (kPa)', 1e-3, '{:.1f} +- {:.1f}'),
             'E0': ('E0 (MPa)', 1e-6, '{:.2f} +- {:.2f}'), 'q_ult': ('q_ult (kPa)', 1e-3, '{:.1f} +- {:.1f}'),
             'E50': ('E50 (MPa)', 1e-6, '{:.2f} +- {:.2f}'),
             'ev_end': ('end eps_v (%)', 100, '{:.2f} +- {:.2f}')}
    print('| quantity | ' + ' | '.join(f'{n} (n={len(table[n])})' for n in names) + ' | demcal vs YADE: Welch p |')
    print('|---' * (len(names) + 2) + '|')
    for key, (label, scale, fmt) in units.items():
        cells = []
        for n in names:
            m, h, _ = interval([r[key] for r in table[n]])
            cells.append(fmt.format(m * scale, h * scale))
        p = stats.ttest_ind([r[key] for r in table['demcal']], [r[key] for r in table['YADE (this run)']], equal_var=False).pvalue
        print(f'| {label} | ' + ' | '.join(cells) + f' | {p:.2f} |')

    # Mean curves on one strain grid: the largest gap of mean q as a share of the mean peak, and of
    # mean volumetric strain in absolute terms, over the strain both engines reached.
    def curves(paths):
        out = []
        for p in paths:
            with open(p) as f:
                rows = list(csv.DictReader(f))
            out.append({k: np.array([float(r[k]) for r in rows]) for k in ('axial_strain', 'q_pa', 'volumetric_strain')})
        return out
    cd, cy = curves(sources['demcal']), curves(sources['YADE (this run)'])
    top = min(min(c['axial_strain'][-1] for c in cd), min(c['axial_strain'][-1] for c in cy))
    grid = np.linspace(0.005, top, 200)
    on_grid = lambda cs, k: np.array([np.interp(grid, c['axial_strain'], c[k]) for c in cs])
    def gap(k):
        d, y = on_grid(cd, k), on_grid(cy, k)
        diff = d.mean(axis=0) - y.mean(axis=0)
        se2d, se2y = d.var(axis=0, ddof=1) / len(d), y.var(axis=0, ddof=1) / len(y)
        dof = (se2d + se2y) ** 2 / (se2d ** 2 / (len(d) - 1) + se2y ** 2 / (len(y) - 1))  # Welch
        band = stats.t.ppf(0.975, dof) * np.sqrt(se2d + se2y)
        return diff, band, 0.5 * (d.mean(axis=0).max() + y.mean(axis=0).max())
    dq, bq, peak = gap('q_pa')
    dv, bv, _ = gap('volumetric_strain')
    print(f'\nmean curves, axial strain 0.005-{top:.3f} (200 points): |q_demcal - q_YADE| at most '
          f'{100 * np.abs(dq).max() / peak:.1f} % of the peak, on average {100 * np.abs(dq).mean() / peak:.1f} %; '
          f'inside the 95 % band of the difference at {100 * np.mean(np.abs(dq) <= bq):.0f} % of points; '
          f'|eps_v gap| at most {np.abs(dv).max():.4f}, inside its band at {100 * np.mean(np.abs(dv) <= bv):.0f} % of points')

    # The whole curve, strain by strain: each engine's mean with its 95 % t interval, the difference
    # with the Welch 95 % band, and the Welch p, at round strains up to the end; every grid point in
    # parity.csv.
    def at_strains(k, scale, fmt_value):
        d, y = on_grid(cd, k), on_grid(cy, k)
        rows = []
        for e in (0.01, 0.02, 0.05, 0.10, 0.15, 0.20):
            if e > top + 1e-9:
                continue
            i = int(np.argmin(np.abs(grid - e)))
            md, hd, _ = interval(d[:, i])
            my, hy, _ = interval(y[:, i])
            p = stats.ttest_ind(d[:, i], y[:, i], equal_var=False).pvalue
            diff = dq[i] if k == 'q_pa' else dv[i]
            band = bq[i] if k == 'q_pa' else bv[i]
            rows.append(f'| {100 * grid[i]:.0f} | {fmt_value.format(md * scale, hd * scale)} | {fmt_value.format(my * scale, hy * scale)} | '
                        f'{fmt_value.format(diff * scale, band * scale)} | {p:.2f} |')
        return rows
    print('\n| axial strain (%) | q demcal (kPa) | q YADE (kPa) | difference +- Welch 95 % | Welch p |\n|---|---|---|---|---|')
    print('\n'.join(at_strains('q_pa', 1e-3, '{:.1f} +- {:.1f}')))
    print('\n| axial strain (%) | eps_v demcal (%) | eps_v YADE (%) | difference +- Welch 95 % | Welch p |\n|---|---|---|---|---|')
    print('\n'.join(at_strains('volumetric_strain', 100, '{:.2f} +- {:.2f}')))
    with open(os.path.join(a.out, 'parity.csv'), 'w') as f:
        f.write('axial_strain,q_demcal_pa,q_yade_pa,q_difference_pa,q_band95_pa,ev_demcal,ev_yade,ev_difference,ev_band95\n')
        qd, qy = on_grid(cd, 'q_pa').mean(axis=0), on_grid(cy, 'q_pa').mean(axis=0)
        vd, vy = on_grid(cd, 'volumetric_strain').mean(axis=0), on_grid(cy, 'volumetric_strain').mean(axis=0)
        for i in range(len(grid)):
            f.write(f'{grid[i]:.6g},{qd[i]:.6g},{qy[i]:.6g},{dq[i]:.6g},{bq[i]:.6g},{vd[i]:.6g},{vy[i]:.6g},{dv[i]:.6g},{bv[i]:.6g}\n')

    noise_table(table_of_summaries(sources['demcal'], a.summary_to), table_of_summaries(sources['YADE (this run)'], a.summary_to),
                a.summary_to)

    def rate(pattern, key):
        vals = []
        for p in glob.glob(os.path.join(a.out, pattern, 'seed*', 'summary.json')):
            with open(p) as f:
                vals.append(json.load(f)[key])
        return np.mean(vals) if vals else float('nan')
    print(f'\nthroughput, whole run (demcal) {rate("demcal", "particle_steps_per_s"):.3g} particle-steps/s; '
          f'YADE shear phase {rate("yade", "shear_particle_steps_per_s"):.3g} particle-steps/s '
          f'(runs {a.jobs} at a time, so both share the machine)')


if __name__ == '__main__':
    main()
