#!/usr/bin/python3
"""The Karlsruhe fine-sand gate: calibrate on at most 6 of the 25 drained triaxial tests, each at its
own void ratio, and predict the other 19 at their own void ratio and confining stress.

The tests of ../shared/reference/lab_karlsruhe/ are read from the shared folder, never copied. Every
target carries its measured e0 (`--target FILE@P@e0=E`), so each test's runs are compacted to its own
state (the compaction friction that reaches it is found before any run).

1. `demcal calibrate --method bayes` of the parameters on the calibration tests (default TMD1, 5, 8,
   13, 16, 25: every density, 50 to 400 kPa).
2. `demcal predict` of the other tests from the posterior, each at its own e0.
3. The gate, on the predicted tests: q_peak of the band's median within 10 % of the lab's (at least
   15 of 19), end eps_v within 1.5 % strain (at least 15 of 19, and the right sign on every loose
   test), the 90 % band holding at least 70 % of the q points and of the eps_v points (pooled), and
   the E50 stress exponent (log E50 on log sigma3 with one intercept per density series) within
   0.15 of the sand's.

Usage (from the repository root, after building):
  /usr/bin/python3 bench/karlsruhe/gate.py [--out bench/out/karlsruhe_gate] [--calibrate TMD1,TMD5,...]
      [--spec experiments/karlsruhe/fine_sand_hertz.toml] [--param NAME:LO:HI[:log] ...] [--runs 8]
      [--set section.key=value ...] [--emulate-conditions] [--calibrate-arg=ARG ...] [--demcal build/demcal]
(--emulate-conditions: one calibration over the tests' conditions, each DEM run one test;
--calibrate-arg passes an option to `demcal calibrate`, e.g. --calibrate-arg=--rounds=6.)
Writes OUT/gate.md (the table and the gate) and OUT/gate.json; a rerun reuses the stored runs.
"""
import argparse, csv, json, math, os, sqlite3, sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from predict import run  # noqa: E402  (a command with its log, timed; exits on failure)


def e50(eps, q):
    """Secant modulus at half the peak, by linear interpolation (as bench/yade/compare.py)."""
    k = int(np.argmax(q))
    half = q[k] / 2
    j = next(i for i in range(1, k + 1) if q[i] >= half)
    t = (half - q[j - 1]) / (q[j] - q[j - 1]) if q[j] > q[j - 1] else 1.0
    return half / (eps[j - 1] + t * (eps[j] - eps[j - 1]))


def stress_exponent(rows):
    """n in log E50 = a_series + n log sigma3, by least squares with one intercept per series."""
    series = sorted({r['series'] for r in rows})
    a = np.zeros((len(rows), len(series) + 1))
    y = np.zeros(len(rows))
    for i, r in enumerate(rows):
        a[i, series.index(r['series'])] = 1
        a[i, -1] = math.log(r['sigma3'])
        y[i] = math.log(r['e50'])
    return float(np.linalg.lstsq(a, y, rcond=None)[0][-1])


def emulated_section(pred_dir, held, lab_dir, gate):
    """The same held-out tests read from the calibration's emulators (emulated.csv of `demcal predict`,
    written when the calibration ran over conditions): the emulators' median q_peak and end eps_v
    against the lab's, whether the lab's summary lies inside the emulators' 90 % interval, and how
    many of the DEM runs at posterior draws do (the check on the emulators)."""
    path = os.path.join(pred_dir, 'emulated.csv')
    if not os.path.exists(path):
        return []
    with open(path) as f:
        em = list(csv.DictReader(f))
    md = ['## The emulators on the held-out tests', '',
          'The calibration\'s emulators read at each held-out test\'s sigma3 and e0 (no DEM run enters them); the DEM '
          'runs above are their check.', '',
          '| test | q_peak lab (kPa) | emulated (kPa) [90 %] | error | end eps_v lab (%) | emulated (%) [90 %] | '
          'DEM runs inside the q_peak, E50, eps_v intervals |', '|---' * 7 + '|']
    q_ok = ev_ok = inside = total = dem_in = dem_n = 0
    lab_e50, model_e50 = [], []
    for t in held:
        p, sigma3 = os.path.join(lab_dir, t['file']), float(t['confining_pa'])
        rs = {r['summary']: r for r in em if r['target'] == p and float(r['confining_pa']) == sigma3}
        q, e, ev = rs['log_q_peak'], rs['log_E50'], rs['ev_end']
        qv = {k: math.exp(float(q[k])) / 1e3 for k in ('lab', 'q05', 'q50', 'q95')}
        evv = {k: 100 * float(ev[k]) for k in ('lab', 'q05', 'q50', 'q95')}
        err = qv['q50'] / qv['lab'] - 1
        q_ok += abs(err) <= 0.10
        ev_ok += abs(evv['q50'] - evv['lab']) <= 1.5
        for r in (q, e, ev):
            inside += r['lab_inside'] == '1'
            total += 1
            dem_in += int(r['dem_inside'])
            dem_n += int(r['dem_runs'])
        series = t['file'].split('/')[0]
        lab_e50.append({'series': series, 'sigma3': sigma3, 'e50': math.exp(float(e['lab']))})
        model_e50.append({'series': series, 'sigma3': sigma3, 'e50': math.exp(float(e['q50']))})
        md.append(f"| {t['test']} | {qv['lab']:.1f} | {qv['q50']:.1f} [{qv['q05']:.1f}, {qv['q95']:.1f}] | {100 * err:+.0f} % | "
                  f"{evv['lab']:+.2f} | {evv['q50']:+.2f} [{evv['q05']:+.2f}, {evv['q95']:+.2f}] | "
                  f"{q['dem_inside']}, {e['dem_inside']}, {ev['dem_inside']} of {q['dem_runs']} |")
    n_lab, n_model = stress_exponent(lab_e50), stress_exponent(model_e50)
    gate['emulated'] = {'q_peak_within_10pct': [q_ok, len(held)], 'ev_end_within_1.5pct': [ev_ok, len(held)],
                        'lab_inside_90': [inside, total], 'dem_checks_inside_90': [dem_in, dem_n],
                        'e50_exponent_lab': n_lab, 'e50_exponent_model': n_model}
    md += ['', f'- emulated q_peak within 10 %: {q_ok} of {len(held)}; end eps_v within 1.5 % strain: {ev_ok} of {len(held)}',
           f'- the lab\'s summary inside the emulators\' 90 % interval: {inside} of {total}; DEM check runs inside: '
           f'{dem_in} of {dem_n} ({100 * dem_in / max(dem_n, 1):.0f} %)',
           f'- E50 stress exponent of the emulated medians: {n_model:.2f} (the summaries of the sand: {n_lab:.2f})', '']
    return md


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--out', default=os.path.join(ROOT, 'bench', 'out', 'karlsruhe_gate'))
    ap.add_argument('--lab', default=os.path.join(ROOT, '..', 'shared', 'reference', 'lab_karlsruhe'))
    ap.add_argument('--spec', default=os.path.join(ROOT, 'experiments', 'karlsruhe', 'fine_sand_hertz.toml'))
    ap.add_argument('--calibrate', default='TMD1,TMD5,TMD8,TMD13,TMD16,TMD25', help='the calibration tests (at most 6)')
    ap.add_argument('--param', action='append', default=None,
                    help='calibrated parameter NAME:LO:HI[:log] (repeatable; default friction [15, 40], rolling limit '
                         '[0.02, 0.6], E [1e9, 2e10] log)')
    ap.add_argument('--runs', type=int, default=8, help='predictive runs per held-out test')
    ap.add_argument('--set', action='append', default=[], help='spec override for every run, section.key=value')
    ap.add_argument('--emulate-conditions', action='store_true',
                    help="the emulators take each test's sigma3 and e0 as inputs; each DEM run simulates one test")
    ap.add_argument('--calibrate-arg', action='append', default=[], help='an option for demcal calibrate (repeatable)')
    ap.add_argument('--demcal', default=os.path.join(ROOT, 'build', 'demcal'))
    a = ap.parse_args()
    params = a.param or ['material.friction_deg:15:40', 'material.rolling_friction:0.02:0.6',
                         'material.young_pa:1e9:2e10:log']
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.lab, 'tests.csv')) as f:
        tests = list(csv.DictReader(f))
    chosen = a.calibrate.split(',')
    if len(chosen) > 6 or any(c not in {t['test'] for t in tests} for c in chosen):
        sys.exit(f'--calibrate {a.calibrate}: at most 6 test ids of {a.lab}/tests.csv')
    target = lambda t: f"{os.path.join(a.lab, t['file'])}@{float(t['confining_pa']):g}@e0={t['e0']}"
    sets = sum((['--set', s] for s in a.set), [])
    db = os.path.join(a.out, 'demcal.sqlite')

    cal_dir = os.path.join(a.out, 'calibration')
    cmd = [a.demcal, 'calibrate', a.spec, '--method', 'bayes', '--db', db, '--out', cal_dir] + sets + a.calibrate_arg
    if a.emulate_conditions:
        cmd.append('--emulate-conditions')
    for p in params:
        cmd += ['--param', p]
    for t in tests:
        if t['test'] in chosen:
            cmd += ['--target', target(t)]
    cal_s = run(cmd, os.path.join(a.out, 'calibration.log'))

    held = [t for t in tests if t['test'] not in chosen]
    pred_dir = os.path.join(a.out, 'prediction')
    cmd = [a.demcal, 'predict', a.spec, '--posterior', cal_dir, '--runs', str(a.runs), '--db', db, '--out', pred_dir] + sets
    for t in held:
        cmd += ['--target', target(t)]
    pred_s = run(cmd, os.path.join(a.out, 'prediction.log'))

    with open(os.path.join(pred_dir, 'predictive.csv')) as f:
        band = list(csv.DictReader(f))
    with open(os.path.join(cal_dir, 'report.md')) as f:
        cal_report = f.read()
    rows, lab_e50, model_e50 = [], [], []
    inside_q = inside_ev = points_q = points_ev = 0
    for t in held:
        path, sigma3 = os.path.join(a.lab, t['file']), float(t['confining_pa'])
        rs = [r for r in band if r['target'] == path and float(r['confining_pa']) == sigma3]
        eps = np.array([float(r['axial_strain']) for r in rs])
        col = lambda k: np.array([float(r[k]) for r in rs])
        q_lab, q50, q05, q95 = col('q_lab_pa'), col('q50_pa'), col('q05_pa'), col('q95_pa')
        ev_lab, ev50, ev05, ev95 = col('ev_lab'), col('ev50'), col('ev05'), col('ev95')
        inside_q += int(np.sum((q_lab >= q05) & (q_lab <= q95)))
        inside_ev += int(np.sum((ev_lab >= ev05) & (ev_lab <= ev95)))
        points_q += len(rs)
        points_ev += len(rs)
        series = t['file'].split('/')[0]
        lab_e50.append({'series': series, 'sigma3': sigma3, 'e50': e50(eps, q_lab)})
        model_e50.append({'series': series, 'sigma3': sigma3, 'e50': e50(eps, q50)})
        rows.append({'test': t['test'], 'series': series, 'sigma3_kpa': sigma3 / 1e3, 'e0': float(t['e0']),
                     'q_peak_lab_kpa': float(q_lab.max()) / 1e3, 'q_peak_model_kpa': float(q50.max()) / 1e3,
                     'q_peak_error': float(q50.max() / q_lab.max() - 1), 'ev_end_lab': float(ev_lab[-1]),
                     'ev_end_model': float(ev50[-1]),
                     'q_inside': float(np.mean((q_lab >= q05) & (q_lab <= q95))),
                     'ev_inside': float(np.mean((ev_lab >= ev05) & (ev_lab <= ev95)))})
    q_ok = int(sum(abs(r['q_peak_error']) <= 0.10 for r in rows))
    ev_ok = int(sum(abs(r['ev_end_model'] - r['ev_end_lab']) <= 0.015 for r in rows))
    loose = [r for r in rows if r['series'].startswith('loose')]
    loose_sign = int(sum((r['ev_end_model'] > 0) == (r['ev_end_lab'] > 0) for r in loose))
    n_lab, n_model = stress_exponent(lab_e50), stress_exponent(model_e50)
    gate = {
        'q_peak_within_10pct': [q_ok, len(rows)], 'ev_end_within_1.5pct': [ev_ok, len(rows)],
        'loose_ev_sign_right': [loose_sign, len(loose)], 'band_q_points': inside_q / points_q,
        'band_ev_points': inside_ev / points_ev, 'e50_exponent_lab': n_lab, 'e50_exponent_model': n_model,
        'model_error_in_calibration': 'model error' in cal_report.lower(),
        'band_q_points_n': points_q, 'band_ev_points_n': points_ev,
        'calibration_seconds': cal_s, 'prediction_seconds': pred_s,
    }
    # The cost, from this gate's own outputs and the database (a rerun reuses every stored run, so
    # its own wall time says nothing; the database may hold other gates' runs when it was copied to
    # reuse their compressions).
    with open(os.path.join(cal_dir, 'posterior.json')) as f:
        post = json.load(f)
    with open(os.path.join(pred_dir, 'prediction.json')) as f:
        pred = json.load(f)
    design_sims = post['simulations']
    predictive_sims = sum(b['runs'] for b in post['predictive'])
    with open(os.path.join(cal_dir, 'design.csv')) as f:
        design_keys = {k for r in csv.DictReader(f) for k in r['run_keys'].split()}
    with sqlite3.connect(db) as con:
        design_s = sum(con.execute('SELECT wall_seconds FROM runs WHERE run_key = ?', (k,)).fetchone()[0] or 0
                       for k in design_keys)
        compressions = con.execute("SELECT SUM(simulated) FROM evaluations WHERE stage = 'density'").fetchone()[0] or 0
    runs = design_sims + predictive_sims + pred['simulations']
    gate['design_simulations'], gate['design_run_seconds_summed'] = design_sims, design_s
    gate['predictive_simulations'], gate['prediction_simulations'] = predictive_sims, pred['simulations']
    gate['dem_runs'], gate['compressions'] = runs, compressions
    passed = (q_ok >= 15 and ev_ok >= 15 and loose_sign == len(loose) and gate['band_q_points'] >= 0.7 and
              gate['band_ev_points'] >= 0.7 and abs(n_lab - n_model) <= 0.15)
    gate['passed'] = passed

    md = ['# Karlsruhe fine sand: calibrate on 6 tests, predict 19 at their own state', '',
          f'Spec `{os.path.relpath(a.spec, ROOT)}` {" ".join(a.set)}; parameters {", ".join(params)}; '
          f'{"emulators over sigma3 and e0 as well as the parameters; " if a.emulate_conditions else ""}'
          f'{" ".join(a.calibrate_arg) + "; " if a.calibrate_arg else ""}calibration tests '
          f'{", ".join(chosen)}. Cost: {runs} DEM runs ({design_sims} for the calibration\'s design, their one-core wall times '
          f'summing to {design_s / 60:.0f} min; {predictive_sims} for its predictive bands; {pred["simulations"]} for the '
          f'prediction) and {compressions} isotropic compressions in the database to find the tests\' states; '
          f'this call took {(cal_s + pred_s) / 60:.1f} min (stored runs are reused).', '',
          '| test | series | sigma3 (kPa) | e0 | q_peak lab (kPa) | q_peak model (kPa) | error | end eps_v lab (%) | '
          'end eps_v model (%) | q points in band | eps_v points in band |', '|---' * 11 + '|']
    for r in rows:
        md.append(f"| {r['test']} | {r['series']} | {r['sigma3_kpa']:g} | {r['e0']:.3f} | {r['q_peak_lab_kpa']:.1f} | "
                  f"{r['q_peak_model_kpa']:.1f} | {100 * r['q_peak_error']:+.0f} % | {100 * r['ev_end_lab']:+.2f} | "
                  f"{100 * r['ev_end_model']:+.2f} | {100 * r['q_inside']:.0f} % | {100 * r['ev_inside']:.0f} % |")
    md += ['', f'- q_peak within 10 %: {q_ok} of {len(rows)} (gate: 15)',
           f'- end eps_v within 1.5 % strain: {ev_ok} of {len(rows)} (gate: 15); right sign on {loose_sign} of '
           f'{len(loose)} loose tests (gate: all)',
           f"- 90 % band: {100 * gate['band_q_points']:.0f} % of the q points, {100 * gate['band_ev_points']:.0f} % of the "
           f'eps_v points (gate: 70 % each)',
           f'- E50 stress exponent: model {n_model:.2f}, sand {n_lab:.2f} (gate: within 0.15)',
           f"- the calibration's report says model error: {gate['model_error_in_calibration']}",
           f"- gate {'passed' if passed else 'not passed'}", '']
    md += emulated_section(pred_dir, held, a.lab, gate)
    with open(os.path.join(a.out, 'gate.md'), 'w') as f:
        f.write('\n'.join(md))
    with open(os.path.join(a.out, 'gate.json'), 'w') as f:
        json.dump({'gate': gate, 'tests': rows}, f, indent=2)
    print('\n'.join(md))


if __name__ == '__main__':
    main()
