# Pairs of spheres of two materials in YADE: what its Ip2 functors make of them, for demcal's
# two-material contacts (engine/model.hpp ExtraMaterial) to be checked against.
#
# Usage: yade -j1 -n -x bench/yade/two_materials.py OUT.csv
# For each case, two fixed spheres (material 1 at the origin, material 2 along +x at the given
# overlap) are stepped once with FrictMat + FrictPhys + CundallStrack (law "linear": FrictMat's
# "poisson" is ks/kn) or FrictMat + MindlinPhys + Mindlin (law "hertz_mindlin": Poisson's ratio),
# and the interaction's kn, ks, tan(phi) and normal force are written with 17 digits. The ctest
# Materials.PairsMatchYadesIp2Functors reads the file (experiments/jimenez/reference/).
import math, sys

out_path = sys.argv[1]
# law, E1, v1, phi1 (deg), R1, E2, v2, phi2, R2, overlap (SI units)
cases = [
    ('linear', 15e6, 0.25, 30.0, 0.05, 3e6, 0.5, 10.0, 0.01, 1e-4),
    ('linear', 5e7, 0.3, 35.0, 0.02, 5e7, 0.3, 20.0, 0.02, 2e-5),
    ('linear', 1e8, 0.25, 25.0, 0.03, 1e6, 1.0, 40.0, 0.003, 1e-5),
    ('linear', 15e6, 0.25, 30.0, 0.0175, 15e6, 0.25, 30.0, 0.00175, 1e-6),
    ('hertz_mindlin', 1e9, 0.2, 30.0, 0.05, 1e8, 0.35, 10.0, 0.01, 1e-4),
    ('hertz_mindlin', 7e10, 0.25, 30.0, 0.02, 7e9, 0.3, 20.0, 0.002, 1e-6),
    ('hertz_mindlin', 5e8, 0.3, 20.0, 0.01, 5e8, 0.3, 30.0, 0.01, 1e-5),
    ('hertz_mindlin', 2e7, 0.45, 15.0, 0.004, 3e9, 0.1, 35.0, 0.04, 3e-6),
]

rows = []
for law, e1, v1, f1, r1, e2, v2, f2, r2, overlap in cases:
    O.reset()
    m1 = O.materials.append(FrictMat(young=e1, poisson=v1, frictionAngle=math.radians(f1), density=2600))
    m2 = O.materials.append(FrictMat(young=e2, poisson=v2, frictionAngle=math.radians(f2), density=2600))
    O.bodies.append(sphere((0, 0, 0), r1, material=m1, fixed=True))
    O.bodies.append(sphere((r1 + r2 - overlap, 0, 0), r2, material=m2, fixed=True))
    if law == 'linear':
        ip2, law2 = Ip2_FrictMat_FrictMat_FrictPhys(), Law2_ScGeom_FrictPhys_CundallStrack()
    else:
        ip2, law2 = Ip2_FrictMat_FrictMat_MindlinPhys(), Law2_ScGeom_MindlinPhys_Mindlin()
    O.engines = [ForceResetter(), InsertionSortCollider([Bo1_Sphere_Aabb()]),
                 InteractionLoop([Ig2_Sphere_Sphere_ScGeom()], [ip2], [law2]), NewtonIntegrator(damping=0)]
    O.dt = 1e-9
    O.step()
    i = O.interactions[0, 1]
    d = i.geom.penetrationDepth
    if abs(d - overlap) > 1e-12 * r1:
        raise SystemExit(f'case {law} {e1} {e2}: YADE overlap {d} is not {overlap}')
    fn = i.phys.normalForce.norm()
    rows.append([law, e1, v1, f1, r1, e2, v2, f2, r2, d, i.phys.kn, i.phys.ks, i.phys.tangensOfFrictionAngle, fn])

with open(out_path, 'w') as f:
    f.write('law,e1_pa,v1,phi1_deg,r1_m,e2_pa,v2,phi2_deg,r2_m,overlap_m,kn_n_m,ks_n_m,tan_phi,fn_n\n')
    f.write('# written by: yade -j1 -n -x bench/yade/two_materials.py ' + out_path + '\n')
    for r in rows:
        f.write(r[0] + ',' + ','.join(repr(float(x)) for x in r[1:]) + '\n')
print(f'{len(rows)} cases written to {out_path}')
