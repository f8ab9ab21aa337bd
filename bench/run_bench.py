#!/usr/bin/python3
"""Throughput benchmark: particle-steps per second, single thread, demcal against its peers
measured in the same run (ratios, since these machines are noisy).

1. Shearing phase of the Jimenez triaxial test at N = 1000, 5000, 20000: demcal and YADE (-j1),
   both driven to --shear-strain axial strain; the rate counts shear steps only.
2. The same dense packing (made by demcal: isotropic compression at zero friction) at
   N = 1000, 5000, 20000, 50000: demcal and LAMMPS (gran/hooke/history, fixed walls, skin 0.1 d),
   each for the same number of steps.

Usage (repository root, after building and `scripts/install-deps.sh --bench`):
  /usr/bin/python3 bench/run_bench.py [--out bench/out/bench] [--yade-sizes 1000,5000,20000]
                                      [--lammps-sizes 1000,5000,20000,50000] [--build build]
Prints a markdown table and writes OUT/bench.json.
"""
import argparse, json, os, re, subprocess, sys, time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SPEC = os.path.join(ROOT, 'experiments', 'jimenez', 'clean_ballast.toml')
ENV = dict(os.environ, OMP_NUM_THREADS='1')
BUILD = os.path.join(ROOT, 'build')  # --build


def sh(cmd, log):
    with open(log, 'w') as f:
        code = subprocess.call(cmd, stdout=f, stderr=subprocess.STDOUT, env=ENV)
    if code != 0:
        sys.exit(f'failed ({code}): {" ".join(cmd)}; see {log}')
    with open(log) as f:
        return f.read()


def shear(n, strain, out):
    d = os.path.join(out, f'shear_demcal_{n}')
    os.makedirs(d, exist_ok=True)
    sh([os.path.join(BUILD, 'demcal'), 'run', SPEC, '--seed', '1', '--out', d,
        '--set', f'sample.particles={n}', '--set', f'triaxial.final_axial_strain={strain}'], os.path.join(d, 'log.txt'))
    with open(os.path.join(d, 'summary.json')) as f:
        dem = json.load(f)['shear_particle_steps_per_s']
    y = os.path.join(out, f'shear_yade_{n}')
    os.makedirs(y, exist_ok=True)
    sh(['yade', '-j1', '-n', '-x', os.path.join(ROOT, 'simulators', 'yade', 'triaxial.py'), SPEC, '1', y,
        f'sample.particles={n}', f'triaxial.final_axial_strain={strain}'], os.path.join(y, 'log.txt'))
    with open(os.path.join(y, 'summary.json')) as f:
        yade = json.load(f)['shear_particle_steps_per_s']
    return dem, yade


def dense(n, out):
    steps = max(1000, int(2e7 / n))
    data = os.path.join(out, f'dense_{n}.data')
    text = sh([os.path.join(BUILD, 'demcal_bench'), 'dense', str(n), str(steps), data],
              os.path.join(out, f'dense_demcal_{n}.log'))
    dem = json.loads(text.strip().splitlines()[-1])
    w = dem['walls_m']
    kn = dem['young_pa'] * dem['mean_radius_m']  # 2 E R R / (R + R) at the mean radius
    skin = 0.1 * 2 * dem['mean_radius_m']
    args = ['lmp', '-log', 'none', '-screen', os.path.join(out, f'dense_lammps_{n}.screen'),
            '-in', os.path.join(ROOT, 'bench', 'lammps', 'dense.in'),
            '-var', 'data', data, '-var', 'skin', repr(skin), '-var', 'kn', repr(kn), '-var', 'kt', repr(0.25 * kn),
            '-var', 'dt', repr(dem['dt_s']), '-var', 'steps', str(steps)]
    for name, v in zip(['xlo', 'xhi', 'ylo', 'yhi', 'zlo', 'zhi'], w):
        args += ['-var', name, repr(v)]
    t = time.time()
    sh(args, os.path.join(out, f'dense_lammps_{n}.log'))
    wall = time.time() - t
    with open(os.path.join(out, f'dense_lammps_{n}.screen')) as f:
        screen = f.read()
    m = re.search(r'Loop time of ([0-9.eE+-]+) on 1 procs for (\d+) steps with (\d+) atoms', screen)
    if not m:
        sys.exit(f'no LAMMPS loop time in {out}/dense_lammps_{n}.screen')
    lam = int(m.group(3)) * int(m.group(2)) / float(m.group(1))
    return dem, lam, wall


def main():
    global BUILD
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--out', default=os.path.join(ROOT, 'bench', 'out', 'bench'))
    ap.add_argument('--yade-sizes', default='1000,5000,20000')
    ap.add_argument('--lammps-sizes', default='1000,5000,20000,50000')
    ap.add_argument('--shear-strain', type=float, default=0.01)
    ap.add_argument('--build', default=BUILD, help='the build directory whose demcal and demcal_bench are timed')
    a = ap.parse_args()
    BUILD = os.path.abspath(a.build)
    for exe in ('demcal', 'demcal_bench'):
        if not os.access(os.path.join(BUILD, exe), os.X_OK):
            sys.exit(f'{os.path.join(BUILD, exe)}: not found or not executable (build first, or pass --build DIR)')
    print(f'timing {BUILD}/demcal_bench', file=sys.stderr)
    os.makedirs(a.out, exist_ok=True)
    results = {'shear': [], 'dense': []}
    print('| N | demcal shear (p-steps/s) | YADE -j1 shear | demcal / YADE |\n|---|---|---|---|')
    for n in [int(x) for x in a.yade_sizes.split(',') if x]:
        dem, yade = shear(n, a.shear_strain, a.out)
        results['shear'].append({'N': n, 'demcal': dem, 'yade': yade})
        print(f'| {n} | {dem:.3g} | {yade:.3g} | {dem / yade:.2f} |', flush=True)
    print('\n| N | coordination | demcal dense (p-steps/s) | LAMMPS | demcal / LAMMPS | demcal RSS B/particle | stages n/f/w/i (s) |')
    print('|---|---|---|---|---|---|---|')
    for n in [int(x) for x in a.lammps_sizes.split(',') if x]:
        dem, lam, _ = dense(n, a.out)
        results['dense'].append({'N': n, 'demcal': dem, 'lammps': lam})
        st = dem['stage_seconds']
        print(f"| {n} | {dem['coordination']:.2f} | {dem['particle_steps_per_s']:.3g} | {lam:.3g} | "
              f"{dem['particle_steps_per_s'] / lam:.2f} | {dem['rss_bytes_per_particle']:.0f} | "
              f"{st['neighbors']:.2f}/{st['forces']:.2f}/{st['walls']:.2f}/{st['integrate']:.2f} |", flush=True)
    with open(os.path.join(a.out, 'bench.json'), 'w') as f:
        json.dump(results, f, indent=2)


if __name__ == '__main__':
    main()
