#!/usr/bin/env python3
"""Ngo et al.'s (seed 004) fresh and clay-fouled ballast in the triaxial cell (seeds/TARGETS.md c.3-c.5,
checks c.8 1, 3, 4 and 5): angular grains of the six-grain library at VCI 0, 25 and 50 % and
sigma3 10, 30 and 60 kPa, replicated over seeds, in two variants (c.3):
  A (mechanistic): the ballast's friction fixed at the spec's, whatever the VCI;
  B (Ngo's): the ballast's friction lowered per VCI (--mu-b, one coefficient per VCI after the first).

Usage: bench/ngo/triaxial_vci.py OUT [--spec SPEC] [--vci 0,0.25,0.5] [--stresses 10e3,30e3,60e3]
       [--seeds 3] [--variants A,B] [--mu-b 0.6,0.4] [--b-stresses 30e3] [--jobs 2]
       [--demcal build/demcal] [--set section.key=value ...] [--stress-set P:section.key=value ...] [--report-only]

Every run (skipped when its fabric.csv exists, so a killed study resumes) is
    demcal run SPEC --seed S --set triaxial.confining_pa=P --set fouling.vci=V
        [--set material.friction_deg=atan(mu) in degrees, variant B] --fabric 0.01 --no-plot
        --threads-per-run 1 --out OUT/<variant>/p<P>_vci<V>_seed<S>
VCI 0 is shared by both variants (variant B's friction at VCI 0 is the spec's). Runs go longest
first. Writes OUT/runs.csv (one row per run) and prints markdown tables: per variant, stress and VCI
the means with Student-t 95 % intervals over the seeds; the c.8 checks, each with what it compared.
Plots (OUT/plots.gp, redrawn by `gnuplot plots.gp` in OUT): per variant and stress, the mobilised
friction angle and the volumetric strain against axial strain at each VCI (Ngo's Figs. 6, 9, 10),
and a, a_n, a_t against axial strain at 30 kPa (Fig. 13), each the mean over the seeds.
"""
import argparse, csv, json, math, os, statistics, subprocess, sys, time
from concurrent.futures import ThreadPoolExecutor

here = os.path.dirname(os.path.abspath(__file__))
root = os.path.normpath(os.path.join(here, '..', '..'))
p = argparse.ArgumentParser()
p.add_argument('out')
p.add_argument('--spec', default=os.path.join(root, 'experiments', 'ngo', 'ballast_triaxial.toml'))
p.add_argument('--vci', default='0,0.25,0.5')
p.add_argument('--stresses', default='10e3,30e3,60e3')
p.add_argument('--seeds', type=int, default=3)
p.add_argument('--variants', default='A,B')
p.add_argument('--mu-b', default='0.6,0.4', help="variant B's ballast friction coefficient at each VCI after the first")
p.add_argument('--b-stresses', default=None, help='variant B only at these stresses (default: all of --stresses)')
p.add_argument('--jobs', type=int, default=2)
p.add_argument('--demcal', default=os.path.join(root, 'build', 'demcal'))
p.add_argument('--set', action='append', default=[])
p.add_argument('--stress-set', action='append', default=[], metavar='P:section.key=value',
               help='a --set for the runs at confining stress P only (e.g. 60e3:triaxial.compaction_friction_deg=15, '
                    'to bring that stress to another stress\'s e0)')
p.add_argument('--report-only', action='store_true', help='no runs: report on those already in OUT')
a = p.parse_args()

for x in a.stress_set:
    at, sep, kv = x.partition(':')
    try:
        float(at)
    except ValueError:
        sep = ''
    if not sep or '=' not in kv:
        sys.exit(f'--stress-set {x}: expected P:section.key=value')
vcis = a.vci.split(',')
stresses = a.stresses.split(',')
variants = a.variants.split(',')
b_stresses = a.b_stresses.split(',') if a.b_stresses else stresses
mu_b = [float(x) for x in a.mu_b.split(',')]
if 'B' in variants and len(mu_b) != len(vcis) - 1:
    sys.exit(f'--mu-b gives {len(mu_b)} coefficients; variant B needs one per VCI after {vcis[0]} ({len(vcis) - 1})')
seeds = list(range(1, a.seeds + 1))
if not os.path.isfile(a.demcal):
    sys.exit(f'{a.demcal}: no such binary (build first, or pass --demcal)')


def folder(variant, stress, vci, seed):
    # VCI 0 is one run for both variants: B's friction there is the spec's.
    if vci == vcis[0]:
        variant = 'A'
    return os.path.join(a.out, variant, f'p{stress}_vci{vci}_seed{seed}')


def b_friction_deg(vci):
    return math.degrees(math.atan(mu_b[vcis.index(vci) - 1]))


def cells(variant):
    return [(st, v) for st in (stresses if variant == 'A' else b_stresses) for v in vcis]


def command(variant, stress, vci, seed):
    cmd = [a.demcal, 'run', a.spec, '--seed', str(seed), '--set', f'triaxial.confining_pa={stress}',
           '--set', f'fouling.vci={vci}', '--fabric', '0.01', '--no-plot', '--threads-per-run', '1',
           '--out', folder(variant, stress, vci, seed)]
    if variant == 'B' and vci != vcis[0]:
        cmd += ['--set', f'material.friction_deg={b_friction_deg(vci):.4f}']
    for x in a.set:
        cmd += ['--set', x]
    for x in a.stress_set:
        at, _, kv = x.partition(':')
        if float(at) == float(stress):
            cmd += ['--set', kv]
    return cmd


jobs = []
for variant in variants:
    for st, v in cells(variant):
        for s in seeds:
            job = (variant if v != vcis[0] else 'A', st, v, s)
            if job not in jobs:
                jobs.append(job)
jobs.sort(key=lambda j: (j[3], -float(j[2]), float(j[1])))  # seed by seed (a partial study is whole seeds), the most fines first


def run(job):
    d = folder(*job)
    if os.path.exists(os.path.join(d, 'fabric.csv')):
        return
    cmd = command(*job)
    t = time.time()
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f'{" ".join(cmd)} failed ({r.returncode}):\n{r.stderr}')
    print(f'done: {job} in {time.time() - t:.0f} s', file=sys.stderr, flush=True)


if not a.report_only:
    with ThreadPoolExecutor(a.jobs) as pool:
        list(pool.map(run, jobs))


def read_csv(path):
    with open(path) as f:
        return [{k: float(x) for k, x in row.items()} for row in csv.DictReader(f)]


def at_strain(rows, e):
    return min(rows, key=lambda r: abs(r['axial_strain'] - e))


def dilation(curve):
    # The largest dilation rate -d(eps_v)/d(eps_a) (compression positive), over a 1 % strain window,
    # and its angle: sin psi = -(deps_v/deps_a) / (2 - deps_v/deps_a) (TARGETS.md c.2).
    best = 0.0
    j = 0
    for i in range(len(curve)):
        while curve[i]['axial_strain'] - curve[j]['axial_strain'] > 0.01:
            j += 1
        de = curve[i]['axial_strain'] - curve[j]['axial_strain']
        if de > 0.005:
            best = max(best, -(curve[i]['volumetric_strain'] - curve[j]['volumetric_strain']) / de)
    return best, math.degrees(math.asin(best / (2 + best)))


def stress_path_slope(curve):
    # Least-squares dq/dp' over the shearing: 3 for sigma3 held and p' = (sigma1 + 2 sigma3)/3.
    xs = [r['p_pa'] for r in curve]
    ys = [r['q_pa'] for r in curve]
    mx, my = statistics.mean(xs), statistics.mean(ys)
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sum((x - mx) ** 2 for x in xs)


def measures(job):
    d = folder(*job)
    with open(os.path.join(d, 'summary.json')) as f:
        summary = json.load(f)
    curve = read_csv(os.path.join(d, 'curve.csv'))
    fab = read_csv(os.path.join(d, 'fabric.csv'))
    rate, psi = dilation(curve)
    end = curve[-1]
    peak = {k: max(fab, key=lambda r: r[k]) for k in ('a', 'a_n', 'a_t', 'a_coarse', 'a_n_coarse')}
    m = {
        'variant': job[0], 'confining_pa': float(job[1]), 'vci': float(job[2]), 'seed': job[3],
        'e0': summary['e0'], 'fines': summary.get('fines') or 0, 'vci_achieved': summary.get('vci') or 0,
        'phi_peak_deg': max(r['phi_mob_deg'] for r in curve),
        'strain_at_phi_peak': max(curve, key=lambda r: r['phi_mob_deg'])['axial_strain'],
        'q_peak_kpa': summary['q_peak_pa'] / 1e3, 'max_dilation_rate': rate, 'dilation_angle_deg': psi,
        'eps_v_end': end['volumetric_strain'], 'p_end_kpa': end['p_pa'] / 1e3, 'q_end_kpa': end['q_pa'] / 1e3,
        'dq_dp': stress_path_slope(curve), 'inertial_number': summary['inertial_number'],
        'wall_seconds': summary['wall_seconds'], 'status': summary['status'], 'warnings': len(summary['warnings']),
    }
    for k in peak:
        m[f'peak_{k}'] = peak[k][k]
        m[f'strain_peak_{k}'] = peak[k]['axial_strain']
    for e in (0.02, 0.05, 0.08, 0.10, 0.20):
        r = at_strain(fab, e)
        tag = f'{round(e * 100)}'
        m[f'a_at_{tag}'] = r['a']
        m[f'tilt_deg_at_{tag}'] = r['major_tilt_deg']
        m[f'contacts_at_{tag}'] = r['contacts']
        m[f'max_fn_at_{tag}'] = r['max_fn_n']
        m[f'mean_fn_cc_at_{tag}'] = r['mean_fn_coarse_coarse_n']
        m[f'mean_fn_cf_at_{tag}'] = r['mean_fn_coarse_fine_n']
        m[f'rb_error_at_{tag}'] = r['q_over_p_fabric'] / r['q_over_p_walls'] - 1 if r['q_over_p_walls'] > 0.05 else float('nan')
    return m


done = [j for j in jobs if os.path.exists(os.path.join(folder(*j), 'fabric.csv'))]
rows = {j: measures(j) for j in done}
if not rows:
    sys.exit(f'{a.out}: no finished runs')
keys = list(next(iter(rows.values())).keys())
with open(os.path.join(a.out, 'runs.csv'), 'w', newline='') as f:
    w = csv.DictWriter(f, fieldnames=keys)
    w.writeheader()
    for j in done:
        w.writerow(rows[j])

T95 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306, 9: 2.262}


def values(variant, st, v, key):
    out = []
    for s in seeds:
        j = ('A' if v == vcis[0] else variant, st, v, s)
        if j in rows:
            out.append(rows[j][key])
    return out


def mean_ci(xs):
    xs = [x for x in xs if not math.isnan(x)]
    if not xs:
        return float('nan'), float('nan')
    if len(xs) < 2:
        return xs[0], float('nan')
    return statistics.mean(xs), T95.get(len(xs) - 1, 1.96) * statistics.stdev(xs) / math.sqrt(len(xs))


def fmt(xs, digits=3):
    m, h = mean_ci(xs)
    if math.isnan(h):
        return f'{m:.{digits}g} (n={len(xs)})'
    return f'{m:.{digits}g} +- {h:.2g}'


def paired_ratio(variant, st, v, key):
    out = []
    for s in seeds:
        j0, j = ('A', st, vcis[0], s), ('A' if v == vcis[0] else variant, st, v, s)
        if j0 in rows and j in rows:
            out.append(rows[j][key] / rows[j0][key])
    return out


print(f'spec {a.spec}; seeds {seeds}; {len(done)} of {len(jobs)} runs finished\n')
for variant in variants:
    label = 'A: ballast friction fixed' if variant == 'A' else 'B: ballast mu ' + ', '.join(
        f'{m} at VCI {v}' for m, v in zip(mu_b, vcis[1:]))
    print(f'### Variant {label}\n')
    print('| sigma3 kPa | VCI | fines | e0 | phi_peak deg | at eps_a | max dilation rate | psi deg | eps_v end | p\', q end kPa | dq/dp | peak a | peak a_n (at) | peak a_t (at) |')
    print('| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |')
    for st, v in cells(variant):
        g = lambda k: values(variant, st, v, k)
        if not g('e0'):
            continue
        print(f'| {float(st) / 1e3:g} | {v} | {statistics.mean(g("fines")):.0f} | {fmt(g("e0"))} | {fmt(g("phi_peak_deg"))} | '
              f'{fmt(g("strain_at_phi_peak"), 2)} | {fmt(g("max_dilation_rate"), 2)} | {fmt(g("dilation_angle_deg"))} | '
              f'{fmt(g("eps_v_end"), 2)} | {statistics.mean(g("p_end_kpa")):.1f}, {statistics.mean(g("q_end_kpa")):.1f} | '
              f'{statistics.mean(g("dq_dp")):.4f} | {fmt(g("peak_a"), 2)} | {fmt(g("peak_a_n"), 2)} ({fmt(g("strain_peak_a_n"), 2)}) | '
              f'{fmt(g("peak_a_t"), 2)} ({fmt(g("strain_peak_a_t"), 2)}) |')
    print()

    def mean_of(st, v, k):
        xs = values(variant, st, v, k)
        return statistics.mean(xs) if xs else float('nan')

    def strictly(xs, falling):
        return all((x > y) if falling else (x < y) for x, y in zip(xs, xs[1:]))

    vs = vcis
    sts = stresses if variant == 'A' else b_stresses
    print(f'c.8 checks, variant {variant} (means over seeds):')
    for st in sts:
        phis = [mean_of(st, v, 'phi_peak_deg') for v in vs]
        print(f'- sigma3 {float(st) / 1e3:g} kPa: phi_peak falls with VCI ({", ".join(f"{x:.2f}" for x in phis)}): '
              f'{strictly(phis, True)}')
    # The fines go into each seed's own skeleton (the same e0), so differences paired by seed
    # remove the packing's scatter between seeds.
    for st in sts:
        for key, label in (('phi_peak_deg', "phi_peak - fresh's (deg)"), ('max_dilation_rate', "max dilation rate - fresh's")):
            diffs = []
            for v in vs[1:]:
                d = [rows[('A' if v == vcis[0] else variant, st, v, s)][key] - rows[('A', st, vcis[0], s)][key] for s in seeds
                     if ('A', st, vcis[0], s) in rows and ('A' if v == vcis[0] else variant, st, v, s) in rows]
                diffs.append(f'VCI {v}: {fmt(d)} (' + ', '.join(f'{x:+.2f}' for x in d) + ')')
            print(f'- sigma3 {float(st) / 1e3:g} kPa, {label}, paired by seed: ' + '; '.join(diffs))
    if len(sts) >= 2:
        for v in vs[1:]:
            d = [rows[('A' if v == vcis[0] else variant, st, v, s)]['phi_peak_deg'] - rows[('A', st, vcis[0], s)]['phi_peak_deg']
                 for st in sts for s in seeds if ('A', st, vcis[0], s) in rows and ('A' if v == vcis[0] else variant, st, v, s) in rows]
            print(f'- phi_peak - fresh\'s at VCI {v}, paired by seed, pooled over every sigma3 ({len(d)} pairs): {fmt(d)} deg')
    for v in (vs if len(sts) >= 2 else []):  # the orderings over sigma3 need two stresses
        phis = [mean_of(st, v, 'phi_peak_deg') for st in sts]
        dil = [mean_of(st, v, 'max_dilation_rate') for st in sts]
        pts = [(mean_of(st, v, 'p_end_kpa'), mean_of(st, v, 'q_end_kpa')) for st in sts]
        line = f'- VCI {v}: phi_peak falls with sigma3 ({", ".join(f"{x:.2f}" for x in phis)}): {strictly(phis, True)}; '
        # Each seed's cloud is the same at every stress, so the fall is paired by seed.
        lo, hi = sts[0], sts[-1]
        keys = [(('A' if v == vcis[0] else variant), st, v) for st in (lo, hi)]
        fall = [rows[keys[0] + (s,)]['phi_peak_deg'] - rows[keys[1] + (s,)]['phi_peak_deg'] for s in seeds
                if keys[0] + (s,) in rows and keys[1] + (s,) in rows]
        line += f'phi_peak at {float(lo) / 1e3:g} kPa minus at {float(hi) / 1e3:g} kPa, paired by seed: {fmt(fall)} deg; '
        line += f'max dilation rate at the lowest stress > at the highest ({dil[0]:.3f} vs {dil[-1]:.3f}): {dil[0] > dil[-1]}'
        if len(pts) >= 3:
            xs, ys = [x for x, _ in pts], [y for _, y in pts]
            mx, my = statistics.mean(xs), statistics.mean(ys)
            sxy = sum((x - mx) * (y - my) for x, y in pts)
            r2 = sxy ** 2 / (sum((x - mx) ** 2 for x in xs) * sum((y - my) ** 2 for y in ys))
            line += f'; end states collinear in p\'-q, R^2 {r2:.4f} (> 0.95: {r2 > 0.95}), slope M {sxy / sum((x - mx) ** 2 for x in xs):.3f}'
        print(line)
    slopes = [r['dq_dp'] for r in rows.values() if r['variant'] == variant or r['vci'] == float(vcis[0])]
    print(f'- stress path dq/dp\' over all runs: {min(slopes):.4f} to {max(slopes):.4f} (3 exactly: '
          f'{all(abs(x - 3) < 0.03 for x in slopes)})')
    st30 = '30e3' if '30e3' in sts else sts[len(sts) // 2]
    print(f'- force network at sigma3 {float(st30) / 1e3:g} kPa and 10 % strain, over fresh, paired by seed:')
    for v in vs[1:]:
        print(f'    VCI {v}: contacts x {fmt(paired_ratio(variant, st30, v, "contacts_at_10"))}, largest f_n x '
              f'{fmt(paired_ratio(variant, st30, v, "max_fn_at_10"))}; mean f_n ballast-ballast '
              f'{fmt(values(variant, st30, v, "mean_fn_cc_at_10"))} N, ballast-fine {fmt(values(variant, st30, v, "mean_fn_cf_at_10"))} N')
    print(f'    VCI {vs[0]}: mean f_n ballast-ballast {fmt(values(variant, st30, vs[0], "mean_fn_cc_at_10"))} N')
    for k in ('a', 'a_coarse', 'a_n', 'a_t'):
        peaks = [mean_of(st30, v, f'peak_{k}') for v in vs]
        at = [mean_of(st30, v, f'strain_peak_{k}') for v in vs]
        print(f'- peak {k} at {float(st30) / 1e3:g} kPa: ' + ', '.join(f'{x:.3f} at {e:.2f}' for x, e in zip(peaks, at))
              + f'; falls with VCI: {strictly(peaks, True)}')
    for e in ('2', '5', '8', '10', '20'):
        print(f'- at {e} % strain, {float(st30) / 1e3:g} kPa: a ' + ', '.join(
            f'{mean_of(st30, v, "a_at_" + e):.3f}' for v in vs) + '; meridian tilt of the contact-force fit (deg) '
            + ', '.join(f'{mean_of(st30, v, "tilt_deg_at_" + e):.1f}' for v in vs)
            + '; (2/5)(a + a_n + 3/2 a_t) over q/p - 1: ' + ', '.join(f'{mean_of(st30, v, "rb_error_at_" + e):+.3f}' for v in vs))
    print()


def mean_series(variant, st, v, name, column):
    # The mean over the seeds, row by row (every run of a cell has the same strain grid).
    tables = [read_csv(os.path.join(folder(variant, st, v, s), name)) for s in seeds
              if ('A' if v == vcis[0] else variant, st, v, s) in rows]
    if not tables:
        return []
    n = min(len(t) for t in tables)
    return [(tables[0][k]['axial_strain'], statistics.mean(t[k][column] for t in tables)) for k in range(n)]


script = "set terminal svg size 640,420 font 'sans,11'\nset key top left\nset grid\n"
for variant in variants:
    for st in (stresses if variant == 'A' else b_stresses):
        for column, ylabel, tag in (('phi_mob_deg', 'mobilised friction angle (deg)', 'phi'),
                                    ('volumetric_strain', 'volumetric strain (%, compression +)', 'ev')):
            name = f'{tag}_{variant}_p{st}'
            lines = []
            for v in vcis:
                data = mean_series(variant, st, v, 'curve.csv', column)
                if not data:
                    continue
                scale = 100 if column == 'volumetric_strain' else 1
                with open(os.path.join(a.out, f'{name}_vci{v}.dat'), 'w') as f:
                    f.writelines(f'{100 * e:.5g} {scale * y:.6g}\n' for e, y in data)
                lines.append(f"'{name}_vci{v}.dat' using 1:2 with lines lw 2 title 'VCI {float(v) * 100:g} %'")
            if lines:
                script += (f"set output '{name}.svg'\nset xlabel 'axial strain (%)'\nset ylabel '{ylabel}'\n"
                           f"set title 'variant {variant}, sigma3 {float(st) / 1e3:g} kPa (mean of seeds)'\nplot " + ', '.join(lines) + '\n')
    st30 = '30e3' if '30e3' in (stresses if variant == 'A' else b_stresses) else None
    if st30:
        lines = []
        for v in vcis:
            series = {k: mean_series(variant, st30, v, 'fabric.csv', k) for k in ('a', 'a_n', 'a_t')}
            if not series['a']:
                continue
            with open(os.path.join(a.out, f'anisotropy_{variant}_vci{v}.dat'), 'w') as f:
                f.writelines(f"{100 * e:.5g} {x:.6g} {series['a_n'][k][1]:.6g} {series['a_t'][k][1]:.6g}\n"
                             for k, (e, x) in enumerate(series['a']))
            dash = {0: 1, 1: 2, 2: 3}.get(vcis.index(v), 1)
            lines += [f"'anisotropy_{variant}_vci{v}.dat' using 1:{c} with lines lw 2 dt {dash} lc {lc} title '{label}, VCI {float(v) * 100:g} %'"
                      for c, lc, label in ((2, 1, 'a'), (3, 2, 'a_n'), (4, 3, 'a_t'))]
        if lines:
            script += (f"set output 'anisotropy_{variant}.svg'\nset xlabel 'axial strain (%)'\nset ylabel 'anisotropy (TARGETS.md c.6)'\n"
                       f"set title 'variant {variant}, sigma3 30 kPa (mean of seeds)'\nset key top right font 'sans,9'\nplot " + ', \\\n  '.join(lines)
                       + "\nset key top left font 'sans,11'\n")
with open(os.path.join(a.out, 'plots.gp'), 'w') as f:
    f.write(script)
if subprocess.run(['gnuplot', 'plots.gp'], cwd=a.out).returncode != 0:
    print('gnuplot failed: the plot data and plots.gp are in', a.out, file=sys.stderr)
print(f'plots: {a.out}/*.svg (redraw: cd {a.out} && gnuplot plots.gp)\n')

inertial = [r['inertial_number'] for r in rows.values()]
print(f'inertial number over all runs: {min(inertial):.2e} to {max(inertial):.2e}; '
      f'warnings in {sum(1 for r in rows.values() if r["warnings"])} runs; status not ok in '
      f'{sum(1 for r in rows.values() if r["status"] != "ok")}; wall time {sum(r["wall_seconds"] for r in rows.values()) / 60:.0f} min in all')
