#!/usr/bin/python3
"""How far apart in memory a sphere's neighbours are: for each `demcal_bench dense` data file, the
share of listed pairs (centre distance < r_i + r_j + skin, skin 0.1 mean diameter as the engine's)
whose partner index is more than g rows from its own. Pairs that jump far miss the cache.
Usage: /usr/bin/python3 bench/partner_gaps.py DATA_FILE ...
"""
import sys

import numpy as np
from scipy.spatial import cKDTree


def load(path):
    rows, in_atoms = [], False
    with open(path) as f:
        for line in f:
            if line.startswith('Atoms'):
                in_atoms = True
                continue
            fields = line.split()
            if in_atoms and len(fields) == 7:
                rows.append([float(x) for x in fields[2:]])
    if not rows:
        sys.exit(f'{path}: no atoms (expected a demcal_bench dense data file)')
    a = np.array(rows)
    return a[:, 0] / 2, a[:, 2:5]


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    print('| N | listed pairs per sphere | median gap | g > 100 | g > 1000 | g > 3500 | g > 10,000 |')
    print('|---|---|---|---|---|---|---|')
    for path in sys.argv[1:]:
        r, x = load(path)
        skin = 0.1 * 2 * r.mean()
        pairs = cKDTree(x).query_pairs(2 * r.max() + skin, output_type='ndarray')
        i, j = pairs[:, 0], pairs[:, 1]
        listed = np.linalg.norm(x[i] - x[j], axis=1) < r[i] + r[j] + skin
        gap = np.abs(j[listed] - i[listed])
        shares = ' | '.join(f'{100 * (gap > g).mean():.1f} %' for g in (100, 1000, 3500, 10000))
        print(f'| {len(r)} | {listed.sum() / len(r):.2f} | {int(np.median(gap))} | {shares} |')


if __name__ == '__main__':
    main()
