#!/usr/bin/python3
"""The direct shear box in demcal and in YADE (bench/yade/shear_box.py) on the same spec over
several seeds: means and 95 % Student-t intervals of e0, the sample's height, tau_peak, the
residual, phi_peak and the final vertical displacement, computed from both curves by the same code
here (peak: the largest row; residual: the mean of the rows in the last 20 % of the displacement).

Usage (from the repository root, after building):
  /usr/bin/python3 bench/yade/compare_shear_box.py [--spec experiments/ngo/fouling_shear_box.toml] [--seeds 5]
      [--jobs 2] [--demcal build/demcal] [--out bench/out/compare_shear_box] [--set section.key=value ...]
Both engines start from a cloud at sample.initial_solid_fraction 0.2 unless --set says otherwise
(YADE's makeCloud gives up at 0.3 in a box this flat).
"""
import argparse, concurrent.futures as cf, csv, json, math, os, subprocess, sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, 'bench'))
from student_t import interval  # noqa: E402

p = argparse.ArgumentParser()
p.add_argument('--spec', default=os.path.join(ROOT, 'experiments', 'ngo', 'fouling_shear_box.toml'))
p.add_argument('--seeds', type=int, default=5)
p.add_argument('--jobs', type=int, default=2)
p.add_argument('--demcal', default=os.path.join(ROOT, 'build', 'demcal'))
p.add_argument('--out', default=os.path.join(ROOT, 'bench', 'out', 'compare_shear_box'))
p.add_argument('--set', action='append', default=[])
a = p.parse_args()
sets = ['sample.initial_solid_fraction=0.2'] + a.set


def run(job):
    engine, seed = job
    out = os.path.join(a.out, f'{engine}_seed{seed}')
    if os.path.exists(os.path.join(out, 'shear_curve.csv')):
        return
    if engine == 'demcal':
        cmd = [a.demcal, 'shear-box', a.spec, '--seed', str(seed), '--no-plot', '--threads-per-run', '1', '--out', out]
        for s in sets:
            cmd += ['--set', s]
    else:
        cmd = ['yade', '-j1', '-n', '-x', os.path.join(ROOT, 'bench', 'yade', 'shear_box.py'), a.spec, str(seed), out] + sets
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f'{" ".join(cmd)} failed ({r.returncode}):\n{r.stdout}\n{r.stderr}')
    print(f'done: {engine} seed {seed}', file=sys.stderr)


def measures(folder):
    with open(os.path.join(folder, 'shear_curve.csv')) as f:
        rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(f)]
    with open(os.path.join(folder, 'summary.json')) as f:
        s = json.load(f)
    peak = max(rows, key=lambda r: r['shear_stress_pa'])
    last = rows[-1]['shear_displacement_m']
    tail = [r for r in rows if r['shear_displacement_m'] >= 0.8 * last]
    tau_res = sum(r['shear_stress_pa'] for r in tail) / len(tail)
    sig_res = sum(r['normal_stress_pa'] for r in tail) / len(tail)
    return {'e0': s['e0'], 'height_mm': 1e3 * s['height_m'], 'tau_peak_kpa': peak['shear_stress_pa'] / 1e3,
            'phi_peak_deg': math.degrees(math.atan(peak['shear_stress_pa'] / peak['normal_stress_pa'])),
            'tau_residual_kpa': tau_res / 1e3, 'phi_residual_deg': math.degrees(math.atan(tau_res / sig_res)),
            'final_dz_mm': 1e3 * rows[-1]['vertical_displacement_m'],
            'drive_over_shear': sum(r['drive_shear_stress_pa'] for r in rows[1:]) / sum(r['shear_stress_pa'] for r in rows[1:])}


os.makedirs(a.out, exist_ok=True)
jobs = [(e, s) for s in range(1, a.seeds + 1) for e in ('yade', 'demcal')]
with cf.ThreadPoolExecutor(a.jobs) as pool:
    list(pool.map(run, jobs))
table = {e: [measures(os.path.join(a.out, f'{e}_seed{s}')) for s in range(1, a.seeds + 1)] for e in ('demcal', 'yade')}
print(f'| quantity ({a.seeds} seeds, 95 % t intervals) | demcal | YADE |')
print('| --- | --- | --- |')
for q in table['demcal'][0]:
    cells = []
    for e in ('demcal', 'yade'):
        m, h = interval([row[q] for row in table[e]])
        cells.append(f'{m:.4g} +- {h:.2g}')
    print(f'| {q} | {cells[0]} | {cells[1]} |')
