#!/usr/bin/python3
"""Makes a reference target curve with YADE: runs simulators/yade/triaxial.py on a demcal spec for several
seeds and writes the mean q and volumetric strain at regular axial-strain points as a lab CSV
(axial_strain, q_pa, volumetric_strain) that `demcal calibrate --target FILE@PA` reads. The header
comments record the command, the overrides, the seeds and each seed's e0, so the file says how it
was made.

Usage (from the repository root, after `scripts/install-deps.sh --bench`):
  /usr/bin/python3 bench/yade/make_reference.py SPEC OUT.csv [--seeds 1,2,3] [--max-strain 0.04]
                   [--step 0.0025] [--jobs 1] [--set section.key=value ...]
"""
import argparse, concurrent.futures as cf, csv, os, shlex, subprocess, sys, tempfile, time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))


def run_yade(spec, seed, out_dir, sets):
    cmd = ['yade', '-j1', '-n', '-x', os.path.join(HERE, '..', '..', 'simulators', 'yade', 'triaxial.py'), spec, str(seed), out_dir] + sets
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0 or not os.path.exists(os.path.join(out_dir, 'curve.csv')):
        sys.exit(f'make_reference: YADE failed for seed {seed}:\n{done.stdout[-2000:]}\n{done.stderr[-2000:]}')
    with open(os.path.join(out_dir, 'curve.csv')) as f:
        rows = list(csv.DictReader(f))
    return {k: np.array([float(r[k]) for r in rows]) for k in ('axial_strain', 'q_pa', 'volumetric_strain', 'void_ratio')}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('spec')
    ap.add_argument('out')
    ap.add_argument('--seeds', default='1,2,3,4,5,6')
    ap.add_argument('--max-strain', type=float, default=0.04)
    ap.add_argument('--step', type=float, default=0.0025)
    ap.add_argument('--jobs', type=int, default=1)
    ap.add_argument('--set', action='append', default=[], dest='sets')
    a = ap.parse_args()
    seeds = [int(s) for s in a.seeds.split(',')]
    # Shear a little past the last point so that every point is inside every curve.
    sets = a.sets + [f'triaxial.final_axial_strain={a.max_strain + 0.005}']
    points = np.arange(1, int(round(a.max_strain / a.step)) + 1) * a.step
    t0 = time.time()
    with tempfile.TemporaryDirectory() as tmp, cf.ThreadPoolExecutor(a.jobs) as ex:
        curves = list(ex.map(lambda s: run_yade(a.spec, s, os.path.join(tmp, str(s)), sets), seeds))
    q = np.array([np.interp(points, c['axial_strain'], c['q_pa']) for c in curves])
    ev = np.array([np.interp(points, c['axial_strain'], c['volumetric_strain']) for c in curves])
    command = ' '.join(shlex.quote(x) for x in ['/usr/bin/python3', 'bench/yade/make_reference.py'] + sys.argv[1:])
    yade_version = subprocess.run(['yade', '--version'], capture_output=True, text=True).stdout.strip().splitlines()
    with open(a.out + '.tmp', 'w') as f:
        f.write(f'# Mean of {len(seeds)} YADE runs ({yade_version[0] if yade_version else "yade"}) of {a.spec}\n')
        f.write(f'# made by: {command}\n')
        f.write(f'# overrides: {" ".join(sets)}\n')
        e0 = ' '.join('%.4f' % c['void_ratio'][0] for c in curves)
        f.write(f'# seeds: {a.seeds}; e0 per seed: {e0}\n')
        f.write(f'# q_pa sd over seeds at the last point: {q[:, -1].std(ddof=1) if len(seeds) > 1 else 0:.1f} Pa; '
                f'{time.time() - t0:.0f} s of YADE\n')
        f.write('axial_strain,q_pa,volumetric_strain\n')
        for e, qq, vv in zip(points, q.mean(0), ev.mean(0)):
            f.write(f'{e:.6g},{qq:.8g},{vv:.8g}\n')
    os.replace(a.out + '.tmp', a.out)
    print(f'{a.out}: {len(points)} points, mean of seeds {a.seeds}, {time.time() - t0:.0f} s')


if __name__ == '__main__':
    main()
