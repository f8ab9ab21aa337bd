#include "fabric.hpp"
#include "vec3.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>

namespace demcal {

namespace {


Tensor3 outer(Vec3 a, Vec3 b) {
  Tensor3 t{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) t[i][j] = a[i] * b[j];
  return t;
}

void add_scaled(Tensor3& sum, const Tensor3& t, double w) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) sum[i][j] += w * t[i][j];
}

double quadratic_form(const Tensor3& t, Vec3 n) {
  double q = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) q += t[i][j] * n[i] * n[j];
  return q;
}

// The symmetric tensor's eigenvalues (ascending) and the major eigenvector.
struct Principal {
  double lo, hi;
  Vec3 major;
};
Principal principal(const Tensor3& t) {
  Eigen::Matrix3d m;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m(i, j) = 0.5 * (t[i][j] + t[j][i]);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(m);
  const Eigen::Vector3d v = solver.eigenvectors().col(2);
  return {solver.eigenvalues()(0), solver.eigenvalues()(2), {v(0), v(1), v(2)}};
}

// sign sqrt((3/2) x_ij x_ij): + when the major principal direction is (closest to) the loading axis.
double signed_magnitude(const Tensor3& x, int axis) {
  double xx = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) xx += x[i][j] * x[i][j];
  const Vec3 v = principal(x).major;
  const double along = std::abs(v[axis]);
  const bool loading = along >= std::abs(v[(axis + 1) % 3]) && along >= std::abs(v[(axis + 2) % 3]);
  return (loading ? 1.0 : -1.0) * std::sqrt(1.5 * xx);
}

}  // namespace

Anisotropy second_order_anisotropy(const std::vector<FabricContact>& contacts, int axis) {
  Anisotropy r;
  r.contacts = static_cast<long>(contacts.size());
  if (contacts.empty()) return r;
  const double inv_n = 1.0 / static_cast<double>(contacts.size());
  for (const FabricContact& c : contacts) add_scaled(r.fabric, outer(c.normal, c.normal), inv_n);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r.a[i][j] = 7.5 * (r.fabric[i][j] - (i == j ? 1.0 / 3.0 : 0.0));
  Tensor3 fn{}, ft{};
  double sum_ft = 0, sum_fn = 0;
  for (const FabricContact& c : contacts) {
    const double w = inv_n / (1.0 + quadratic_form(r.a, c.normal));
    add_scaled(fn, outer(c.normal, c.normal), w * c.normal_force_n);
    add_scaled(ft, outer(c.tangential_force_n, c.normal), w);
    sum_ft += std::sqrt(norm2(c.tangential_force_n)), sum_fn += c.normal_force_n;
  }
  r.ft_over_fn = sum_fn > 0 ? sum_ft / sum_fn : 0.0;
  r.f0_n = fn[0][0] + fn[1][1] + fn[2][2];
  if (r.f0_n > 0)
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        r.a_n[i][j] = 7.5 * (fn[i][j] - (i == j ? r.f0_n / 3.0 : 0.0)) / r.f0_n;
        r.a_t[i][j] = 5.0 * 0.5 * (ft[i][j] + ft[j][i]) / r.f0_n;
      }
  r.a_scalar = signed_magnitude(r.a, axis);
  r.an_scalar = signed_magnitude(r.a_n, axis);
  r.at_scalar = signed_magnitude(r.a_t, axis);
  const Principal p = principal(r.fabric);
  r.fabric_spread = p.hi - p.lo;
  r.major_tilt_deg = std::acos(std::min(1.0, std::abs(principal(r.a).major[axis]))) * 180.0 / kPi;
  r.rb_q_over_p = 0.4 * (r.a_scalar + r.an_scalar + 1.5 * r.at_scalar);
  return r;
}

FabricSnapshot measure_fabric(const Model& model, const State& s, const FabricOptions& o) {
  FabricSnapshot out;
  const ContactList list = list_contacts(model, s);

  // Bodies: each clump, then each free sphere; their centres.
  const size_t clumps = s.clumps.size();
  std::vector<uint32_t> body_of(s.size());
  std::vector<Vec3> centre(clumps);
  for (size_t k = 0; k < clumps; ++k) centre[k] = s.clumps.position_m[k];
  for (size_t i = 0; i < s.size(); ++i) {
    if (!s.clump_of.empty() && s.clump_of[i] >= 0) {
      body_of[i] = static_cast<uint32_t>(s.clump_of[i]);
    } else {
      body_of[i] = static_cast<uint32_t>(centre.size());
      centre.push_back(s.position_m[i]);
    }
  }
  out.bodies = centre.size();
  auto is_fine = [&](uint32_t i) {
    return (s.clump_of.empty() || s.clump_of[i] < 0) && s.radius_m[i] < o.fine_radius_below_m;
  };

  std::vector<FabricContact> all, coarse;
  std::vector<uint32_t> contacts_of_body(out.bodies, 0);
  const double volume = s.walls.volume();
  std::array<double, 3> kind_force{};
  double sum_fn = 0;
  for (const PairContact& c : list.pairs) {
    const uint32_t bi = body_of[c.i], bj = body_of[c.j];
    if (bi == bj) continue;
    const Vec3 ft = c.force_on_j_n - c.normal_force_n * c.normal;
    const FabricContact fc{c.normal, c.normal_force_n, ft, centre[bj] - centre[bi]};
    all.push_back(fc);
    const int kind = static_cast<int>(is_fine(c.i)) + static_cast<int>(is_fine(c.j));
    ++out.contacts_by_kind[kind];
    kind_force[kind] += c.normal_force_n;
    if (kind == coarse_coarse) coarse.push_back(fc);
    ++contacts_of_body[bi], ++contacts_of_body[bj];
    sum_fn += c.normal_force_n;
    out.max_normal_force_n = std::max(out.max_normal_force_n, c.normal_force_n);
    add_scaled(out.love_weber_pa, outer(c.force_on_j_n, fc.branch_m), 1.0 / volume);
  }
  std::array<double, 3> wall_force{};
  for (const WallContactForce& w : list.walls) {
    const uint32_t b = body_of[w.i];
    // The wall's force on the body at its contact point: compression positive, as the pairs'.
    add_scaled(out.love_weber_pa, outer(w.force_on_particle_n, w.point_m - centre[b]), -1.0 / volume);
    if (w.wall < 6) wall_force[w.wall / 2] += std::abs(w.force_on_particle_n[w.wall / 2]);
  }
  for (int a = 0; a < 3; ++a) out.wall_stress_pa[a] = 0.5 * wall_force[a] / s.walls.area(2 * a);
  for (int k = 0; k < 3; ++k) out.mean_normal_force_by_kind[k] = out.contacts_by_kind[k] ? kind_force[k] / out.contacts_by_kind[k] : 0.0;
  out.mean_normal_force_n = all.empty() ? 0.0 : sum_fn / static_cast<double>(all.size());
  out.all = second_order_anisotropy(all, o.loading_axis);
  out.coarse = out.contacts_by_kind[coarse_fine] + out.contacts_by_kind[fine_fine] ? second_order_anisotropy(coarse, o.loading_axis) : out.all;

  // Thornton's mechanical coordination (Geotechnique 2000): bodies with no or one body contact are
  // rattlers, Z_m = (2 N_c - N_1) / (N - N_0 - N_1).
  size_t none = 0, one = 0;
  for (uint32_t count : contacts_of_body) none += count == 0, one += count == 1;
  out.rattlers = none + one;
  out.coordination = out.bodies ? 2.0 * static_cast<double>(all.size()) / static_cast<double>(out.bodies) : 0.0;
  const size_t kept_bodies = out.bodies - out.rattlers;
  out.coordination_no_rattlers =
      kept_bodies ? (2.0 * static_cast<double>(all.size()) - static_cast<double>(one)) / static_cast<double>(kept_bodies) : 0.0;

  // Equal-solid-angle histogram of the normals, folded into the hemisphere around the loading axis.
  const int polar = std::max(1, o.rose_polar_bins), azimuth = std::max(1, o.rose_azimuth_bins);
  out.rose_count.assign(static_cast<size_t>(polar * azimuth), 0);
  out.rose_mean_force_n.assign(out.rose_count.size(), 0.0);
  const int ax = o.loading_axis, e1 = (ax + 1) % 3, e2 = (ax + 2) % 3;
  for (const FabricContact& c : all) {
    const Vec3 n = c.normal[ax] < 0 ? -c.normal : c.normal;
    const int p = std::min(polar - 1, static_cast<int>((1.0 - n[ax]) * polar));
    double phi = std::atan2(n[e2], n[e1]);
    if (phi < 0) phi += 2.0 * kPi;
    const int q = std::min(azimuth - 1, static_cast<int>(phi / (2.0 * kPi) * azimuth));
    ++out.rose_count[p * azimuth + q];
    out.rose_mean_force_n[p * azimuth + q] += c.normal_force_n;
  }
  for (size_t b = 0; b < out.rose_count.size(); ++b)
    if (out.rose_count[b]) out.rose_mean_force_n[b] /= static_cast<double>(out.rose_count[b]);

  if (out.mean_normal_force_n > 0 && o.force_bin_width > 0) {
    const size_t bins = static_cast<size_t>(out.max_normal_force_n / out.mean_normal_force_n / o.force_bin_width) + 1;
    out.force_histogram.assign(bins, 0);
    for (const FabricContact& c : all)
      ++out.force_histogram[std::min(bins - 1, static_cast<size_t>(c.normal_force_n / out.mean_normal_force_n / o.force_bin_width))];
  }
  return out;
}

}  // namespace demcal
