#include "clump_shape.hpp"

#include "rigid_rotation.hpp"
#include "rng.hpp"
#include "vec3.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace demcal {

namespace {
struct Moments {
  double volume = 0;
  Vec3 first;                      // integral of x
  std::array<double, 6> second{};  // integrals of xx, yy, zz, xy, xz, yz
};

// Midpoint rule on a grid of edge h over the template's bounding box. The voxel centres of one
// column (fixed x, y) that fall inside any sphere are found per sphere as a z interval, so the
// cost is columns x spheres rather than voxels x spheres.
Moments integrate_union(const ClumpTemplate& t, double h, Vec3 offset) {
  Vec3 lo{INFINITY, INFINITY, INFINITY}, hi{-INFINITY, -INFINITY, -INFINITY};
  for (size_t k = 0; k < t.radius_m.size(); ++k)
    for (int a = 0; a < 3; ++a)
      lo[a] = std::min(lo[a], t.centre_m[k][a] - t.radius_m[k]), hi[a] = std::max(hi[a], t.centre_m[k][a] + t.radius_m[k]);
  int n[3];
  for (int a = 0; a < 3; ++a) lo[a] -= offset[a], n[a] = static_cast<int>(std::ceil((hi[a] - lo[a]) / h));
  Moments m;
  const double dv = h * h * h;
  std::vector<char> inside(static_cast<size_t>(n[2]));
  for (int i = 0; i < n[0]; ++i) {
    const double x = lo.x + (i + 0.5) * h;
    for (int j = 0; j < n[1]; ++j) {
      const double y = lo.y + (j + 0.5) * h;
      std::fill(inside.begin(), inside.end(), 0);
      bool any = false;
      for (size_t k = 0; k < t.radius_m.size(); ++k) {
        const Vec3 c = t.centre_m[k];
        const double r2 = t.radius_m[k] * t.radius_m[k] - (x - c.x) * (x - c.x) - (y - c.y) * (y - c.y);
        if (r2 <= 0) continue;
        const double half = std::sqrt(r2);
        // Voxel centres z_l = lo.z + (l + 0.5) h with |z_l - c.z| < half.
        const int l0 = std::max(0, static_cast<int>(std::ceil((c.z - half - lo.z) / h - 0.5)));
        const int l1 = std::min(n[2] - 1, static_cast<int>(std::floor((c.z + half - lo.z) / h - 0.5)));
        for (int l = l0; l <= l1; ++l) inside[static_cast<size_t>(l)] = 1, any = true;
      }
      if (!any) continue;
      for (int l = 0; l < n[2]; ++l) {
        if (!inside[static_cast<size_t>(l)]) continue;
        const double z = lo.z + (l + 0.5) * h;
        m.volume += dv;
        m.first += dv * Vec3{x, y, z};
        m.second[0] += dv * x * x, m.second[1] += dv * y * y, m.second[2] += dv * z * z;
        m.second[3] += dv * x * y, m.second[4] += dv * x * z, m.second[5] += dv * y * z;
      }
    }
  }
  return m;
}

struct Derived {
  double volume;
  Vec3 centroid;
  Eigen::Matrix3d inertia;  // about the centroid, per unit density
};

Derived derive(const Moments& m) {
  Derived d;
  d.volume = m.volume;
  d.centroid = (1.0 / m.volume) * m.first;
  const Vec3 c = d.centroid;
  // Second moments about the centroid, then the inertia tensor I = tr(S) 1 - S.
  Eigen::Matrix3d s;
  s(0, 0) = m.second[0] - m.volume * c.x * c.x;
  s(1, 1) = m.second[1] - m.volume * c.y * c.y;
  s(2, 2) = m.second[2] - m.volume * c.z * c.z;
  s(0, 1) = s(1, 0) = m.second[3] - m.volume * c.x * c.y;
  s(0, 2) = s(2, 0) = m.second[4] - m.volume * c.x * c.z;
  s(1, 2) = s(2, 1) = m.second[5] - m.volume * c.y * c.z;
  d.inertia = s.trace() * Eigen::Matrix3d::Identity() - s;
  return d;
}
}  // namespace

ClumpTemplate core_spheres(const ClumpTemplate& t) {
  ClumpTemplate core;
  core.name = t.name;
  for (size_t k = 0; k < t.radius_m.size(); ++k)
    if (!is_asperity(t, k)) core.centre_m.push_back(t.centre_m[k]), core.radius_m.push_back(t.radius_m[k]);
  return core;
}

double asperity_volume_m3(const ClumpTemplate& t) {
  double v = 0;
  for (size_t k = 0; k < t.radius_m.size(); ++k)
    if (is_asperity(t, k)) v += 4.0 / 3.0 * kPi * t.radius_m[k] * t.radius_m[k] * t.radius_m[k];
  return v;
}

size_t asperity_count(const ClumpTemplate& t) {
  size_t n = 0;
  for (size_t k = 0; k < t.radius_m.size(); ++k) n += is_asperity(t, k);
  return n;
}

ClumpMassProperties union_mass_properties(const ClumpTemplate& t, int cells_per_diameter, int shifts) {
  if (!t.asperity_host.empty()) return union_mass_properties(core_spheres(t), cells_per_diameter, shifts);
  if (t.radius_m.empty() || t.radius_m.size() != t.centre_m.size())
    throw std::invalid_argument("clump template '" + t.name + "': no spheres");
  double r_min = INFINITY;
  ClumpMassProperties out;
  for (double r : t.radius_m) {
    if (!(r > 0)) throw std::invalid_argument("clump template '" + t.name + "': a sphere radius must be > 0");
    r_min = std::min(r_min, r);
    out.sum_of_spheres_m3 += 4.0 / 3.0 * kPi * r * r * r;
  }
  const double h = 2.0 * r_min / std::max(4, cells_per_diameter);
  shifts = std::max(2, shifts);
  // The moments are linear in the integrand, so the mean over shifts is the mean of the moments;
  // the errors are the spreads of the per-shift derived values.
  Rng rng(0x5eed, RngStream::shuffle);
  Moments sum;
  std::vector<Derived> each;
  for (int k = 0; k < shifts; ++k) {
    const Moments m = integrate_union(t, h, {rng.uniform(0, h), rng.uniform(0, h), rng.uniform(0, h)});
    each.push_back(derive(m));
    sum.volume += m.volume / shifts;
    sum.first += (1.0 / shifts) * m.first;
    for (int c = 0; c < 6; ++c) sum.second[c] += m.second[c] / shifts;
  }
  const Derived mean = derive(sum);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(mean.inertia);  // eigenvalues ascending
  auto standard_error = [&](auto value_of) {
    double m = 0, s = 0;
    for (const Derived& d : each) m += value_of(d) / shifts;
    for (const Derived& d : each) s += (value_of(d) - m) * (value_of(d) - m);
    return std::sqrt(s / (shifts - 1) / shifts);
  };
  out.volume_m3 = mean.volume;
  out.centroid_m = mean.centroid;
  out.volume_error_m3 = standard_error([](const Derived& d) { return d.volume; });
  out.cell_m = h;
  out.shifts = shifts;
  for (int a = 0; a < 3; ++a) {
    out.principal_inertia_m5[a] = eig.eigenvalues()(a);
    out.principal_axes[a] = {eig.eigenvectors()(0, a), eig.eigenvectors()(1, a), eig.eigenvectors()(2, a)};
    out.inertia_error_m5[a] = standard_error([&](const Derived& d) {
      return Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(d.inertia).eigenvalues()(a);
    });
  }
  return out;
}

namespace {
struct Disc {
  double x, y, r;
};

// Perimeter of a union of discs: for each circle, the length of its arcs outside every other disc.
double union_perimeter(const std::vector<Disc>& d) {
  double perimeter = 0;
  for (size_t i = 0; i < d.size(); ++i) {
    std::vector<std::pair<double, double>> covered;  // angular intervals of circle i inside another disc
    bool hidden = false;
    for (size_t j = 0; j < d.size() && !hidden; ++j) {
      if (j == i) continue;
      const double dx = d[j].x - d[i].x, dy = d[j].y - d[i].y, dist = std::hypot(dx, dy);
      if (dist + d[i].r <= d[j].r && (dist > 0 || j < i || d[j].r > d[i].r)) hidden = true;  // inside j (twins: keep one)
      else if (dist < d[i].r + d[j].r && dist + d[j].r > d[i].r) {
        const double centre = std::atan2(dy, dx);
        const double half = std::acos(std::clamp((dist * dist + d[i].r * d[i].r - d[j].r * d[j].r) / (2 * dist * d[i].r), -1.0, 1.0));
        double a = centre - half, b = centre + half;
        while (a < 0) a += 2 * kPi, b += 2 * kPi;
        if (b > 2 * kPi) covered.push_back({a, 2 * kPi}), covered.push_back({0, b - 2 * kPi});
        else covered.push_back({a, b});
      }
    }
    if (hidden) continue;
    std::sort(covered.begin(), covered.end());
    double free_angle = 2 * kPi, reach = 0;
    for (const auto& [a, b] : covered) {
      const double lo = std::max(a, reach);
      if (b > lo) free_angle -= b - lo;
      reach = std::max(reach, b);
    }
    perimeter += std::max(0.0, free_angle) * d[i].r;
  }
  return perimeter;
}

}  // namespace

ProjectionIndices projection_indices(const ClumpTemplate& t, int orientations, int raster) {
  if (t.radius_m.empty()) throw std::invalid_argument("clump template '" + t.name + "': no spheres");
  Rng rng(0x5eed, RngStream::cloud);
  std::vector<double> cs, ars;
  for (int k = 0; k < orientations; ++k) {
    const Quaternion rot = random_orientation(rng);
    std::vector<Disc> d;
    double lo_x = INFINITY, lo_y = INFINITY, hi_x = -INFINITY, hi_y = -INFINITY;
    for (size_t i = 0; i < t.radius_m.size(); ++i) {
      const Vec3 p = to_world(rot, t.centre_m[i]);
      d.push_back({p.x, p.y, t.radius_m[i]});
      lo_x = std::min(lo_x, p.x - t.radius_m[i]), hi_x = std::max(hi_x, p.x + t.radius_m[i]);
      lo_y = std::min(lo_y, p.y - t.radius_m[i]), hi_y = std::max(hi_y, p.y + t.radius_m[i]);
    }
    const double h = std::max(hi_x - lo_x, hi_y - lo_y) / raster;
    double area = 0, sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
    for (double y = lo_y + 0.5 * h; y < hi_y; y += h)
      for (double x = lo_x + 0.5 * h; x < hi_x; x += h) {
        bool in = false;
        for (const Disc& c : d) in = in || (x - c.x) * (x - c.x) + (y - c.y) * (y - c.y) < c.r * c.r;
        if (!in) continue;
        area += h * h, sx += h * h * x, sy += h * h * y;
        sxx += h * h * x * x, syy += h * h * y * y, sxy += h * h * x * y;
      }
    const double mx = sx / area, my = sy / area;
    const double cxx = sxx / area - mx * mx, cyy = syy / area - my * my, cxy = sxy / area - mx * my;
    // Principal second moments of the silhouette; an ellipse's are a^2/4 and b^2/4.
    const double mean = 0.5 * (cxx + cyy), dev = std::sqrt(0.25 * (cxx - cyy) * (cxx - cyy) + cxy * cxy);
    const double perimeter = union_perimeter(d);
    cs.push_back(4 * kPi * area / (perimeter * perimeter));
    ars.push_back(std::sqrt(std::max(0.0, mean - dev) / (mean + dev)));
  }
  auto mean_sd = [](const std::vector<double>& v, double& m, double& s) {
    m = 0, s = 0;
    for (double x : v) m += x / v.size();
    for (double x : v) s += (x - m) * (x - m);
    s = v.size() > 1 ? std::sqrt(s / (v.size() - 1)) : 0.0;
  };
  ProjectionIndices out;
  out.orientations = orientations;
  mean_sd(cs, out.circularity_mean, out.circularity_sd);
  mean_sd(ars, out.axis_ratio_mean, out.axis_ratio_sd);
  return out;
}

}  // namespace demcal
