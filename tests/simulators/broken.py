#!/usr/bin/env python3
"""A deliberately broken external engine, for the [simulator] protocol's failure paths: at a
friction below 15 degrees it exits 1, above 35 it hangs, at E below 20 MPa it writes a curve
without q_pa; elsewhere it is tests/simulators/hyperbolic.py.

  broken.py SPEC SEED OUT
"""
import os
import runpy
import sys
import time
import tomllib

if sys.argv[1:] != ["--version"]:
    with open(sys.argv[1], "rb") as f:
        spec = tomllib.load(f)
    friction, young = spec["material"]["friction_deg"], spec["material"]["young_pa"]
    if friction < 15:
        sys.exit(f"broken.py: friction {friction:.2f} degrees is below what this model accepts")
    if friction > 35:
        time.sleep(3600)
    if young < 2e7:
        with open(os.path.join(sys.argv[3], "curve.csv"), "w") as f:
            f.write("axial_strain,volumetric_strain\n0,0\n0.01,0.001\n")
        sys.exit(0)
runpy.run_path(os.path.join(os.path.dirname(os.path.abspath(__file__)), "hyperbolic.py"), run_name="__main__")
