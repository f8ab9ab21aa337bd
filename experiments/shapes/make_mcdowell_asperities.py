#!/usr/bin/env python3
"""Writes McDowell & Li's tetrahedral 10-sphere clump with 1, 3, 6 and 8 breakable asperities.

The core is mcdowell_tetra10.csv (spheres of 5.4 mm at the vertices and edge midpoints of a regular
tetrahedron, longest axis d50 = 13.33 mm). Asperities are spheres of 2 mm diameter (the paper's),
each touching its host sphere on the outside, on the line from the clump's centre through the host.
The paper places them "at the vertices" at random; a tetrahedron has four vertices, so the sites
are the 4 vertex spheres first, then the edge spheres in pairs of opposite edges (which keeps the
6- and 8-asperity grains symmetric about the centre):
  1: one vertex; 3: three vertices; 6: 4 vertices + 1 pair of opposite edges; 8: 4 vertices + 2 pairs.
Usage: python3 make_mcdowell_asperities.py   (writes beside itself)
"""
import math
import os
import sys

here = os.path.dirname(os.path.abspath(sys.argv[0]))
core = []
with open(os.path.join(here, "mcdowell_tetra10.csv")) as f:
    for line in f:
        if line.startswith("#") or line.startswith("x_m") or not line.strip():
            continue
        core.append([float(v) for v in line.split(",")])

vertices = [k for k, s in enumerate(core) if abs(math.hypot(s[0], s[1], s[2]) - max(math.hypot(*c[:3]) for c in core)) < 1e-9]
edges = [k for k in range(len(core)) if k not in vertices]
# Opposite edges have opposite midpoints.
pairs, used = [], set()
for a in edges:
    if a in used:
        continue
    b = min((e for e in edges if e != a and e not in used), key=lambda e: sum((core[a][i] + core[e][i]) ** 2 for i in range(3)))
    pairs.append((a, b))
    used.update((a, b))
sites = {1: vertices[:1], 3: vertices[:3], 6: vertices + list(pairs[0]), 8: vertices + list(pairs[0] + pairs[1])}
r_asperity = 0.001

for count, hosts in sites.items():
    path = os.path.join(here, f"mcdowell_tetra10_a{count}.csv")
    with open(path, "w") as out:
        out.write(f"# McDowell & Li (seed 003): the tetrahedral 10-sphere clump (mcdowell_tetra10.csv) with {count}\n")
        out.write("# breakable asperities of 2 mm diameter, each touching its host sphere on the line from the centre.\n")
        out.write("# Written by make_mcdowell_asperities.py (sites: vertices first, then pairs of opposite edges).\n")
        out.write("x_m,y_m,z_m,radius_m,asperity\n")
        for s in core:
            out.write(f"{s[0]:.12g},{s[1]:.12g},{s[2]:.12g},{s[3]:.12g},0\n")
        for h in hosts:
            x, y, z, r = core[h]
            d = math.hypot(x, y, z)
            k = (d + r + r_asperity) / d
            out.write(f"{k * x:.12g},{k * y:.12g},{k * z:.12g},{r_asperity:.12g},1\n")
    print(path)
