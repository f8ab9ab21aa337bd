# The demcal direct shear box (experiments/shear_box.hpp) in YADE, read from the same demcal spec,
# so that both engines run the same test:
# - a loose makeCloud in the box's footprint at the spec's solid fraction;
# - frictionless rigid boxes (Ig2_Box_Sphere_ScGeom): a floor, two y sides, the x sides and a top
#   plate; FrictMat / FrictPhys / CundallStrack, NewtonIntegrator damping, dt = factor x PWaveTimeStep;
# - consolidation: the top plate moved by demcal's servo (walls.cpp, YADE's TriaxialStressController
#   rule: translation (sigma A - F) / k capped at v_max dt, smoothed u <- 0.75 t + 0.8 u, with
#   v_max = 3 H / (3 L + W + H) max_wall_speed_m_s) at the compaction friction, until the plate is
#   within stress_tolerance of sigma_n and unbalancedForce() is below the criterion;
# - then each x side is replaced by its two halves split at half the sample's height (a full-height
#   side during consolidation: YADE would count a sphere over the joint of two abutting boxes twice,
#   which demcal resolves), friction switched, the upper halves moved at the shear speed.
# Rows: means over the steps since the previous row of the lower halves' x force / (L W) (the shear
# stress) and the upper halves' (the drive), the plate's stress; the plate's rise (dilation +).
#
# Usage: yade -j1 -n -x bench/yade/shear_box.py SPEC SEED OUTDIR [section.key=value ...]
# Writes OUTDIR/shear_curve.csv (demcal's first columns) and OUTDIR/summary.json. Spheres of one size
# fraction only.
import json, math, os, sys, time

spec_path, seed, out_dir = sys.argv[1], int(sys.argv[2]), sys.argv[3]
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(sys.argv[0])), '..', '..', 'simulators', 'yade'))  # demcal_spec; under yade -x, __file__ is yade itself
from demcal_spec import load  # noqa: E402
spec, get = load(spec_path, sys.argv[4:])
if spec.get('sample', {}).get('grading'):
    raise SystemExit(f'{spec_path}: sample.grading is not supported by this script (diameter_m +- diameter_spread only)')

n = int(get('sample', 'particles'))
d = float(get('sample', 'diameter_m'))
spread = float(get('sample', 'diameter_spread', 0.0))
rho = float(get('sample', 'density_kg_m3'))
solid_fraction = float(get('sample', 'initial_solid_fraction', 0.3))
if get('sample', 'shape', 'sphere') != 'sphere' or float(get('sample', 'fine_mass_fraction', 0.0)) > 0:
    raise SystemExit('bench/yade/shear_box.py: spheres of one size fraction only')
if get('material', 'law', 'linear') != 'linear':
    raise SystemExit('bench/yade/shear_box.py: material.law = "linear" only')
young = float(get('material', 'young_pa'))
ratio = float(get('material', 'stiffness_ratio', 0.25))
phi_shr = float(get('material', 'friction_deg'))
damping = float(get('material', 'damping', 0.2))
phi_iso = float(get('triaxial', 'compaction_friction_deg', phi_shr))
criterion = float(get('triaxial', 'stability_criterion', 0.001))
tolerance = float(get('triaxial', 'stress_tolerance', 0.01))
check_every = int(get('triaxial', 'check_interval_steps', 200))
max_vel = float(get('servo', 'max_wall_speed_m_s', 1.0))
stress_damping = float(get('servo', 'stress_damping', 0.25))
stiffness_interval = int(get('servo', 'stiffness_update_interval', 10))
dt_factor = float(get('numerics', 'timestep_factor', 0.5))
L = float(get('shear_box', 'length_m', 0.06))
W = float(get('shear_box', 'width_m', 0.06))
sigma_n = float(get('shear_box', 'normal_stress_pa', 25e3))
speed = float(get('shear_box', 'shear_speed_m_s', 0.01))
final_strain = float(get('shear_box', 'final_shear_strain', 0.10))
row_step = float(get('shear_box', 'curve_shear_strain_step', 0.0025))

from yade import pack, utils

r_mean = d / 2
# Expected solid volume of n radii uniform in r_mean (1 +- spread): E[r^3] = r_mean^3 (1 + spread^2).
solid_expected = n * 4.0 / 3.0 * math.pi * r_mean ** 3 * (1 + spread ** 2)
H = solid_expected / (L * W * solid_fraction)
O.materials.append(FrictMat(young=young, poisson=ratio, frictionAngle=math.radians(phi_iso), density=rho, label='spheres'))
O.materials.append(FrictMat(young=young, poisson=ratio, frictionAngle=0, density=0, label='walls'))
reach = 10 * H + L

def block(lo, hi):
    c = Vector3(*[(a + b) / 2 for a, b in zip(lo, hi)])
    e = Vector3(*[(b - a) / 2 for a, b in zip(lo, hi)])
    return O.bodies.append(utils.box(center=c, extents=e, fixed=True, material='walls', wire=True))

floor = block((-L, -W, -L), (2 * L, 2 * W, 0))
sides_y = [block((-L, -W, -reach), (2 * L, 0, reach)), block((-L, W, -reach), (2 * L, 2 * W, reach))]
plate = block((-L, -W, H), (2 * L, 2 * W, H + L))
sides_x = [block((-L, -W, -reach), (0, 2 * W, reach)), block((L, -W, -reach), (2 * L, 2 * W, reach))]
sp = pack.SpherePack()
placed = sp.makeCloud(Vector3(0, 0, 0), Vector3(L, W, H), rMean=r_mean, rRelFuzz=spread, num=n, seed=seed)
if placed != n:
    raise SystemExit(f'makeCloud placed {placed} of {n} spheres')
sphere_ids = sp.toSimulation(material='spheres')
solid = sum(4.0 / 3.0 * math.pi * O.bodies[i].shape.radius ** 3 for i in sphere_ids)

# The servo's state and the row sums, kept by the per-step runner.
servo = {'u': 0.0, 'k_used': 0.0, 'drive': 0.0, 'reaction': 0.0, 'normal': 0.0, 'steps': 0}
halves = []  # lower back, lower front, upper back, upper front, once split

def plate_stiffness():
    return sum(i.phys.kn for i in O.interactions.withBody(plate) if i.isReal)

def plate_height():
    return O.bodies[plate].state.pos[2] - O.bodies[plate].shape.extents[2]

def step_servo():
    k = O.iter
    if k % stiffness_interval == 0 or k < 100:
        servo['k_used'] = plate_stiffness()
    force = abs(O.forces.f(plate)[2])
    h = plate_height()
    v_max = 3 * h / (3 * L + W + h) * max_vel
    t = sigma_n * L * W - force
    if t != 0:
        if servo['k_used'] != 0:
            t = math.copysign(min(abs(t / servo['k_used']), v_max * O.dt), t / servo['k_used'])
        else:
            t = math.copysign(v_max * O.dt, t)
    servo['u'] = (1 - stress_damping) * t + 0.8 * servo['u']
    O.bodies[plate].state.pos -= Vector3(0, 0, servo['u'])
    if halves:
        servo['reaction'] += O.forces.f(halves[0])[0] + O.forces.f(halves[1])[0]
        servo['drive'] -= O.forces.f(halves[2])[0] + O.forces.f(halves[3])[0]
        servo['normal'] += force / (L * W)
        servo['steps'] += 1

O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Box_Aabb()]),
    InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Box_Sphere_ScGeom()], [Ip2_FrictMat_FrictMat_FrictPhys()],
                    [Law2_ScGeom_FrictPhys_CundallStrack()]),
    PyRunner(iterPeriod=1, command='step_servo()'),
    NewtonIntegrator(damping=damping),
]
O.dt = dt_factor * utils.PWaveTimeStep()

t0 = time.time()
while True:
    O.run(check_every, True)
    stress = abs(O.forces.f(plate)[2]) / (L * W)
    if abs(stress - sigma_n) <= tolerance * sigma_n and utils.unbalancedForce() < criterion:
        break
    if O.iter > 5_000_000:
        raise SystemExit('consolidation did not converge')
consolidation_steps = O.iter
h0 = plate_height()
e0 = (L * W * h0 - solid) / solid
split = 0.5 * h0
for b in sides_x:
    O.bodies.erase(b)
halves += [block((-L, -W, -reach), (0, 2 * W, split)), block((L, -W, -reach), (2 * L, 2 * W, split)),
           block((-L, -W, split), (0, 2 * W, reach)), block((L, -W, split), (2 * L, 2 * W, reach))]
utils.setContactFriction(math.radians(phi_shr))
O.materials[0].frictionAngle = math.radians(phi_shr)
for b in halves[2:]:
    O.bodies[b].state.vel = Vector3(speed, 0, 0)
x0 = O.bodies[halves[2]].state.pos[0]

def coordination():
    c = sum(1 for i in O.interactions if i.isReal and i.id1 in sphere_set and i.id2 in sphere_set)
    return 2.0 * c / n

sphere_set = set(sphere_ids)
rows = []

def emit(dx):
    s = max(1, servo['steps'])
    tau, drive, normal = servo['reaction'] / s / (L * W), servo['drive'] / s / (L * W), servo['normal'] / s
    rows.append([dx, dx / L, tau, servo['reaction'] / s / (W * (L - dx)), drive, normal, plate_height() - h0,
                 tau / normal if normal else 0.0, math.degrees(math.atan(tau / normal)) if normal else 0.0,
                 coordination(), utils.unbalancedForce()])
    servo['reaction'] = servo['drive'] = servo['normal'] = 0.0
    servo['steps'] = 0

O.run(1, True)  # the first row: one step of forces at zero displacement
emit(0.0)
t1 = time.time()
next_row = row_step * L
steps_per_row = max(1, int(row_step * L / speed / O.dt))
while True:
    O.run(max(1, min(200, steps_per_row // 4)), True)
    dx = O.bodies[halves[2]].state.pos[0] - x0
    if dx >= next_row or dx >= final_strain * L:
        emit(dx)
        while next_row <= dx:
            next_row += row_step * L
        if dx >= final_strain * L:
            break
shear_seconds = time.time() - t1
shear_steps = O.iter - consolidation_steps

os.makedirs(out_dir, exist_ok=True)
cols = ['shear_displacement_m', 'shear_strain', 'shear_stress_pa', 'shear_stress_corrected_pa', 'drive_shear_stress_pa',
        'normal_stress_pa', 'vertical_displacement_m', 'stress_ratio', 'phi_mob_deg', 'coordination', 'unbalanced_ratio']
with open(os.path.join(out_dir, 'shear_curve.csv'), 'w') as f:
    f.write(','.join(cols) + '\n')
    for r in rows:
        f.write(','.join(repr(float(x)) for x in r) + '\n')
with open(os.path.join(out_dir, 'summary.json'), 'w') as f:
    json.dump({'engine': 'yade ' + version, 'grains': n, 'seed': seed, 'e0': e0, 'height_m': h0, 'dt_s': O.dt,
               'consolidation_steps': consolidation_steps, 'shear_steps': shear_steps, 'shear_seconds': shear_seconds,
               'shear_particle_steps_per_s': n * shear_steps / shear_seconds}, f, indent=2)
print(f'yade seed {seed}: e0 {e0:.4f}, height {h0:.4g} m, {consolidation_steps} + {shear_steps} steps, '
      f'shear {n * shear_steps / shear_seconds:.3g} particle-steps/s')
