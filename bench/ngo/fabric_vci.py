#!/usr/bin/env python3
"""Ngo et al.'s (seed 004) force-network and anisotropy checks (seeds/TARGETS.md c.8, checks 4
and 5) on fouled spheres: `demcal run --fabric` at each VCI and seed, then the orderings.

Usage: bench/ngo/fabric_vci.py OUT [--spec SPEC] [--vci 0,0.2,0.4] [--seeds 3] [--jobs 2]
       [--demcal build/demcal] [--set section.key=value ...]

Runs (skipped when OUT/vci<V>_seed<S>/fabric.csv exists):
    demcal run SPEC --seed S --set fouling.vci=V --fabric 0.01 --no-plot --out OUT/vci<V>_seed<S>
Prints, per VCI, the means over seeds (with every seed's value) of: contacts and the largest
normal force at 10 % axial strain, over fresh; the peak of a, a_n and a_t and the strains at which
they peak; and whether the orderings of c.8 hold in the means.
"""
import argparse, csv, os, statistics, subprocess, sys
from concurrent.futures import ThreadPoolExecutor

here = os.path.dirname(os.path.abspath(__file__))
root = os.path.normpath(os.path.join(here, '..', '..'))
p = argparse.ArgumentParser()
p.add_argument('out')
p.add_argument('--spec', default=os.path.join(root, 'experiments', 'jimenez', 'fouled_ballast.toml'))
p.add_argument('--vci', default='0,0.2,0.4')
p.add_argument('--seeds', type=int, default=3)
p.add_argument('--jobs', type=int, default=2)
p.add_argument('--demcal', default=os.path.join(root, 'build', 'demcal'))
p.add_argument('--set', action='append', default=[])
a = p.parse_args()
vcis = a.vci.split(',')
os.makedirs(a.out, exist_ok=True)

def folder(v, s):
    return os.path.join(a.out, f'vci{v}_seed{s}')

def run(job):
    v, s = job
    if os.path.exists(os.path.join(folder(v, s), 'fabric.csv')):
        return
    cmd = [a.demcal, 'run', a.spec, '--seed', str(s), '--set', f'fouling.vci={v}', '--fabric', '0.01', '--no-plot',
           '--threads-per-run', '1', '--out', folder(v, s)]
    for x in a.set:
        cmd += ['--set', x]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f'{" ".join(cmd)} failed ({r.returncode}):\n{r.stderr}')
    print(f'done: vci {v} seed {s}', file=sys.stderr)

with ThreadPoolExecutor(a.jobs) as pool:
    list(pool.map(run, [(v, s) for v in vcis for s in range(1, a.seeds + 1)]))

def table(v, s):
    with open(os.path.join(folder(v, s), 'fabric.csv')) as f:
        return [{k: float(x) for k, x in row.items()} for row in csv.DictReader(f)]

def at_strain(rows, e):
    return min(rows, key=lambda r: abs(r['axial_strain'] - e))

def peak(rows, key):
    best = max(rows, key=lambda r: r[key])
    return best[key], best['axial_strain']

def fmt(values):
    return f'{statistics.mean(values):.3f} (' + ', '.join(f'{x:.3f}' for x in values) + ')'

fresh = {s: at_strain(table(vcis[0], s), 0.10) for s in range(1, a.seeds + 1)}
means = {}
print(f'spec {a.spec}, seeds 1..{a.seeds}; at 10 % strain over VCI {vcis[0]}, seed by seed')
for v in vcis:
    rows = {s: table(v, s) for s in range(1, a.seeds + 1)}
    at10 = {s: at_strain(rows[s], 0.10) for s in rows}
    contacts = [at10[s]['contacts'] / fresh[s]['contacts'] for s in rows]
    max_force = [at10[s]['max_fn_n'] / fresh[s]['max_fn_n'] for s in rows]
    peaks = {k: [peak(rows[s], k) for s in rows] for k in ('a', 'a_n', 'a_t')}
    rb = [abs(at10[s]['q_over_p_fabric'] / at10[s]['q_over_p_walls'] - 1) for s in rows]
    means[v] = (statistics.mean(contacts), statistics.mean(max_force), statistics.mean(x for x, _ in peaks['a']))
    print(f'VCI {v}: contacts x {fmt(contacts)}, largest f_n x {fmt(max_force)}, '
          f'|RB q/p - q/p| at 10 %: {fmt(rb)}')
    for k in ('a', 'a_n', 'a_t'):
        print(f'    peak {k}: {fmt([x for x, _ in peaks[k]])} at strain {fmt([e for _, e in peaks[k]])}')
    print(f'    mechanical coordination at 10 %: {fmt([at10[s]["mechanical_coordination"] for s in rows])}; '
          f'coarse-coarse contacts x {fmt([at10[s]["contacts_coarse_coarse"] / fresh[s]["contacts"] for s in rows])}')
order = [means[v] for v in vcis]
print('c.8 check 4, contacts rise with VCI:', all(x[0] < y[0] for x, y in zip(order, order[1:])))
print('c.8 check 4, largest force falls with VCI:', all(x[1] > y[1] for x, y in zip(order, order[1:])))
print('c.8 check 5, peak a falls with VCI:', all(x[2] > y[2] for x, y in zip(order, order[1:])))
