#!/usr/bin/env bash
# Ngo's full-size triaxial cell: experiments/ngo/ballast_triaxial.toml at 2,600 library grains (about
# 86,000 spheres) in a square prism of the 300 x 600 mm cylinder's volume and aspect, sheared to the
# paper's 28 % axial strain at 30 kPa, on 2 engine threads; then the figures docs/validation/ngo.md
# tables for it (from summary.json and curve.csv).
# Usage: bench/ngo/full_size.sh OUT [VCI [SEED]]   (VCI 0 by default: fresh ballast; 0.5: about 160,000 fines)
# About 55 min on 2 cores for VCI 0; DEMCAL=path runs another binary.
set -euo pipefail
cd "$(dirname "$0")/../.."
out="${1:?usage: bench/ngo/full_size.sh OUT [VCI [SEED]]}"
vci="${2:-0}"
seed="${3:-1}"
if [ ! -f "$out/summary.json" ]; then
  "${DEMCAL:-./build/demcal}" run experiments/ngo/ballast_triaxial.toml --seed "$seed" --set sample.particles=2600 \
    --set triaxial.final_axial_strain=0.28 --set sample.height_ratio=2 --set servo.max_wall_speed_m_s=0.1 \
    --set fouling.vci="$vci" --threads-per-run 2 --out "$out"
fi
/usr/bin/python3 - "$out" <<'EOF'
import csv, json, sys
out = sys.argv[1]
s = json.load(open(f"{out}/summary.json"))
rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(open(f"{out}/curve.csv"))]
at = lambda e: min(rows, key=lambda r: abs(r["axial_strain"] - e))
peak = max(rows, key=lambda r: r["phi_mob_deg"])
print(f"grains {s['particles']}, spheres {s['spheres']}, fines {s['fines'] or 0}, status {s['status']}, warnings {len(s['warnings'])}")
print(f"e0 {s['e0']:.4f}; phi'_p {peak['phi_mob_deg']:.1f} deg at eps_a {peak['axial_strain']:.3f}; E50 {s['E50_pa'] / 1e6:.2f} MPa")
for e in (0.2, rows[-1]["axial_strain"]):
    r = at(e)
    print(f"at eps_a {r['axial_strain']:.3f}: eps_v {r['volumetric_strain']:.4f}, q {r['q_pa'] / 1e3:.1f} kPa, p' {r['p_pa'] / 1e3:.1f} kPa, "
          f"phi_mob {r['phi_mob_deg']:.1f} deg")
print(f"inertial number {s['inertial_number']:.2e}; steps {s['steps']} ({s['compression_steps']} compression, {s['shear_steps']} shearing), "
      f"dt {s['dt_s']:.3g} s; wall {s['wall_seconds']:.0f} s; shear phase {s['shear_sphere_steps_per_s']:.3g} sphere-steps/s")
EOF
