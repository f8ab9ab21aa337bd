#!/usr/bin/python3
"""How far apart in memory a sphere's neighbours are: for each `demcal_bench dense` data file, the
share of listed pairs (centre distance < r_i + r_j + skin, skin 0.1 mean diameter as the engine's)
whose partner index is more than g rows from its own. Pairs that jump far miss the cache.
With --curves, also for the spheres re-sorted along a Morton and a Hilbert curve (6 bits per
axis over the packing's bounding cube), to see what another order would buy.
Usage: /usr/bin/python3 bench/partner_gaps.py [--curves] DATA_FILE ...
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


def interleave(c, bits):
    h = np.zeros(len(c), dtype=np.int64)
    for b in range(bits - 1, -1, -1):
        for axis in range(3):
            h = (h << 1) | ((c[:, axis] >> b) & 1)
    return h


def hilbert_key(c, bits):
    """Skilling's axes-to-transpose (AIP Conf. Proc. 707, 2004), then the bits interleaved."""
    x = c.copy()
    q = 1 << (bits - 1)
    while q > 1:
        p = q - 1
        for axis in range(3):
            high = (x[:, axis] & q) != 0
            x[high, 0] ^= p
            t = (x[~high, 0] ^ x[~high, axis]) & p
            x[~high, 0] ^= t
            x[~high, axis] ^= t
        q >>= 1
    for axis in range(1, 3):
        x[:, axis] ^= x[:, axis - 1]
    t = np.zeros(len(x), dtype=np.int64)
    q = 1 << (bits - 1)
    while q > 1:
        t[(x[:, 2] & q) != 0] ^= q - 1
        q >>= 1
    for axis in range(3):
        x[:, axis] ^= t
    return interleave(x, bits)


def row(label, n, i, j, order):
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    gap = np.abs(rank[i] - rank[j])
    shares = ' | '.join(f'{100 * (gap > g).mean():.1f} %' for g in (100, 1000, 3500, 10000))
    print(f'| {n} | {label} | {len(i) / n:.2f} | {int(np.median(gap))} | {shares} |')


def main():
    args = [a for a in sys.argv[1:] if a != '--curves']
    if not args:
        sys.exit(__doc__)
    print('| N | order | listed pairs per sphere | median gap | g > 100 | g > 1000 | g > 3500 | g > 10,000 |')
    print('|---|---|---|---|---|---|---|---|')
    for path in args:
        r, x = load(path)
        skin = 0.1 * 2 * r.mean()
        pairs = cKDTree(x).query_pairs(2 * r.max() + skin, output_type='ndarray')
        listed = np.linalg.norm(x[pairs[:, 0]] - x[pairs[:, 1]], axis=1) < r[pairs[:, 0]] + r[pairs[:, 1]] + skin
        i, j = pairs[listed, 0], pairs[listed, 1]
        row('file (demcal\'s)', len(r), i, j, np.arange(len(r)))
        if len(args) != len(sys.argv) - 1:
            bits = 6
            lo, span = x.min(0), (x.max(0) - x.min(0)).max()
            c = np.minimum(((x - lo) / span * (1 << bits)).astype(np.int64), (1 << bits) - 1)
            row('Morton, 6 bits', len(r), i, j, np.argsort(interleave(c, bits), kind='stable'))
            row('Hilbert, 6 bits', len(r), i, j, np.argsort(hilbert_key(c, bits), kind='stable'))


if __name__ == '__main__':
    main()
