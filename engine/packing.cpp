// Size distributions, the loose random cloud, and the initial State (spheres, or clumps that replace them).
#include <algorithm>
#include <cmath>
#include <numeric>
#include <utility>

#include "engine.hpp"
#include "vec3.hpp"

namespace demcal {

namespace {

// E[D^3] for D uniform in D0 (1 +- s): D0^3 (1 + s^2), the odd moments of U(-1,1) vanishing.
double mean_cube(double d, double s) { return d * d * d * (1.0 + s * s); }
}  // namespace

size_t fine_count(const SizeDistribution& dist, size_t n) {
  if (dist.fine_mass_fraction <= 0.0) return 0;
  const double f = dist.fine_mass_fraction;
  if (f >= 1.0) return n;  // the fine grains alone (Kumara's 100 % sand)
  // N_f / N_c = f / (1 - f) * E[Dc^3] / E[Df^3]: equal density, mass proportional to volume.
  const double ratio = f / (1.0 - f) * mean_cube(dist.diameter_m, dist.spread) /
                       mean_cube(dist.fine_diameter_m, dist.fine_spread);
  const double nf = static_cast<double>(n) * ratio / (1.0 + ratio);
  return static_cast<size_t>(std::llround(nf));
}

namespace {
std::vector<double> radii_of_grading(const std::vector<std::pair<double, double>>& g, size_t n, Rng& rng) {
  size_t first = 0;  // the last sieve with nothing passing: no grain is finer
  while (first + 1 < g.size() && g[first + 1].second <= 0.0) ++first;
  const double d_min = g[first].first;
  std::vector<double> r;
  r.reserve(n);
  while (r.size() < n) {
    const double u = rng.uniform();  // the mass fraction passing of the grain drawn by mass
    size_t k = first;
    while (k + 2 < g.size() && g[k + 1].second < u) ++k;
    const double lo = g[k].second, hi = g[k + 1].second;
    const double t = hi > lo ? (u - lo) / (hi - lo) : 0.0;
    const double d = g[k].first * std::pow(g[k + 1].first / g[k].first, std::clamp(t, 0.0, 1.0));
    if (rng.uniform() < std::pow(d_min / d, 3.0)) r.push_back(0.5 * d);
  }
  return r;
}
}  // namespace

std::vector<double> sample_radii(const SizeDistribution& dist, size_t n, Rng& rng) {
  if (!dist.grading.empty()) return radii_of_grading(dist.grading, n, rng);
  const size_t nf = fine_count(dist, n);
  std::vector<double> r(n);
  for (size_t i = 0; i < n; ++i) {
    const bool fine = i < nf;
    const double d = fine ? dist.fine_diameter_m : dist.diameter_m;
    const double s = fine ? dist.fine_spread : dist.spread;
    r[i] = 0.5 * d * (1.0 + s * (2.0 * rng.uniform() - 1.0));
  }
  return r;
}

double critical_time_step(const ContactLaw& law, const std::vector<double>& radii, double density_kg_m3) {
  return contact_law_info(law.kind).critical_time_step_s(law, *std::min_element(radii.begin(), radii.end()), density_kg_m3);
}

namespace {
// A uniform grid of cubic cells over [0, box), for insertion.
struct CellGrid {
  double cell = 1;
  int dims[3] = {1, 1, 1};
  int along(double x, int a) const { return std::clamp(static_cast<int>(x / cell), 0, dims[a] - 1); }
  size_t index(int x, int y, int z) const { return (static_cast<size_t>(z) * dims[1] + y) * dims[0] + x; }
  size_t cells() const { return static_cast<size_t>(dims[0]) * dims[1] * dims[2]; }
};

CellGrid make_grid(Vec3 box, double min_cell, size_t n) {
  // At most about 8 cells per sphere: finer grids only add empty cells to scan.
  const double volume = box.x * box.y * box.z;
  const double cell = std::max(min_cell, std::cbrt(volume / (8.0 * static_cast<double>(n))));
  CellGrid g;
  g.cell = cell;
  for (int a = 0; a < 3; ++a) g.dims[a] = std::max(1, static_cast<int>(box[a] / cell));
  return g;
}
}  // namespace

Cloud random_cloud(std::vector<double> radii, double solid_fraction, Rng& rng, double height_ratio) {
  if (radii.empty()) throw std::runtime_error("random_cloud: no particles");
  if (!(height_ratio > 0)) throw std::runtime_error("random_cloud: the height ratio must be > 0");
  double solid = 0;
  for (double r : radii) solid += 4.0 / 3.0 * kPi * r * r * r;
  const double width = std::cbrt(solid / solid_fraction / height_ratio);
  const Vec3 box{width, width, height_ratio * width};
  const double rmax = *std::max_element(radii.begin(), radii.end());

  // Largest first: random sequential insertion jams much later that way.
  std::vector<size_t> order(radii.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return radii[a] > radii[b]; });

  const CellGrid grid = make_grid(box, 2.0 * rmax, radii.size());
  std::vector<std::vector<uint32_t>> cells(grid.cells());
  Cloud cloud;
  cloud.box_m = box;
  cloud.radius_m.reserve(radii.size());
  cloud.centre_m.reserve(radii.size());
  const int reach = static_cast<int>(std::ceil(2.0 * rmax / grid.cell));
  constexpr int kMaxAttempts = 20000;

  for (size_t k : order) {
    const double r = radii[k];
    if (2.0 * r >= std::min(box.x, box.z)) throw std::runtime_error("random_cloud: a sphere is larger than the cell");
    bool placed = false;
    for (int attempt = 0; attempt < kMaxAttempts && !placed; ++attempt) {
      Vec3 p{rng.uniform(r, box.x - r), rng.uniform(r, box.y - r), rng.uniform(r, box.z - r)};
      const int cx = grid.along(p.x, 0), cy = grid.along(p.y, 1), cz = grid.along(p.z, 2);
      bool free = true;
      for (int z = std::max(0, cz - reach); free && z <= std::min(grid.dims[2] - 1, cz + reach); ++z)
        for (int y = std::max(0, cy - reach); free && y <= std::min(grid.dims[1] - 1, cy + reach); ++y)
          for (int x = std::max(0, cx - reach); free && x <= std::min(grid.dims[0] - 1, cx + reach); ++x)
            for (uint32_t o : cells[grid.index(x, y, z)]) {
              double rr = r + cloud.radius_m[o];
              if (norm2(cloud.centre_m[o] - p) < rr * rr) { free = false; break; }
            }
      if (free) {
        cells[grid.index(cx, cy, cz)].push_back(static_cast<uint32_t>(cloud.centre_m.size()));
        cloud.centre_m.push_back(p);
        cloud.radius_m.push_back(r);
        placed = true;
      }
    }
    if (!placed)
      throw std::runtime_error("random_cloud: could not place sphere " + std::to_string(cloud.centre_m.size() + 1) +
                               " of " + std::to_string(radii.size()) + " at solid fraction " +
                               std::to_string(solid_fraction) + "; lower sample.initial_solid_fraction");
  }
  return cloud;
}

namespace {
// Spreads the low 10 bits of v so that two zero bits separate each: the Morton interleave.
uint32_t spread_bits(uint32_t v) {
  v &= 0x3FF;
  v = (v | (v << 16)) & 0x030000FF;
  v = (v | (v << 8)) & 0x0300F00F;
  v = (v | (v << 4)) & 0x030C30C3;
  v = (v | (v << 2)) & 0x09249249;
  return v;
}
}  // namespace

namespace {
// Motion arrays at rest, six fixed walls on the box's faces, and the first neighbour list: the
// common end of every sample builder.
State close_in_box(const Model& model, State s, Vec3 box_m) {
  for (int w = 0; w < 6; ++w) {
    s.walls.position_m[w] = (w % 2 == 0) ? 0.0 : box_m[w / 2];
    s.walls.mode[w] = WallMode::fixed;
  }
  build_neighbors(model, s);
  return s;
}
}  // namespace

std::vector<size_t> morton_order(const std::vector<Vec3>& centres_m, Vec3 origin_m, double cell_m) {
  const size_t n = centres_m.size();
  std::vector<uint32_t> key(n);
  for (size_t i = 0; i < n; ++i) {
    auto q = [&](double x) { return static_cast<uint32_t>(std::clamp(x / cell_m, 0.0, 1023.0)); };
    const Vec3 p = centres_m[i] - origin_m;
    key[i] = spread_bits(q(p.x)) | (spread_bits(q(p.y)) << 1) | (spread_bits(q(p.z)) << 2);
  }
  std::vector<size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return key[a] < key[b]; });
  return order;
}

State make_state(const Model& model, const Cloud& cloud) {
  const size_t n = cloud.radius_m.size();
  // Spatial sort along a Morton (Z-order) curve over cells about one radius wide: particles that
  // touch sit near each other in memory in all three directions, so the force loop's working set
  // stays in cache at any N (a row-by-row cell order puts z-neighbours a whole plane apart).
  const double rmin = *std::min_element(cloud.radius_m.begin(), cloud.radius_m.end());
  const double longest = std::max({cloud.box_m.x, cloud.box_m.y, cloud.box_m.z});
  const std::vector<size_t> order = morton_order(cloud.centre_m, Vec3{}, std::max(rmin, longest / 1024.0));

  State s;
  for (size_t k = 0; k < n; ++k) {
    const size_t i = order[k];
    const double r = cloud.radius_m[i];
    const SphereMass m = sphere_mass(r, model.density_kg_m3);
    s.add_sphere(r, m.inv_mass, m.inv_inertia, cloud.centre_m[i]);
    s.solid_volume_m3 += m.volume_m3;
  }
  return close_in_box(model, std::move(s), cloud.box_m);
}

namespace {
// Sphere offsets from the core's centroid in its principal frame (the clump's body frame), and the
// scale that gives a grain of equal-volume radius r: the core's union plus its asperities (which
// touch the core, not overlap it).
std::vector<Vec3> body_offsets(const ClumpTemplate& shape, const ClumpMassProperties& props) {
  std::vector<Vec3> offset(shape.radius_m.size());
  for (size_t m = 0; m < offset.size(); ++m) {
    const Vec3 d = shape.centre_m[m] - props.centroid_m;
    offset[m] = {dot(d, props.principal_axes[0]), dot(d, props.principal_axes[1]), dot(d, props.principal_axes[2])};
  }
  return offset;
}
double clump_scale(double r, const ClumpTemplate& shape, const ClumpMassProperties& props) {
  return std::cbrt(4.0 / 3.0 * kPi * r * r * r / (props.volume_m3 + asperity_volume_m3(shape)));
}
}  // namespace

// Clump samples: each sphere of the cloud replaced by a randomly oriented clump of equal volume.
// Asperities of the template become free spheres bonded to their host member.
State make_clump_state(const Model& model, const Cloud& cloud, const ClumpLibrary& library,
                       const std::vector<uint32_t>& template_of, Rng& orientation_rng,
                       const std::vector<Quaternion>* orientations) {
  const size_t bodies = cloud.radius_m.size();
  std::vector<std::vector<Vec3>> offsets;
  for (size_t t = 0; t < library.size(); ++t) offsets.push_back(body_offsets(library.shapes[t], library.properties[t]));
  State s;
  Clumps& c = s.clumps;
  c.member_start.push_back(0);
  std::vector<uint32_t> index_of;
  for (size_t k = 0; k < bodies; ++k) {
    const ClumpTemplate& shape = library.shapes[template_of[k]];
    const ClumpMassProperties& props = library.properties[template_of[k]];
    const std::vector<Vec3>& offset = offsets[template_of[k]];
    const size_t per = shape.radius_m.size();
    index_of.resize(per);
    const double asperity_volume = asperity_volume_m3(shape);
    const double r = cloud.radius_m[k];
    const double volume = 4.0 / 3.0 * kPi * r * r * r;
    const double scale = clump_scale(r, shape, props);
    const double core_mass = model.density_kg_m3 * (volume - asperity_volume * scale * scale * scale);
    RigidRotation rot;
    rot.orientation = orientations ? (*orientations)[k] : random_orientation(orientation_rng);
    const double i5 = model.density_kg_m3 * std::pow(scale, 5);
    rot.inertia = {i5 * props.principal_inertia_m5[0], i5 * props.principal_inertia_m5[1], i5 * props.principal_inertia_m5[2]};
    c.position_m.push_back(cloud.centre_m[k]);
    c.velocity_m_s.push_back({});
    c.rotation.push_back(rot);
    c.inv_mass.push_back(1.0 / core_mass);
    for (size_t m = 0; m < per; ++m) {
      const double rm = scale * shape.radius_m[m];
      const Vec3 body = scale * offset[m];
      const SphereMass sm = sphere_mass(rm, model.density_kg_m3);
      index_of[m] = static_cast<uint32_t>(s.add_sphere(rm, sm.inv_mass, sm.inv_inertia,
                                                       cloud.centre_m[k] + to_world(rot.orientation, body)));
      s.clump_of.resize(s.size(), -1);  // asperities are free spheres
      if (!is_asperity(shape, m)) s.clump_of[index_of[m]] = static_cast<int32_t>(k);
      if (!is_asperity(shape, m)) {
        c.member.push_back(index_of[m]);
        c.member_offset_body.push_back(body);
      }
    }
    for (size_t m = 0; m < per; ++m)
      if (is_asperity(shape, m)) {
        s.bonds.host.push_back(index_of[static_cast<size_t>(shape.asperity_host[m])]);
        s.bonds.asperity.push_back(index_of[m]);
        s.bonds.state.push_back({});
        s.bonds.rest_distance_m.push_back(norm(s.position_m[index_of[m]] - s.position_m[s.bonds.host.back()]));
      }
    c.member_start.push_back(static_cast<uint32_t>(c.member.size()));
    s.solid_volume_m3 += volume;  // the union's, by construction of the scale
  }
  State out = close_in_box(model, std::move(s), cloud.box_m);
  // A clump reaches beyond the cloud sphere it replaces, so spheres near a face may start outside
  // the box (an elongated grain's asperities by more than their diameter): the walls start far
  // enough out to hold every sphere, and the servo closes them.
  for (size_t i = 0; i < out.size(); ++i)
    for (int a = 0; a < 3; ++a) {
      out.walls.position_m[2 * a] = std::min(out.walls.position_m[2 * a], out.position_m[i][a] - out.radius_m[i]);
      out.walls.position_m[2 * a + 1] = std::max(out.walls.position_m[2 * a + 1], out.position_m[i][a] + out.radius_m[i]);
    }
  return out;
}

BoxCloud random_box_cloud(const std::vector<double>& radii, Vec3 box_m, const ClumpLibrary* library,
                          const std::vector<uint32_t>* template_of, Rng& rng) {
  if (radii.empty()) throw std::runtime_error("random_box_cloud: no grains");
  // Per template (one "template", a unit sphere, for spheres): sphere offsets and radii at scale 1.
  std::vector<std::vector<Vec3>> offsets{{{0, 0, 0}}};
  std::vector<std::vector<double>> unit_radii{{1.0}};
  if (library) {
    offsets.clear(), unit_radii.clear();
    for (size_t t = 0; t < library->size(); ++t)
      offsets.push_back(body_offsets(library->shapes[t], library->properties[t])), unit_radii.push_back(library->shapes[t].radius_m);
  }
  auto template_index = [&](size_t k) -> size_t { return library ? (*template_of)[k] : 0; };
  auto scale_of = [&](size_t k) {
    return library ? clump_scale(radii[k], library->shapes[template_index(k)], library->properties[template_index(k)]) : radii[k];
  };
  double rmax = 0;
  for (size_t k = 0; k < radii.size(); ++k) {
    const std::vector<double>& unit = unit_radii[template_index(k)];
    rmax = std::max(rmax, scale_of(k) * *std::max_element(unit.begin(), unit.end()));
  }
  // Placed spheres in a uniform grid of cells at least a diameter wide: overlaps are looked for in
  // the 27 cells around each new sphere.
  const double cell = 2.0 * rmax;
  int dims[3];
  for (int a = 0; a < 3; ++a) dims[a] = std::max(1, static_cast<int>(box_m[a] / cell));
  auto cell_of = [&](Vec3 p, int a) { return std::clamp(static_cast<int>(p[a] / box_m[a] * dims[a]), 0, dims[a] - 1); };
  std::vector<std::vector<std::pair<Vec3, double>>> grid(static_cast<size_t>(dims[0]) * dims[1] * dims[2]);
  auto index = [&](int x, int y, int z) { return (static_cast<size_t>(z) * dims[1] + y) * dims[0] + x; };

  std::vector<size_t> order(radii.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return radii[a] > radii[b]; });
  BoxCloud out;
  out.box_m = box_m;
  constexpr int kMaxAttempts = 20000;
  std::vector<std::pair<Vec3, double>> spheres;
  for (size_t k : order) {
    const double scale = scale_of(k);
    const std::vector<Vec3>& offset = offsets[template_index(k)];
    const std::vector<double>& unit_radius = unit_radii[template_index(k)];
    bool placed = false;
    for (int attempt = 0; attempt < kMaxAttempts && !placed; ++attempt) {
      const Quaternion q = library ? random_orientation(rng) : Quaternion{};
      const Vec3 c{rng.uniform(0, box_m.x), rng.uniform(0, box_m.y), rng.uniform(0, box_m.z)};
      spheres.clear();
      bool fits = true;
      for (size_t m = 0; m < offset.size() && fits; ++m) {
        const Vec3 p = c + to_world(q, scale * offset[m]);
        const double r = scale * unit_radius[m];
        for (int a = 0; a < 3; ++a) fits = fits && p[a] - r >= 0 && p[a] + r <= box_m[a];
        spheres.push_back({p, r});
      }
      for (size_t m = 0; m < spheres.size() && fits; ++m) {
        const auto [p, r] = spheres[m];
        const int cx = cell_of(p, 0), cy = cell_of(p, 1), cz = cell_of(p, 2);
        for (int z = std::max(0, cz - 1); fits && z <= std::min(dims[2] - 1, cz + 1); ++z)
          for (int y = std::max(0, cy - 1); fits && y <= std::min(dims[1] - 1, cy + 1); ++y)
            for (int x = std::max(0, cx - 1); fits && x <= std::min(dims[0] - 1, cx + 1); ++x)
              for (const auto& [po, ro] : grid[index(x, y, z)])
                if (norm2(po - p) < (r + ro) * (r + ro)) { fits = false; break; }
      }
      if (!fits) continue;
      for (const auto& sp : spheres) grid[index(cell_of(sp.first, 0), cell_of(sp.first, 1), cell_of(sp.first, 2))].push_back(sp);
      out.radius_m.push_back(radii[k]);
      out.centre_m.push_back(c);
      out.orientation.push_back(q);
      if (library) out.template_of.push_back((*template_of)[k]);
      placed = true;
    }
    if (!placed)
      throw std::runtime_error("random_box_cloud: could not place grain " + std::to_string(out.centre_m.size() + 1) + " of " +
                               std::to_string(radii.size()) + " in the box; make the box larger");
  }
  return out;
}

}  // namespace demcal
