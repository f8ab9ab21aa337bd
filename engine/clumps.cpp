// Clump samples: spheres of a cloud replaced by randomly oriented clumps of equal volume.
#include <cmath>

#include "engine.hpp"

namespace demcal {

namespace {
constexpr double kPi = 3.14159265358979323846;
}  // namespace

State make_clump_state(const Model& model, const Cloud& cloud, const ClumpTemplate& shape,
                       const ClumpMassProperties& props, Rng& orientation_rng) {
  const size_t bodies = cloud.radius_m.size(), per = shape.radius_m.size();
  // Member offsets from the template's centroid, in its principal frame (the clump's body frame).
  std::vector<Vec3> offset(per);
  for (size_t m = 0; m < per; ++m) {
    const Vec3 d = shape.centre_m[m] - props.centroid_m;
    offset[m] = {dot(d, props.principal_axes[0]), dot(d, props.principal_axes[1]), dot(d, props.principal_axes[2])};
  }
  State s;
  Clumps& c = s.clumps;
  c.member_start.push_back(0);
  for (size_t k = 0; k < bodies; ++k) {
    const double r = cloud.radius_m[k];
    const double volume = 4.0 / 3.0 * kPi * r * r * r;
    const double scale = std::cbrt(volume / props.volume_m3);
    const double mass = model.density_kg_m3 * volume;
    RigidRotation rot;
    rot.orientation = random_orientation(orientation_rng);
    const double i5 = model.density_kg_m3 * std::pow(scale, 5);
    rot.inertia = {i5 * props.principal_inertia_m5[0], i5 * props.principal_inertia_m5[1], i5 * props.principal_inertia_m5[2]};
    c.position_m.push_back(cloud.centre_m[k]);
    c.velocity_m_s.push_back({});
    c.rotation.push_back(rot);
    c.inv_mass.push_back(1.0 / mass);
    for (size_t m = 0; m < per; ++m) {
      const double rm = scale * shape.radius_m[m];
      const Vec3 body = scale * offset[m];
      const double vm = 4.0 / 3.0 * kPi * rm * rm * rm, mm = model.density_kg_m3 * vm;
      c.member.push_back(static_cast<uint32_t>(s.radius_m.size()));
      c.member_offset_body.push_back(body);
      s.clump_of.push_back(static_cast<int32_t>(k));
      s.radius_m.push_back(rm);
      s.inv_mass.push_back(1.0 / mm);  // unused while the sphere is a member: the clump carries the mass
      s.inv_inertia.push_back(1.0 / (0.4 * mm * rm * rm));
      s.position_m.push_back(cloud.centre_m[k] + to_world(rot.orientation, body));
    }
    c.member_start.push_back(static_cast<uint32_t>(c.member.size()));
    s.solid_volume_m3 += volume;  // the union's, by construction of the scale
  }
  const size_t n = s.radius_m.size();
  s.velocity_m_s.assign(n, Vec3{});
  s.angular_velocity.assign(n, Vec3{});
  s.force_n.assign(n, Vec3{});
  s.torque_nm.assign(n, Vec3{});
  for (int w = 0; w < 6; ++w) {
    s.walls.position_m[w] = (w % 2 == 0) ? 0.0 : cloud.side_m;
    s.walls.mode[w] = WallMode::fixed;
  }
  build_neighbors(model, s);
  return s;
}

}  // namespace demcal
