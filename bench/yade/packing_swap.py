#!/usr/bin/python3
"""Is a difference between demcal and YADE made while compacting or while shearing? Each engine
compacts a sample per seed, and each packing is then sheared by both engines (positions and radii
cross; velocities and contact shear forces start at zero in both). The continuous runs (compacted
and sheared in one engine, history kept) are printed beside them.

If the packings' origin decides q_peak, the gap is made compacting; if the shearing engine does, it
is made shearing. A packing sheared in the engine that made it is the control for the lost history.

With --swap cloud, the loose clouds cross instead: each engine compacts and shears the other's
initial cloud (demcal's random_cloud, YADE's makeCloud), which tells the cloud from the compaction.

Usage (from the repository root, after building and `scripts/install-deps.sh --bench`):
  /usr/bin/python3 bench/yade/packing_swap.py --spec SPEC [--swap packing|cloud] [--seeds 4] [--jobs 2] [--out DIR]
                                      [--demcal build] [--set section.key=value ...]
"""
import argparse, concurrent.futures as cf, os, sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from compare import ROOT, interval, metrics, read_curve, run  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--spec', required=True)
    ap.add_argument('--swap', choices=('packing', 'cloud'), default='packing')
    ap.add_argument('--seeds', type=int, default=4)
    ap.add_argument('--jobs', type=int, default=2)
    ap.add_argument('--out', default=os.path.join(ROOT, 'bench', 'out', 'packing_swap'))
    ap.add_argument('--demcal', default=os.path.join(ROOT, 'build'), help='the build folder')
    ap.add_argument('--set', action='append', default=[], metavar='section.key=value')
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    swap = os.path.join(a.demcal, 'demcal_packing_swap')
    demcal = os.path.join(a.demcal, 'demcal')
    yade = ['yade', '-j1', '-n', '-x', os.path.join(ROOT, 'simulators', 'yade', 'triaxial.py')]
    sets_flags = [x for s in a.set for x in ('--set', s)]
    seeds = range(1, a.seeds + 1)
    o = lambda *p: os.path.join(a.out, *p)

    # Stage 1: the packings (or clouds), and the continuous runs (YADE's writes its own on the way).
    what, made_by = ('packing', 'compact') if a.swap == 'packing' else ('cloud', 'cloud')
    first = []
    for s in seeds:
        first.append(([swap, made_by, a.spec, str(s), o(f'demcal_{s}.csv')] + a.set, o(f'{made_by}_demcal_{s}.log')))
        first.append((yade + [a.spec, str(s), o(f'yade_run_{s}'), f'{what}_out={o(f"yade_{s}.csv")}'] + a.set,
                      o(f'yade_run_{s}.log')))
        first.append(([demcal, 'run', a.spec, '--seed', str(s), '--no-plot', '--out', o(f'demcal_run_{s}')] + sets_flags,
                      o(f'demcal_run_{s}.log')))
    # Stage 2: every packing sheared (every cloud compacted and sheared) by both engines.
    second = []
    for s in seeds:
        for made in ('demcal', 'yade'):
            packing = o(f'{made}_{s}.csv')
            second.append(([swap, 'shear' if a.swap == 'packing' else 'run', a.spec, packing, o(f'{made}_in_demcal_{s}')] +
                           a.set, o(f'{made}_in_demcal_{s}.log')))
            second.append((yade + [a.spec, str(s), o(f'{made}_in_yade_{s}'), f'{what}_in={packing}'] + a.set,
                           o(f'{made}_in_yade_{s}.log')))
    with cf.ThreadPoolExecutor(a.jobs) as pool:
        list(pool.map(lambda c: run(*c), first))
        list(pool.map(lambda c: run(*c), second))

    verb = 'sheared' if a.swap == 'packing' else 'compacted and sheared'
    cases = [('demcal, continuous', 'demcal_run_{}'), ('YADE, continuous', 'yade_run_{}')]
    for made, made_name in (('demcal', 'demcal'), ('yade', 'YADE')):
        for by, by_name in (('demcal', 'demcal'), ('yade', 'YADE')):
            cases.append((f'{made_name} {what}, {verb} in {by_name}', f'{made}_in_{by}_{{}}'))
    print(f'{len(seeds)} seeds, spec {a.spec} {" ".join(a.set)}; mean +- 95 % t halfwidth')
    print(f'| {what}, then | e0 | q_peak (kPa) | E50 (MPa) | q_ult (kPa) | end eps_v (%) |')
    print('|---|---|---|---|---|---|')
    for name, pattern in cases:
        m = [metrics(read_curve(o(pattern.format(s), 'curve.csv'))) for s in seeds]
        cell = lambda k, scale, fmt: fmt.format(*[x * scale for x in interval([r[k] for r in m])[:2]])
        print(f'| {name} | {cell("e0", 1, "{:.3f} +- {:.3f}")} | {cell("q_peak", 1e-3, "{:.1f} +- {:.1f}")} | '
              f'{cell("E50", 1e-6, "{:.2f} +- {:.2f}")} | {cell("q_ult", 1e-3, "{:.1f} +- {:.1f}")} | '
              f'{cell("ev_end", 100, "{:.2f} +- {:.2f}")} |')


if __name__ == '__main__':
    main()
