#!/usr/bin/python3
"""Calibrate on one density series of the Karlsruhe fine sand, predict the others from their
relative density alone (the prediction gate).

The 25 drained triaxial tests of ../shared/reference/lab_karlsruhe/ (five densities x sigma3 = 50
to 400 kPa) are read from the shared folder, never copied. Spheres cannot reach the sand's void
ratios (e_min/e_max of the packing differ from the sand's 0.677/1.054), so density is carried by
the relative density ID0 = (e_max - e)/(e_max - e_min): the sand's, from tests.csv, becomes the
packing's own through the compaction friction (`triaxial.relative_density`, resolved as
`demcal calibrate-density` resolves it).

1. `demcal calibrate --method bayes` of friction, E and the rolling limit of
   experiments/karlsruhe/fine_sand.toml on the calibration series at three stresses (default
   dense_ID0.8 at 50, 200, 400 kPa), at the series' mean ID0.
2. `demcal predict` of every other test, one call per test at its own measured ID0: the held-out
   stresses of the calibration series, and every stress of the prediction series.
3. A table: per test, the 90 % predictive band's coverage of the measured q and eps_v points,
   and the lab's peak friction angle against the band's median.

Usage (from the repository root, after building):
  /usr/bin/python3 bench/karlsruhe/predict.py [--out bench/out/karlsruhe] [--calibrate dense_ID0.8]
      [--stresses 50,200,400] [--predict medium_ID0.5,loose_ID0.2] [--runs 10] [--demcal build/demcal]
      [--param NAME:LO:HI[:log] ...] [--set section.key=value ...]
"""
import argparse, csv, json, math, os, subprocess, sys, time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SPEC = os.path.join(ROOT, 'experiments', 'karlsruhe', 'fine_sand.toml')


def run(cmd, log):
    print('$ ' + ' '.join(cmd), flush=True)
    t0 = time.time()
    with open(log, 'w') as f:
        r = subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT)
    if r.returncode != 0:
        sys.exit(f'failed ({r.returncode}), see {log}:\n' + open(log).read()[-2000:])
    return time.time() - t0


def peak_phi(q, sigma3):
    return math.degrees(math.asin(q / (q + 2 * sigma3)))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--out', default=os.path.join(ROOT, 'bench', 'out', 'karlsruhe'))
    ap.add_argument('--lab', default=os.path.join(ROOT, '..', 'shared', 'reference', 'lab_karlsruhe'))
    ap.add_argument('--calibrate', default='dense_ID0.8', help='the calibration series (a folder of the lab data)')
    ap.add_argument('--stresses', default='50,200,400', help='its confining stresses used for calibration, kPa')
    ap.add_argument('--predict', default='medium_ID0.5,loose_ID0.2', help='series predicted at every stress')
    ap.add_argument('--runs', type=int, default=10, help='predictive runs per test')
    ap.add_argument('--initial-runs', type=int, default=40)
    ap.add_argument('--rounds', type=int, default=4)
    ap.add_argument('--param', action='append', default=None,
                    help='calibrated parameter NAME:LO:HI[:log] (repeatable; default friction [10, 60], E [5e7, 5e9] log, '
                         'rolling limit [0, 1])')
    ap.add_argument('--set', action='append', default=[], help='spec override for every run, section.key=value')
    ap.add_argument('--demcal', default=os.path.join(ROOT, 'build', 'demcal'))
    a = ap.parse_args()
    lab = os.path.normpath(a.lab)
    os.makedirs(a.out, exist_ok=True)
    db = os.path.join(a.out, 'demcal.sqlite')
    tests = list(csv.DictReader(open(os.path.join(lab, 'tests.csv'))))
    series = lambda t: t['file'].split('/')[0]
    kpa = lambda t: round(float(t['confining_pa']) / 1e3)
    cal_stresses = [int(s) for s in a.stresses.split(',')]
    cal = [t for t in tests if series(t) == a.calibrate and kpa(t) in cal_stresses]
    if len(cal) != len(cal_stresses):
        sys.exit(f'{a.calibrate}: expected tests at {a.stresses} kPa in {lab}/tests.csv')
    dr_cal = sum(float(t['ID0']) for t in cal) / len(cal)
    target = lambda t: f"{os.path.join(lab, t['file'])}@{float(t['confining_pa']):g}"

    params = a.param or ['material.friction_deg:10:60', 'material.young_pa:5e7:5e9:log', 'material.rolling_friction:0:1']
    sets = [x for s in a.set for x in ('--set', s)]
    cal_dir = os.path.join(a.out, 'calibration_' + a.calibrate)
    cmd = [a.demcal, 'calibrate', SPEC, '--method', 'bayes', *[x for p in params for x in ('--param', p)], *sets,
           *[x for t in cal for x in ('--target', target(t))],
           '--set', f'triaxial.relative_density={dr_cal:.4g}', '--initial-runs', str(a.initial_runs), '--rounds', str(a.rounds),
           '--db', db, '--out', cal_dir]
    wall = run(cmd, os.path.join(a.out, 'calibration.log'))
    post = json.load(open(os.path.join(cal_dir, 'posterior.json')))
    print(f"\ncalibration on {a.calibrate} at {a.stresses} kPa (ID0 {dr_cal:.3g}): {post['dem_runs']} DEM runs "
          f"({post['simulations']} simulations), {wall:.0f} s; stop: {post['stop']}")
    for k, v in post['parameters'].items():
        print(f"  {k}: median {v['q50']:.4g}, 90 % [{v['q05']:.4g}, {v['q95']:.4g}], R-hat {v['rhat']:.3f}, {v['identification']}")
    mc = post['model_check']
    print(f"  model check: p = {mc['p_value']:.3g} (model error: {mc['model_error']})")

    predicted = [t for t in tests if series(t) == a.calibrate and t not in cal]
    for s in a.predict.split(','):
        predicted += [t for t in tests if series(t) == s]
    rows = []
    os.makedirs(os.path.join(a.out, 'predict'), exist_ok=True)
    for t in cal + predicted:
        out = os.path.join(a.out, 'predict', t['test'])
        cmd = [a.demcal, 'predict', SPEC, '--posterior', cal_dir, '--target', target(t), '--runs', str(a.runs), *sets,
               '--set', f"triaxial.relative_density={float(t['ID0']):.4g}", '--db', db, '--out', out]
        wall = run(cmd, out + '.log')
        p = json.load(open(os.path.join(out, 'prediction.json')))
        band = list(csv.DictReader(open(os.path.join(out, 'predictive.csv'))))
        sigma3 = float(t['confining_pa'])
        q50_peak = max(float(r['q50_pa']) for r in band)
        q05_peak, q95_peak = max(float(r['q05_pa']) for r in band), max(float(r['q95_pa']) for r in band)
        tg = p['targets'][0]
        rows.append((t, t in cal, p['density']['compaction_friction_deg'], tg['q_coverage_90'], tg['ev_coverage_90'],
                     float(t['phi_peak_deg']), peak_phi(q50_peak, sigma3), peak_phi(q05_peak, sigma3), peak_phi(q95_peak, sigma3),
                     float(t['volumetric_strain_end']), float(band[-1]['ev50']), wall))
    print('\n| test | series | sigma3 (kPa) | ID0 | role | phi_c (deg) | q points in 90 % band | eps_v points in band '
          '| lab phi_peak (deg) | predicted phi_peak, median [5, 95 %] | lab eps_v end | predicted eps_v end (median) |')
    print('|---|---|---|---|---|---|---|---|---|---|---|---|')
    for t, is_cal, phi_c, qc, evc, phi_lab, phi50, phi05, phi95, ev_lab, ev50, wall in rows:
        role = 'calibrated' if is_cal else ('held-out stress' if series(t) == a.calibrate else 'predicted')
        print(f"| {t['test']} | {series(t)} | {kpa(t)} | {float(t['ID0']):.2f} | {role} | {phi_c:.1f} | {100 * qc:.0f} % "
              f"| {100 * (evc or 0):.0f} % | {phi_lab:.1f} | {phi50:.1f} [{phi05:.1f}, {phi95:.1f}] | {100 * ev_lab:.1f} % "
              f"| {100 * ev50:.1f} % |")
    pred_rows = [r for r in rows if not r[1]]
    if pred_rows:
        print(f"\nover the {len(pred_rows)} tests not calibrated on: q coverage {100 * sum(r[3] for r in pred_rows) / len(pred_rows):.0f} %, "
              f"eps_v coverage {100 * sum(r[4] or 0 for r in pred_rows) / len(pred_rows):.0f} % (nominal 90 %)")


if __name__ == '__main__':
    main()
