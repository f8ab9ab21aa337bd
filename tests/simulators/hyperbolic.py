#!/usr/bin/env python3
"""A stand-in external engine for demcal's [simulator] protocol: a hyperbolic q(eps) whose
strength follows the friction angle and whose stiffness follows Young's modulus, and a dilatancy
that follows the friction, each with a seeded packing-like scatter; its void ratio rises with the
compaction friction as a packing's does (0.60 at 0 degrees to 0.78 at 90). Milliseconds per run.

  hyperbolic.py SPEC SEED OUT     (writes OUT/curve.csv and OUT/summary.json)
  hyperbolic.py --version
"""
import json
import math
import os
import random
import sys
import tomllib

if sys.argv[1:] == ["--version"]:
    print("hyperbolic stand-in 1.0")
    sys.exit(0)
spec_path, seed, out = sys.argv[1], int(sys.argv[2]), sys.argv[3]
with open(spec_path, "rb") as f:
    spec = tomllib.load(f)
phi = math.radians(spec["material"]["friction_deg"])
young = spec["material"]["young_pa"]
sigma3 = spec["triaxial"]["confining_pa"]
final = spec["triaxial"]["final_axial_strain"]
step = spec["triaxial"].get("curve_strain_step", 0.0025)  # the spec file itself may leave it at its default
rng = random.Random(seed)
kp = (1 + math.sin(phi)) / (1 - math.sin(phi))
q_ult = sigma3 * (kp - 1) * (1 + 0.03 * rng.gauss(0, 1))
e_initial = 0.5 * young * (1 + 0.05 * rng.gauss(0, 1))
dilation = math.sin(phi) * (1 + 0.05 * rng.gauss(0, 1))
e0 = 0.60 + 0.002 * spec["triaxial"].get("compaction_friction_deg", 0.0) + 0.005 * rng.gauss(0, 1)
rows = ["axial_strain,volumetric_strain,q_pa,void_ratio"]
n = int(round(final / step))
for k in range(n + 1):
    eps = k * step
    q = eps / (1 / e_initial + eps / q_ult)
    ev = 0.2 * eps - 4 * dilation * eps * eps
    rows.append(f"{eps!r},{ev!r},{q!r},{e0 * (1 - ev) - ev!r}")
with open(os.path.join(out, "curve.csv"), "w") as f:
    f.write("\n".join(rows) + "\n")
with open(os.path.join(out, "summary.json"), "w") as f:
    json.dump({"e0": e0, "particles": spec["sample"]["particles"]}, f)
