# The demcal triaxial test in YADE, read from the same demcal spec file, so that both engines run
# the same test: loose makeCloud at the spec's solid fraction, six zero-thickness aabbWalls,
# FrictMat / FrictPhys / CundallStrack (or MindlinPhys / Mindlin for material.law = "hertz_mindlin"),
# NewtonIntegrator damping, dt = factor x PWaveTimeStep (x RayleighWaveTimeStep for Hertz-Mindlin),
# TriaxialStressController (the spec's servo values, YADE's defaults otherwise), isotropic
# compression until every wall is within tolerance of sigma3 and unbalancedForce() is below the
# criterion (checked every check_interval_steps), then friction switched and the axial walls
# driven at the true strain rate (goal2 = -rate) with the lateral walls servo-held at sigma3.
#
# Usage: yade -j1 -n -x simulators/yade/triaxial.py SPEC SEED OUTDIR [section.key=value ...]
# Writes OUTDIR/curve.csv (demcal's columns) and OUTDIR/summary.json (e0, steps, timings).
# YADE's y axis is the axial direction here (TSC convention); demcal uses z. Only spheres of one
# size fraction are supported (the Jimenez spec), which is what the comparison needs; sample.shape =
# "clump" uses YADE's replaceByClumps with the demcal template.
import json, math, os, sys, time

spec_path, seed, out_dir = sys.argv[1], int(sys.argv[2]), sys.argv[3]
sys.path.insert(0, os.path.dirname(os.path.abspath(sys.argv[0])))  # under yade -x, __file__ is yade itself
from demcal_spec import load  # noqa: E402
# packing_out=PATH writes the packing after compression; packing_in=PATH shears a packing written so
# (or by bench/packing_swap.cpp) instead of making one: demcal's axes, positions and radii only.
# cloud_out=PATH writes the loose cloud before compression; cloud_in=PATH compresses such a cloud
# (or demcal's, bench/packing_swap.cpp) instead of makeCloud's.
swap_keys = ('packing_out=', 'packing_in=', 'cloud_out=', 'cloud_in=')
extra = dict(a.split('=', 1) for a in sys.argv[4:] if a.startswith(swap_keys))
spec, get = load(spec_path, [a for a in sys.argv[4:] if not a.startswith(swap_keys)])
if float(spec.get('fouling', {}).get('vci', 0.0)) > 0:
    raise SystemExit(f'{spec_path}: fouling.vci > 0: fines insertion is not in this script')
if 'bonds' in spec:
    raise SystemExit(f'{spec_path}: [bonds]: asperity bonds are not in this script')
if spec.get('sample', {}).get('grading'):
    raise SystemExit(f'{spec_path}: sample.grading is not supported by this script (diameter_m +- diameter_spread only)')

n = int(get('sample', 'particles'))
d = float(get('sample', 'diameter_m'))
spread = float(get('sample', 'diameter_spread', 0.0))
rho = float(get('sample', 'density_kg_m3'))
solid_fraction = float(get('sample', 'initial_solid_fraction', 0.3))
if float(get('sample', 'fine_mass_fraction', 0.0)) > 0:
    raise SystemExit('simulators/yade/triaxial.py: binary mixtures are not supported by this script')
shape = get('sample', 'shape', 'sphere')
clump_rows = []
if shape == 'clump':
    # The demcal template (a CSV beside the spec, or a name in experiments/shapes/), read here the same way.
    name = get('sample', 'clump_template')
    here = os.path.dirname(os.path.abspath(sys.argv[0]))  # under yade -x, __file__ is yade itself
    candidates = [os.path.join(os.path.dirname(os.path.abspath(spec_path)), name), name,
                  os.path.join(here, '..', '..', 'experiments', 'shapes', name + '.csv')]
    path = next((c for c in candidates if os.path.isfile(c)), None)
    if path is None:
        raise SystemExit(f'{spec_path}: clump template {name} not found')
    with open(path) as f:
        lines = [l for l in f if l.strip() and not l.lstrip().startswith('#')]
    header = [h.strip() for h in lines[0].split(',')]
    for l in lines[1:]:
        row = dict(zip(header, (float(c) for c in l.split(','))))
        clump_rows.append(((row['x_m'], row['y_m'], row['z_m']), row['radius_m']))
young = float(get('material', 'young_pa'))
law = get('material', 'law', 'linear')
if law not in ('linear', 'hertz_mindlin'):
    raise SystemExit(f'{spec_path}: material.law {law!r}: this script knows linear and hertz_mindlin')
mindlin = law == 'hertz_mindlin'
# FrictMat's "poisson" is ks/kn for the linear law and Poisson's ratio for MindlinPhys.
ratio = float(get('material', 'poisson_ratio', 0.25)) if mindlin else float(get('material', 'stiffness_ratio', 0.25))
phi_shr = float(get('material', 'friction_deg'))
damping = float(get('material', 'damping', 0.2))
alpha_roll = float(get('material', 'rolling_stiffness', 0.0))
eta_roll = float(get('material', 'rolling_friction', 0.0))
sigma3 = float(get('triaxial', 'confining_pa'))
phi_iso = float(get('triaxial', 'compaction_friction_deg', phi_shr))
eta_iso = float(get('triaxial', 'compaction_rolling_friction', eta_roll))
# Rolling resistance, demcal's contact_rolling.hpp in its two conventions:
# - "relative" with the linear law: CohFrictMat without cohesion and the bending moment of
#   Law2_ScGeom6D_CohFrictPhys_CohesionMoment (kr = alphaKr ks R1 R2, |M| <= etaRoll Fn min R);
#   alphaKtw = 0: no twisting spring (YADE's default is 2, unbounded). Walls stay FrictMat: no
#   moment against them, as in demcal.
# - "yade_mindlin" with hertz_mindlin: Ip2_FrictMat_FrictMat_MindlinPhys(krot, ktwist=0, eta) and
#   Law2_ScGeom_MindlinPhys_Mindlin(includeMoment=True): kr = krot, |M| <= eta |Fn| (R1 + R2)/2, and
#   the walls' contacts carry it too (lever R), as demcal's convention does.
# YADE has no counterpart of the other two pairings (a relative spring for MindlinPhys, a constant
# one for CohFrictPhys), so they are refused.
convention = get('material', 'rolling_convention', 'relative')
krot = float(get('material', 'rolling_stiffness_nm_per_rad', 0.0))
if mindlin:
    if alpha_roll > 0 and (eta_roll > 0 or eta_iso > 0):
        raise SystemExit(f'{spec_path}: rolling_convention "relative" with hertz_mindlin has no YADE counterpart '
                         '(MindlinPhys krot is a constant): use rolling_convention = "yade_mindlin"')
    rolling = convention == 'yade_mindlin' and krot > 0 and (eta_roll > 0 or eta_iso > 0)
else:
    if convention == 'yade_mindlin' and krot > 0 and (eta_roll > 0 or eta_iso > 0):
        raise SystemExit(f'{spec_path}: rolling_convention "yade_mindlin" with the linear law has no YADE counterpart '
                         '(CohFrictPhys kr = alphaKr ks R1 R2): use rolling_convention = "relative"')
    rolling = alpha_roll > 0 and (eta_roll > 0 or eta_iso > 0)
rate = float(get('triaxial', 'strain_rate_per_s'))
# triaxial.rate_reference_particles N0: the rate given is the rate at N0 spheres, (N0/N)^(1/3) at N, as demcal.
rate_reference = int(get('triaxial', 'rate_reference_particles', 0))
if rate_reference > 0:
    rate *= (rate_reference / n) ** (1.0 / 3.0)
final_strain = float(get('triaxial', 'final_axial_strain'))
criterion = float(get('triaxial', 'stability_criterion', 0.001))
tolerance = float(get('triaxial', 'stress_tolerance', 0.01))
check_every = int(get('triaxial', 'check_interval_steps', 200))
row_step = float(get('triaxial', 'curve_strain_step', 0.0025))
max_vel = float(get('servo', 'max_wall_speed_m_s', 1.0))
stress_damping = float(get('servo', 'stress_damping', 0.25))
strain_damping = float(get('servo', 'strain_damping', 0.99))
stiffness_interval = int(get('servo', 'stiffness_update_interval', 10))
dt_factor = float(get('numerics', 'timestep_factor', 0.5))

from yade import pack, utils

r_mean = d / 2
# Expected solid volume of n radii uniform in r_mean (1 +- spread): E[r^3] = r_mean^3 (1 + spread^2).
# sample.height_ratio: a square prism height_ratio times as tall (along the axis) as wide, as demcal's cloud.
height_ratio = float(get('sample', 'height_ratio', 1.0))
side = (n * 4.0 / 3.0 * math.pi * r_mean ** 3 * (1 + spread ** 2) / solid_fraction / height_ratio) ** (1.0 / 3.0)
box = Vector3(side, height_ratio * side, side)  # YADE's axial direction is y
if rolling and not mindlin:
    O.materials.append(CohFrictMat(young=young, poisson=ratio, frictionAngle=math.radians(phi_iso), density=rho,
                                   alphaKr=alpha_roll, etaRoll=eta_iso, alphaKtw=0, momentRotationLaw=True, isCohesive=False,
                                   label='spheres'))
else:
    O.materials.append(FrictMat(young=young, poisson=ratio, frictionAngle=math.radians(phi_iso), density=rho, label='spheres'))
O.materials.append(FrictMat(young=young, poisson=ratio, frictionAngle=0, density=0, label='walls'))
def read_packing(path):
    # demcal's axes (axial z) to YADE's (axial y): (x, y, z) there is (x, z, y) here.
    with open(path) as f:
        head = f.readline().split()
        if head[:2] != ['#', 'walls'] or len(head) != 8:
            raise SystemExit(f"{path}: line 1: expected '# walls x0 x1 y0 y1 z0 z1'")
        w = [float(x) for x in head[2:]]
        f.readline()
        rows = [[float(x) for x in l.split(',')] for l in f if l.strip()]
    return (Vector3(w[0], w[4], w[2]), Vector3(w[1], w[5], w[3]),
            [(Vector3(x, z, y), r) for x, y, z, r in rows])

loaded = extra.get('packing_in', extra.get('cloud_in'))
if loaded:
    if shape != 'sphere':
        raise SystemExit('packing_in, cloud_in: spheres only')
    lo, hi, placed_spheres = read_packing(loaded)
    walls = aabbWalls([lo, hi], thickness=0, material='walls')
    wall_ids = O.bodies.append(walls)
    for c, r in placed_spheres:
        O.bodies.append(utils.sphere(c, r, material='spheres'))
    n = len(placed_spheres)
else:
    walls = aabbWalls([Vector3(0, 0, 0), box], thickness=0, material='walls')
    wall_ids = O.bodies.append(walls)
    sp = pack.SpherePack()
    placed = sp.makeCloud(Vector3(0, 0, 0), box, rMean=r_mean, rRelFuzz=spread, num=n, seed=seed)
    if placed != n:
        raise SystemExit(f'makeCloud placed {placed} of {n} spheres')
    sp.toSimulation(material='spheres')
if clump_rows:
    # YADE's own replacement: a randomly oriented clump of the sphere's volume, mass and inertia from a
    # voxel grid (discretization) so that overlaps count once, as demcal's union volume.
    r_ref = max(r for _, r in clump_rows)
    template = clumpTemplate(relRadii=[r / r_ref for _, r in clump_rows],
                             relPositions=[tuple(c / r_ref for c in p) for p, _ in clump_rows])
    O.bodies.replaceByClumps([template], [1.0], discretization=30)

triax = TriaxialStressController(
    maxMultiplier=1.0 + 2e4 / young, finalMaxMultiplier=1.0 + 2e3 / young, thickness=0, stressMask=7,
    internalCompaction=False, max_vel=max_vel, stressDamping=stress_damping, strainDamping=strain_damping,
    stiffnessUpdateInterval=stiffness_interval)
O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Box_Aabb()]),
    # Hertz-Mindlin: MindlinPhys without viscous damping or adhesion, demcal's contact_hertz_mindlin.hpp.
    # YADE's moment has no limit when eta is 0 (maxBendPl = 0 means elastic), where demcal's limit is
    # then 0: a phase without a rolling limit gets krot = 0 instead.
    InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Box_Sphere_ScGeom()],
                    [Ip2_FrictMat_FrictMat_MindlinPhys(krot=krot if rolling and eta_iso > 0 else 0.0, ktwist=0.0,
                                                       eta=eta_iso, label='mindlin_ip2')],
                    [Law2_ScGeom_MindlinPhys_Mindlin(includeMoment=rolling)]) if mindlin else
    InteractionLoop([Ig2_Sphere_Sphere_ScGeom6D(), Ig2_Box_Sphere_ScGeom6D()] if rolling else
                    [Ig2_Sphere_Sphere_ScGeom(), Ig2_Box_Sphere_ScGeom()],
                    [Ip2_CohFrictMat_CohFrictMat_CohFrictPhys(), Ip2_FrictMat_FrictMat_FrictPhys()] if rolling else
                    [Ip2_FrictMat_FrictMat_FrictPhys()],
                    [Law2_ScGeom6D_CohFrictPhys_CohesionMoment(useIncrementalForm=True, always_use_moment_law=True),
                     Law2_ScGeom_FrictPhys_CundallStrack()] if rolling else [Law2_ScGeom_FrictPhys_CundallStrack()]),
    triax,
    NewtonIntegrator(damping=damping),
]
# demcal's timestep_factor multiplies the law's estimate: PWaveTimeStep, or for Hertz-Mindlin the
# Rayleigh time step (YADE's RayleighWaveTimeStep: pi R sqrt(rho/G) / (0.1631 nu + 0.8766)).
O.dt = dt_factor * (utils.RayleighWaveTimeStep() if mindlin else utils.PWaveTimeStep())
triax.goal1 = triax.goal2 = triax.goal3 = -sigma3

# Wall ids from aabbWalls: x-, x+, y-, y+, z-, z+ (TSC's defaults: left 0, right 1, bottom 2, top 3,
# back 4, front 5).
def lengths():
    p = [O.bodies[i].state.pos for i in wall_ids]
    return p[1][0] - p[0][0], p[3][1] - p[2][1], p[5][2] - p[4][2]

def wall_stress(i):
    lx, ly, lz = lengths()
    axis = i // 2
    area = [ly * lz, lx * lz, lx * ly][axis]
    return abs(O.forces.f(wall_ids[i])[axis]) / area

# Solid volume: standalone spheres, and clumps by their mass (their union volume).
solid = sum(4.0 / 3.0 * math.pi * b.shape.radius ** 3 for b in O.bodies if isinstance(b.shape, Sphere) and b.isStandalone)
solid += sum(b.state.mass / rho for b in O.bodies if b.isClump)

def void_ratio():
    lx, ly, lz = lengths()
    return (lx * ly * lz - solid) / solid

def sphere_contacts():
    # The real sphere-sphere interactions (wall contacts are not counted, as in demcal).
    return [i for i in O.interactions if i.isReal and i.id1 not in wall_ids and i.id2 not in wall_ids]

def coordination():
    # 2 x sphere-sphere contacts / N, as demcal's curve.csv.
    return 2.0 * len(sphere_contacts()) / n

def write_packing(path):
    # The walls and spheres in demcal's axes, as read_packing reads them.
    with open(path, 'w') as f:
        p = [O.bodies[i].state.pos for i in wall_ids]
        f.write('# walls ' + ' '.join(repr(float(x)) for x in
                                      (p[0][0], p[1][0], p[4][2], p[5][2], p[2][1], p[3][1])) + '\n')
        f.write('x_m,y_m,z_m,radius_m\n')
        for b in O.bodies:
            if isinstance(b.shape, Sphere):
                f.write(','.join(repr(float(x)) for x in (b.state.pos[0], b.state.pos[2], b.state.pos[1], b.shape.radius)) + '\n')

if 'cloud_out' in extra:
    write_packing(extra['cloud_out'])
t0 = time.time()
while 'packing_in' not in extra:
    O.run(check_every, True)
    unbalanced = utils.unbalancedForce()
    if all(abs(wall_stress(k) - sigma3) <= tolerance * sigma3 for k in range(6)) and unbalanced < criterion:
        break
    if O.iter > 5_000_000:
        raise SystemExit('isotropic compression did not converge')
compression_steps = O.iter
compression_seconds = time.time() - t0
e0 = void_ratio()
if 'packing_out' in extra:
    write_packing(extra['packing_out'])

utils.setContactFriction(math.radians(phi_shr))
O.materials[0].frictionAngle = math.radians(phi_shr)
if rolling and mindlin:
    # The limit switches like friction: the functor's eta and krot for new contacts, maxBendPl and kr
    # for existing ones (lever (R1 + R2)/2 between spheres, R against a wall, as Ip2 sets it).
    kr_shear = krot if eta_roll > 0 else 0.0
    mindlin_ip2.eta, mindlin_ip2.krot = eta_roll, kr_shear
    def radius(b):
        return O.bodies[b].shape.radius if isinstance(O.bodies[b].shape, Sphere) else None
    for i in O.interactions:
        if i.isReal:
            radii = [r for r in (radius(i.id1), radius(i.id2)) if r is not None]
            i.phys.kr = kr_shear
            i.phys.maxBendPl = eta_roll * sum(radii) / len(radii)
            if kr_shear == 0:
                i.phys.momentBend = Vector3(0, 0, 0)
elif rolling:
    # The rolling limit switches like friction: the material for new contacts, maxRollPl for existing ones.
    O.materials[0].etaRoll = eta_roll
    for i in O.interactions:
        if i.isReal and isinstance(i.phys, CohFrictPhys):
            i.phys.maxRollPl = eta_roll * min(O.bodies[i.id1].shape.radius, O.bodies[i.id2].shape.radius)
def fabric():
    # <n n> over sphere-sphere contacts, as demcal's fabric.csv, in demcal's axes (axial z): YADE's
    # axial is y, so (x, y, z) here is (x, z, y) there.
    f = [[0.0] * 3 for _ in range(3)]
    contacts = sphere_contacts()
    for i in contacts:
        nv = i.geom.normal
        m = [nv[0], nv[2], nv[1]]
        for a in range(3):
            for b in range(3):
                f[a][b] += m[a] * m[b]
    return [[x / max(len(contacts), 1) for x in r] for r in f]

def ft_over_fn():
    # sum |f_t| / sum f_n over sphere-sphere contacts, as fabric.csv's ft_over_fn.
    contacts = sphere_contacts()
    ft = sum(i.phys.shearForce.norm() for i in contacts)
    fn = sum(i.phys.normalForce.norm() for i in contacts)
    return ft / fn if fn > 0 else 0.0

fabric0 = fabric()
ft_over_fn0 = ft_over_fn()
lx0, ly0, lz0 = lengths()
h0, v0 = ly0, lx0 * ly0 * lz0
compressed_height_ratio = ly0 / (0.5 * (lx0 + lz0))
triax.stressMask = 5
triax.goal1 = triax.goal3 = -sigma3
triax.goal2 = -rate

def row():
    lx, ly, lz = lengths()
    s1 = 0.5 * (wall_stress(2) + wall_stress(3))
    s3 = 0.25 * (wall_stress(0) + wall_stress(1) + wall_stress(4) + wall_stress(5))
    q = s1 - s3
    phi = math.degrees(math.asin(max(-1.0, min(1.0, q / (s1 + s3))))) if s1 + s3 > 0 else 0.0
    return [(h0 - ly) / h0, (v0 - lx * ly * lz) / v0, s1, s3, q, (s1 + 2 * s3) / 3, phi, void_ratio(),
            coordination(), utils.unbalancedForce()]

rows = [row()]
rows[0][0] = rows[0][1] = 0.0
t1 = time.time()
next_row = row_step
# Runs in chunks that end near the next row; the chunk length follows the current strain rate.
dt = O.dt
steps_per_row = max(1, int(row_step / rate / dt))
while True:
    O.run(max(1, min(200, steps_per_row // 4)), True)
    strain = (h0 - lengths()[1]) / h0
    if strain >= next_row or strain >= final_strain:
        rows.append(row())
        while next_row <= strain:
            next_row += row_step
        if strain >= final_strain:
            break
shear_seconds = time.time() - t1
shear_steps = O.iter - compression_steps

os.makedirs(out_dir, exist_ok=True)
cols = ['axial_strain', 'volumetric_strain', 'sigma1_pa', 'sigma3_pa', 'q_pa', 'p_pa', 'phi_mob_deg',
        'void_ratio', 'coordination', 'unbalanced_ratio']
with open(os.path.join(out_dir, 'curve.csv'), 'w') as f:
    f.write(','.join(cols) + '\n')
    for r in rows:
        f.write(','.join(repr(float(x)) for x in r) + '\n')
with open(os.path.join(out_dir, 'summary.json'), 'w') as f:
    json.dump({'engine': 'yade ' + version, 'particles': n, 'seed': seed, 'e0': e0, 'dt_s': O.dt,
               'height_ratio': height_ratio, 'compressed_height_ratio': compressed_height_ratio,
               'fabric_start_of_shear': fabric0, 'ft_over_fn_start_of_shear': ft_over_fn0,
               'compression_steps': compression_steps, 'shear_steps': shear_steps,
               'compression_seconds': compression_seconds, 'shear_seconds': shear_seconds,
               'shear_particle_steps_per_s': n * shear_steps / shear_seconds}, f, indent=2)
print(f'yade seed {seed}: e0 {e0:.4f}, height ratio {compressed_height_ratio:.4f} after compression, '
      f'{compression_steps} + {shear_steps} steps, '
      f'shear {n * shear_steps / shear_seconds:.3g} particle-steps/s')
