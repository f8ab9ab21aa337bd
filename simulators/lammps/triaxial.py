#!/usr/bin/env python3
"""demcal's drained triaxial test as a LAMMPS granular deck, through demcal's [simulator] protocol
(docs/guide/external-engine.md): an example of a second external engine, which reads the spec as
JSON, writes its own input deck and runs the `lmp` binary.

  triaxial.py SPEC_JSON SEED OUT [LMP]   (writes OUT/curve.csv, OUT/summary.json, OUT/in.triaxial)
  triaxial.py --version [LMP]

It is not demcal's test in another engine, and does not claim to be: the cell is periodic (no
walls), the stresses are LAMMPS's virial, the lateral stress is held by fix press/berendsen, the
axial strain is driven by fix deform at the true strain rate, the contact law is gran/hooke/history
(kn = E d / 2 for the mean diameter d, as demcal's linear law for two mean spheres; kt = ratio x kn)
with viscous normal damping instead of demcal's local damping. Spheres of one size fraction
(diameter_m +- diameter_spread) with the linear law only; anything else is refused by name.
Compaction: random spheres at the spec's solid fraction, pressed isotropically to sigma3 at the
compaction friction until the pressure is within stress_tolerance and the unbalanced force ratio
(mean net force over mean contact force, YADE's unbalancedForce) is below stability_criterion.
"""
import itertools
import json
import math
import os
import random
import re
import subprocess
import sys

LMP_DEFAULT = "lmp"


def version(lmp):
    out = subprocess.run([lmp, "-h"], capture_output=True, text=True, check=True).stdout
    line = next((l for l in out.splitlines() if l.startswith("Large-scale Atomic")), "")
    m = re.search(r"- (.*)$", line)
    return "LAMMPS " + (m.group(1).strip() if m else "unknown version")


def refuse(spec_path, what):
    raise SystemExit(f"{spec_path}: {what}: not in simulators/lammps/triaxial.py (spheres of one size "
                     "fraction, material.law = \"linear\", no rolling resistance, fouling or bonds)")


def cloud(n, d, spread, side, height, rng):
    """Random non-overlapping spheres in a periodic side x side x height box (random sequential
    addition on a cell grid): diameters uniform in d (1 +- spread)."""
    diameters = [d * (1 + spread * (2 * rng.random() - 1)) for _ in range(n)]
    diameters.sort(reverse=True)  # the large ones first, while there is room
    cell = d * (1 + spread)
    dims = [max(1, int(side / cell)), max(1, int(side / cell)), max(1, int(height / cell))]
    size = [side / dims[0], side / dims[1], height / dims[2]]
    lengths = (side, side, height)
    grid = {}
    placed = []

    def cell_of(p):
        return tuple(int(p[k] / size[k]) % dims[k] for k in range(3))

    def neighbours(c):
        for offset in itertools.product((-1, 0, 1), repeat=3):
            yield from grid.get(tuple((c[k] + offset[k]) % dims[k] for k in range(3)), ())

    def overlaps(p, di, q, dj):
        r2 = sum(min(abs(p[k] - q[k]), lengths[k] - abs(p[k] - q[k])) ** 2 for k in range(3))  # nearest image
        return r2 < (0.5 * (di + dj)) ** 2

    for di in diameters:
        for _ in range(100000):
            p = [rng.random() * length for length in lengths]
            c = cell_of(p)
            if not any(overlaps(p, di, *placed[j]) for j in neighbours(c)):
                grid.setdefault(c, []).append(len(placed))
                placed.append((p, di))
                break
        else:
            raise SystemExit(f"could not place {n} spheres at this solid fraction (placed {len(placed)})")
    return placed


def main():
    args = sys.argv[1:]
    if args[:1] == ["--version"]:
        print(version(args[1] if len(args) > 1 else LMP_DEFAULT))
        return
    if len(args) < 3:
        raise SystemExit(__doc__)
    spec_path, seed, out = args[0], int(args[1]), os.path.abspath(args[2])
    lmp = args[3] if len(args) > 3 else LMP_DEFAULT
    with open(spec_path) as f:
        spec = json.load(f)
    sample, material, tri = spec["sample"], spec["material"], spec["triaxial"]
    if sample.get("shape", "sphere") != "sphere":
        refuse(spec_path, f"sample.shape = {sample['shape']!r}")
    if sample.get("grading") or float(sample.get("fine_mass_fraction", 0)) > 0:
        refuse(spec_path, "a grading or a binary mixture")
    if material.get("law", "linear") != "linear":
        refuse(spec_path, f"material.law = {material['law']!r}")
    if float(material.get("rolling_friction", 0)) > 0 and float(material.get("rolling_stiffness", 0)) > 0:
        refuse(spec_path, "rolling resistance")
    if float(spec.get("fouling", {}).get("vci", 0)) > 0 or "bonds" in spec:
        refuse(spec_path, "fouling or [bonds]")

    n = int(sample["particles"])
    d = float(sample["diameter_m"])
    spread = float(sample.get("diameter_spread", 0))
    rho = float(sample["density_kg_m3"])
    solid_fraction = float(sample.get("initial_solid_fraction", 0.3))
    height_ratio = float(sample.get("height_ratio", 1.0))
    young = float(material["young_pa"])
    ratio = float(material.get("stiffness_ratio", 0.25))
    mu_shear = math.tan(math.radians(float(material["friction_deg"])))
    mu_compact = math.tan(math.radians(float(tri.get("compaction_friction_deg", material["friction_deg"]))))
    damping = float(material.get("damping", 0.2))
    sigma3 = float(tri["confining_pa"])
    rate = float(tri["strain_rate_per_s"])
    reference = int(tri.get("rate_reference_particles", 0))
    if reference > 0:
        rate *= (reference / n) ** (1.0 / 3.0)  # as demcal: the rate given is the rate at that many spheres
    final = float(tri["final_axial_strain"])
    criterion = float(tri.get("stability_criterion", 0.001))
    tolerance = float(tri.get("stress_tolerance", 0.01))
    check_every = int(tri.get("check_interval_steps", 200))
    row_step = float(tri.get("curve_strain_step", 0.0025))
    dt_factor = float(spec.get("numerics", {}).get("timestep_factor", 0.5))

    kn = young * d / 2
    kt = ratio * kn
    m_min = rho * math.pi / 6 * (d * (1 - spread)) ** 3
    dt = dt_factor * 0.5 * math.sqrt(m_min / kn)  # half the contact's oscillation time scale, times the factor
    # Normal viscous damping at the ratio demcal's local damping has (a stand-in, not the same law).
    gamma_n = 2 * damping * math.sqrt(kn / (0.5 * m_min))
    side = (n * math.pi / 6 * d ** 3 * (1 + spread ** 2) / solid_fraction / height_ratio) ** (1.0 / 3.0)
    height = height_ratio * side
    placed = cloud(n, d, spread, side, height, random.Random(seed))
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "cloud.data"), "w") as f:
        f.write(f"demcal cloud, seed {seed}\n\n{n} atoms\n1 atom types\n\n")
        f.write(f"0 {side!r} xlo xhi\n0 {side!r} ylo yhi\n0 {height!r} zlo zhi\n\nAtoms # sphere\n\n")
        for i, (p, di) in enumerate(placed):
            f.write(f"{i + 1} 1 {di!r} {rho!r} {p[0]!r} {p[1]!r} {p[2]!r}\n")
    # Berendsen's box rate is (P_target - P) / (3 Pdamp M) per unit time: M is set so that the
    # empty cloud shrinks at 0.5 / s, then the rate falls as the packing takes the load.
    pdamp = 1000 * dt
    modulus = sigma3 / (3 * pdamp * 0.5)
    shear_steps = int(math.ceil(-math.log(1 - final) / rate / dt))
    row_steps = max(1, int(round(row_step / rate / dt)))
    deck = f"""# demcal's triaxial test in LAMMPS (simulators/lammps/triaxial.py), seed {seed}
units si
atom_style sphere
atom_modify map array
boundary p p p
comm_modify vel yes
read_data cloud.data
neighbor {0.2 * d!r} bin
neigh_modify delay 0 every 1 check yes
pair_style gran/hooke/history {kn!r} {kt!r} {gamma_n!r} NULL {mu_compact!r} 0
pair_coeff * *
timestep {dt!r}
fix integrate all nve/sphere
compute vp all pressure NULL virial
compute pl all pair/local force
compute fcontact all reduce ave c_pl
variable fnet atom sqrt(fx*fx+fy*fy+fz*fz)
compute fnet all reduce ave v_fnet
variable unbalanced equal c_fnet/(c_fcontact+1e-300)
variable perr equal abs(c_vp-{sigma3!r})/{sigma3!r}
thermo_style custom step vol c_vp c_vp[1] c_vp[2] c_vp[3] v_unbalanced
thermo 10000
fix servo all press/berendsen iso {sigma3!r} {sigma3!r} {pdamp!r} modulus {modulus!r} dilate all
fix_modify servo press vp
variable k loop 25000
label compact
run {check_every} post no
if "${{perr}} < {tolerance!r} && ${{unbalanced}} < {criterion!r}" then "jump SELF compacted"
next k
jump SELF compact
print "demcal: isotropic compression did not converge"
quit 3
label compacted
variable csteps equal step
print "demcal compressed: steps ${{csteps}} vol $(vol:%.17g)"
unfix servo
pair_style gran/hooke/history {kn!r} {kt!r} {gamma_n!r} NULL {mu_shear!r} 0
variable lz0 equal $(lz:%.17g)
variable v0 equal $(vol:%.17g)
variable ez equal (v_lz0-lz)/v_lz0
variable ev equal (v_v0-vol)/v_v0
fix lateral all press/berendsen x {sigma3!r} {sigma3!r} {pdamp!r} y {sigma3!r} {sigma3!r} {pdamp!r} couple xy modulus {modulus!r} dilate all
fix_modify lateral press vp
fix axial all deform 1 z trate {-rate!r} remap x
variable pzz equal c_vp[3]
variable pxx equal c_vp[1]
variable pyy equal c_vp[2]
variable vnow equal vol
reset_timestep 0
run 0 post no
print "${{ez}} ${{ev}} ${{pzz}} ${{pxx}} ${{pyy}} ${{vnow}}" file rows.txt screen no
fix rows all print {row_steps} "${{ez}} ${{ev}} ${{pzz}} ${{pxx}} ${{pyy}} ${{vnow}}" append rows.txt screen no
run {shear_steps}
print "${{ez}} ${{ev}} ${{pzz}} ${{pxx}} ${{pyy}} ${{vnow}}" append rows.txt screen no
print "demcal sheared: steps {shear_steps}"
"""
    with open(os.path.join(out, "in.triaxial"), "w") as f:
        f.write(deck)
    run = subprocess.run([lmp, "-in", "in.triaxial", "-log", "log.lammps", "-screen", "none"], cwd=out,
                         capture_output=True, text=True)
    log = open(os.path.join(out, "log.lammps")).read() if os.path.exists(os.path.join(out, "log.lammps")) else ""
    if run.returncode != 0 or "demcal sheared" not in log:
        tail = "\n".join((log or run.stdout + run.stderr).splitlines()[-5:])
        raise SystemExit(f"lmp failed (exit {run.returncode}): {tail}")
    m = re.search(r"demcal compressed: steps (\d+) vol (\S+)", log)
    compression_steps, vol0 = int(m.group(1)), float(m.group(2))
    vsolid = sum(math.pi / 6 * di ** 3 for _, di in placed)
    rows = ["axial_strain,volumetric_strain,sigma1_pa,sigma3_pa,q_pa,p_pa,void_ratio"]
    last = -1.0
    with open(os.path.join(out, "rows.txt")) as f:
        for line in f:
            if line.startswith("#") or not line.strip():
                continue
            ez, ev, pzz, pxx, pyy, vol = (float(x) for x in line.split())
            if ez <= last:
                continue  # fix print's first row repeats the start
            last = ez
            s3 = 0.5 * (pxx + pyy)
            rows.append(",".join(repr(x) for x in (ez, ev, pzz, s3, pzz - s3, (pzz + 2 * s3) / 3, vol / vsolid - 1)))
    rows[1] = "0.0,0.0," + rows[1].split(",", 2)[2]  # the start of shearing, exactly
    with open(os.path.join(out, "curve.csv"), "w") as f:
        f.write("\n".join(rows) + "\n")
    with open(os.path.join(out, "summary.json"), "w") as f:
        json.dump({"engine": version(lmp), "particles": n, "seed": seed, "e0": vol0 / vsolid - 1, "dt_s": dt,
                   "compression_steps": compression_steps, "shear_steps": shear_steps}, f, indent=2)


if __name__ == "__main__":
    main()
