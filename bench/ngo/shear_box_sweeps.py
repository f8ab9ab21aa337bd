#!/usr/bin/env python3
"""Ngo et al.'s (seed 004) calibration of the fouling material in the direct shear box
(seeds/TARGETS.md c.3): a friction sweep at 25 kPa (mu 0.15 to 0.5) and a stiffness sweep at 40 kPa
(mu = 0.25), replicated over seeds, with the soft check of c.8: tau_peak(40) / tau_peak(25) at
mu = 0.25 about 1.6 +- 0.2, and a contractive response.

Usage: bench/ngo/shear_box_sweeps.py OUT [--spec SPEC] [--seeds 3] [--jobs 2] [--demcal build/demcal]
       [--mu 0.15,0.25,0.35,0.5] [--young 10e6,20e6,40e6,80e6] [--compaction-mu MU] [--set section.key=value ...]

Every run is `demcal shear-box SPEC --seed S --set ... --db OUT/runs.sqlite --no-plot --out OUT/<name>`
(stored: a rerun simulates only what is missing). Writes OUT/sweeps.csv (one row per run) and prints a
markdown table of means with Student-t 95 % intervals over the seeds.
"""
import argparse, csv, json, math, os, statistics, subprocess, sys
from concurrent.futures import ThreadPoolExecutor

here = os.path.dirname(os.path.abspath(__file__))
root = os.path.normpath(os.path.join(here, '..', '..'))
p = argparse.ArgumentParser()
p.add_argument('out')
p.add_argument('--spec', default=os.path.join(root, 'experiments', 'ngo', 'fouling_shear_box.toml'))
p.add_argument('--seeds', type=int, default=3)
p.add_argument('--jobs', type=int, default=2)
p.add_argument('--demcal', default=os.path.join(root, 'build', 'demcal'))
p.add_argument('--mu', default='0.15,0.25,0.35,0.5')
p.add_argument('--young', default='10e6,20e6,40e6,80e6')
p.add_argument('--compaction-mu', type=float, default=None,
               help='compact every sample at this friction coefficient (default: at the shearing one, as the spec does)')
p.add_argument('--set', action='append', default=[])
a = p.parse_args()
os.makedirs(a.out, exist_ok=True)
db = os.path.join(a.out, 'runs.sqlite')

sys.path.insert(0, os.path.join(root, 'bench'))
from student_t import interval  # noqa: E402

def deg(mu):
    return math.degrees(math.atan(float(mu)))

points = []  # (sweep, label, normal stress, mu, E)
for mu in a.mu.split(','):
    points.append(('friction', f'mu{mu}', 25e3, float(mu), None))
for e in a.young.split(','):
    points.append(('stiffness', f'E{e}', 40e3, 0.25, float(e)))
if not any(s == 'friction' and abs(m - 0.25) < 1e-12 for s, _, _, m, _ in points):
    points.append(('friction', 'mu0.25', 25e3, 0.25, None))

def run(job):
    (sweep, label, sigma, mu, e), seed = job
    out = os.path.join(a.out, f'{sweep}_{label}_seed{seed}')
    cmd = [a.demcal, 'shear-box', a.spec, '--seed', str(seed), '--no-plot', '--threads-per-run', '1', '--db', db, '--out', out,
           '--set', f'shear_box.normal_stress_pa={sigma}', '--set', f'material.friction_deg={deg(mu):.6f}',
           '--set', f'triaxial.compaction_friction_deg={deg(mu if a.compaction_mu is None else a.compaction_mu):.6f}']
    if e is not None:
        cmd += ['--set', f'material.young_pa={e}']
    for x in a.set:
        cmd += ['--set', x]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f'{" ".join(cmd)} failed ({r.returncode}):\n{r.stderr}')
    with open(os.path.join(out, 'summary.json')) as f:
        s = json.load(f)
    print(f'done: {sweep} {label} seed {seed}', file=sys.stderr)
    return dict(sweep=sweep, label=label, normal_stress_pa=sigma, mu=mu, young_pa=e if e else '', seed=seed,
                **{k: s[k] for k in ('e0', 'height_m', 'tau_peak_pa', 'shear_strain_at_peak', 'phi_peak_deg', 'tau_residual_pa',
                                     'phi_residual_deg', 'max_dilation_m', 'final_vertical_displacement_m', 'dilation_angle_deg',
                                     'wall_seconds')})

jobs = [(pt, s) for pt in points for s in range(1, a.seeds + 1)]
with ThreadPoolExecutor(a.jobs) as pool:
    rows = list(pool.map(run, jobs))
with open(os.path.join(a.out, 'sweeps.csv'), 'w', newline='') as f:
    w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
    w.writeheader()
    w.writerows(rows)

def fmt(values, scale=1.0, digits=3):
    m, h = interval([v * scale for v in values])
    return f'{m:.{digits}g} +- {h:.2g}'

print('| sweep | point | sigma_n kPa | mu | E MPa | e0 | tau_peak kPa | phi_peak deg | tau_res kPa | strain at peak | final dz mm | dilation angle deg |')
print('| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |')
for sweep, label, sigma, mu, e in points:
    rs = [r for r in rows if r['sweep'] == sweep and r['label'] == label]
    col = lambda k: [r[k] for r in rs]
    print(f'| {sweep} | {label} | {sigma / 1e3:g} | {mu:g} | {(e or 20e6) / 1e6:g} | {fmt(col("e0"))} | {fmt(col("tau_peak_pa"), 1e-3)} | '
          f'{fmt(col("phi_peak_deg"))} | {fmt(col("tau_residual_pa"), 1e-3)} | {fmt(col("shear_strain_at_peak"))} | '
          f'{fmt(col("final_vertical_displacement_m"), 1e3)} | {fmt(col("dilation_angle_deg"))} |')

# c.8's soft check: tau_peak(40) / tau_peak(25) at mu = 0.25, paired by seed (same seed, same packing recipe).
base = {r['seed']: r['tau_peak_pa'] for r in rows if r['sweep'] == 'friction' and abs(r['mu'] - 0.25) < 1e-12}
spec_e = [r for r in rows if r['sweep'] == 'stiffness']
for label in sorted({r['label'] for r in spec_e}):
    ratios = [r['tau_peak_pa'] / base[r['seed']] for r in spec_e if r['label'] == label and r['seed'] in base]
    if ratios:
        m, h = interval(ratios)
        print(f'tau_peak(40 kPa, {label}) / tau_peak(25 kPa, mu 0.25): {m:.3f} +- {h:.2g} (seeds {len(ratios)}; Ngo about 1.6 +- 0.2)')
