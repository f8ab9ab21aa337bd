#!/usr/bin/python3
"""Joint calibration of plain spheres to the laboratory drained triaxial curves of a dense sand
(../shared/reference/lab_toyoura/, Toyoura sand at 0.2, 0.5 and 1.0 MPa). The lab files are read
from the shared folder and converted into demcal target CSVs in the output folder (they are not
copied into the project): q = (sigma1/sigma3 - 1) sigma3, strains from percent to fractions,
volumetric strain compression positive as in the files. Then `demcal calibrate` fits friction and
Young's modulus of experiments/toyoura/dense_sand.toml to the three curves at once, and this script
prints, per confining stress, the lab and fitted peak friction angles and the curve errors.

With --rolling-stiffness A the spheres get rolling resistance (kr = A ks R1 R2, switched off during
compaction so that the packing is the plain-sphere one) and its limit material.rolling_friction is
a third calibrated parameter, in [0, 1.5].

Usage (from the repository root, after building):
  /usr/bin/python3 bench/toyoura/fit.py [--out bench/out/toyoura] [--seeds 2] [--budget 120]
                                        [--lab ../shared/reference/lab_toyoura] [--threads 2]
                                        [--rolling-stiffness 0.5 [--rolling-max 1.5]] [--method bayes]
"""
import argparse, json, math, os, subprocess, sys, time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TESTS = [('Test_0.2.data', 0.2e6), ('Test_0.5.data', 0.5e6), ('Test_1.0.data', 1.0e6)]


def read_lab(path, sigma3):
    rows = []
    with open(path) as f:
        for line_no, line in enumerate(f, 1):
            if line.startswith('#') or not line.strip():
                continue
            cells = line.split()
            if len(cells) != 5:
                sys.exit(f'{path}:{line_no}: expected 5 columns (e_v e_x e_y e_z s33_over_s11), found {len(cells)}')
            ev, _, _, ez, ratio = (float(c) for c in cells)
            rows.append((ez / 100, (ratio - 1) * sigma3, ev / 100))
    # Targets need strictly increasing strain and no zero-strain row (q is 0 there by definition).
    out, last = [], 0.0
    for ez, q, ev in rows:
        if ez > last:
            out.append((ez, q, ev))
            last = ez
    return np.array(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--out', default=os.path.join(ROOT, 'bench', 'out', 'toyoura'))
    ap.add_argument('--lab', default=os.path.join(ROOT, '..', 'shared', 'reference', 'lab_toyoura'))
    ap.add_argument('--seeds', type=int, default=2)
    ap.add_argument('--budget', type=int, default=120)
    ap.add_argument('--threads', type=int, default=2)
    ap.add_argument('--demcal', default=os.path.join(ROOT, 'build', 'demcal'))
    ap.add_argument('--rolling-stiffness', type=float, default=0.0)
    ap.add_argument('--method', default='least-squares', choices=['least-squares', 'bayes'],  # passed on explicitly
                    help='bayes: the posterior and its predictive check per confining stress (posterior.json)')
    ap.add_argument('--rolling-max', type=float, default=1.5, help='upper bound of the rolling limit')
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    targets, labs = [], {}
    for name, sigma3 in TESTS:
        lab = read_lab(os.path.join(a.lab, name), sigma3)
        labs[sigma3] = lab
        csv = os.path.join(a.out, name.replace('.data', '.csv'))
        with open(csv, 'w') as f:
            f.write(f'# converted by bench/toyoura/fit.py from {name} (sigma3 = {sigma3:g} Pa)\n')
            f.write('axial_strain,q_pa,volumetric_strain\n')
            for ez, q, ev in lab:
                f.write(f'{ez:.8g},{q:.8g},{ev:.8g}\n')
        targets += ['--target', f'{csv}@{sigma3:g}']
    cmd = [a.demcal, 'calibrate', os.path.join(ROOT, 'experiments', 'toyoura', 'dense_sand.toml'),
           '--param', 'material.friction_deg:10:60', '--param', 'material.young_pa:1e8:1e10:log', *targets,
           '--method', a.method, *(['--seeds', str(a.seeds), '--budget', str(a.budget)] if a.method == 'least-squares' else []),
           '--threads', str(a.threads),
           '--db', os.path.join(a.out, 'demcal.sqlite'), '--out', os.path.join(a.out, 'calibration')]
    fixed = []
    if a.rolling_stiffness > 0:
        cmd += ['--param', f'material.rolling_friction:0:{a.rolling_max:g}']
        fixed = [f'material.rolling_stiffness={a.rolling_stiffness!r}', 'triaxial.compaction_rolling_friction=0']
        for s in fixed:
            cmd += ['--set', s]
    print('$ ' + ' '.join(cmd), flush=True)
    t0 = time.time()
    subprocess.run(cmd, check=True)
    wall = time.time() - t0
    if a.method == 'bayes':
        with open(os.path.join(a.out, 'calibration', 'posterior.json')) as f:
            post = json.load(f)
        print(f'\n{post["dem_runs"]} DEM runs ({post["simulations"]} simulations), {wall:.0f} s wall; stop: {post["stop"]}')
        for k, v in post['parameters'].items():
            print(f'{k}: median {v["q50"]:.5g}, 90 % [{v["q05"]:.5g}, {v["q95"]:.5g}], R-hat {v["rhat"]:.3f}, ESS {v["ess"]:.0f}: {v["identification"]}')
        print(f'model check: p = {post["model_check"]["p_value"]:.3g} (model error: {post["model_check"]["model_error"]})')
        for t in post['predictive']:
            print(f'predictive 90 % band: {t["q_coverage_90"] * 100:.0f} % of q points, '
                  f'{(t["ev_coverage_90"] or 0) * 100:.0f} % of eps_v points of {os.path.basename(t["target"])}')
        return
    with open(os.path.join(a.out, 'calibration', 'best.json')) as f:
        best = json.load(f)
    print(f'\n{best["simulations"]} simulations, {best["evaluations"]} evaluations, {wall:.0f} s wall')
    for k, v in best['parameters'].items():
        print(f'{k}: {v:.5g} +- {best["interval_95_halfwidths"][k]} (95 %), objective {best["objective"]:.4g}')
    # The fitted curves at each stress: rerun the best point through `demcal run` for seed 1001
    # (the calibration's first replica, so it is the same curve the objective saw).
    print('\n| sigma3 (MPa) | lab peak phi (deg) | fit peak phi (deg) | shortfall (deg) | q RMS error (% of lab peak) |')
    print('|---|---|---|---|---|')
    sets = fixed + [f'{k}={v!r}' for k, v in best['parameters'].items()]
    for sigma3, lab in labs.items():
        out = os.path.join(a.out, f'best_{sigma3 / 1e6:g}MPa')
        run = [a.demcal, 'run', os.path.join(ROOT, 'experiments', 'toyoura', 'dense_sand.toml'), '--seed', '1001',
               '--out', out, '--set', f'triaxial.confining_pa={sigma3:.17g}',
               '--set', f'triaxial.final_axial_strain={min(0.6, lab[-1, 0] + 0.005):.17g}']
        for s in sets:
            run += ['--set', s]
        subprocess.run(run, check=True, capture_output=True)
        d = np.genfromtxt(os.path.join(out, 'curve.csv'), delimiter=',', names=True)
        q_fit = np.interp(lab[:, 0], d['axial_strain'], d['q_pa'])
        phi = lambda q: math.degrees(math.asin(q / (q + 2 * sigma3)))
        lab_phi, fit_phi = phi(lab[:, 1].max()), phi(d['q_pa'][d['axial_strain'] <= lab[-1, 0] + 1e-9].max())
        rms = math.sqrt(np.mean((q_fit - lab[:, 1]) ** 2)) / lab[:, 1].max() * 100
        print(f'| {sigma3 / 1e6:g} | {lab_phi:.1f} | {fit_phi:.1f} | {lab_phi - fit_phi:.1f} | {rms:.1f} |')


if __name__ == '__main__':
    main()
