// Angular multi-sphere grains (engine/grain_generator.hpp): the polyhedron's dimensions, every
// sphere inside it, coverage against the sphere count, the clump's proportions against the
// targets, determinism, and a sample of such grains that compresses.
#include <gsl/gsl_rng.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "clump_template.hpp"
#include "grain_generator.hpp"
#include "triaxial.hpp"

using namespace demcal;

TEST(Grain, PolyhedronHasTheTargetDimensions) {
  const ConvexPolyhedron p = ballast_polyhedron(0.05, 0.7, 0.6, 14, 3);
  EXPECT_EQ(p.normal.size(), 20u);
  const double a = 0.025, b = 0.7 * a, c = 0.6 * b;
  // The axis faces touch the ellipsoid's extremes, which every other face leaves inside.
  for (Vec3 tip : {Vec3{a, 0, 0}, Vec3{-a, 0, 0}, Vec3{0, b, 0}, Vec3{0, 0, -c}}) {
    EXPECT_NEAR(p.inscribed_radius_m(tip), 0.0, 1e-15);
    EXPECT_LT(p.inscribed_radius_m(1.0001 * tip), 0.0);
  }
  EXPECT_NEAR(p.inscribed_radius_m({0, 0, 0}), c, 1e-15);  // the short semi-axis bounds the centre's sphere
  EXPECT_THROW(ballast_polyhedron(0.05, 1.2, 0.6, 14, 3), std::invalid_argument);
}

TEST(Grain, FillKeepsEverySphereInsideAndCoversMoreWithMoreSpheres) {
  const ConvexPolyhedron p = ballast_polyhedron(0.0532, 0.7, 0.65, 14, 1);
  double last = 0;
  for (int spheres : {10, 25, 40}) {
    const FilledGrain f = fill_polyhedron(p, spheres);
    ASSERT_EQ(f.grain.radius_m.size(), static_cast<size_t>(spheres));
    for (size_t k = 0; k < f.grain.radius_m.size(); ++k)
      EXPECT_LE(f.grain.radius_m[k], p.inscribed_radius_m(f.grain.centre_m[k]) + 1e-15) << "sphere " << k;
    EXPECT_GT(f.covered_fraction, last);
    last = f.covered_fraction;
    // The union's volume (voxel quadrature of the spheres) against the covered sample points.
    const ClumpMassProperties m = union_mass_properties(f.grain);
    EXPECT_NEAR(m.volume_m3, f.covered_fraction * f.polyhedron_volume_m3, 0.05 * m.volume_m3) << spheres << " spheres";
  }
  EXPECT_GT(last, 0.85);  // 40 spheres
}

// The union's volume, centroid and principal moments (a shifted-grid quadrature) against plain
// Monte Carlo over the bounding box, 10^6 points from GSL's generator: within four of the two
// methods' combined standard errors.
TEST(Grain, UnionVolumeAndInertiaAgreeWithMonteCarlo) {
  const FilledGrain f = fill_polyhedron(ballast_polyhedron(0.05, 0.7, 0.65, 14, 4), 30);
  const ClumpTemplate& t = f.grain;
  const ClumpMassProperties m = union_mass_properties(t);
  Vec3 lo{INFINITY, INFINITY, INFINITY}, hi{-INFINITY, -INFINITY, -INFINITY};
  for (size_t k = 0; k < t.radius_m.size(); ++k)
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], t.centre_m[k][a] - t.radius_m[k]);
      hi[a] = std::max(hi[a], t.centre_m[k][a] + t.radius_m[k]);
    }
  const Vec3 span = hi - lo;
  const double box = span.x * span.y * span.z;
  gsl_rng* rng = gsl_rng_alloc(gsl_rng_mt19937);
  gsl_rng_set(rng, 2026);
  constexpr long kPoints = 1000000;
  std::vector<Vec3> inside;
  for (long i = 0; i < kPoints; ++i) {
    const Vec3 p{lo.x + span.x * gsl_rng_uniform(rng), lo.y + span.y * gsl_rng_uniform(rng), lo.z + span.z * gsl_rng_uniform(rng)};
    for (size_t k = 0; k < t.radius_m.size(); ++k)
      if (norm2(p - t.centre_m[k]) <= t.radius_m[k] * t.radius_m[k]) {
        inside.push_back(p);
        break;
      }
  }
  gsl_rng_free(rng);
  const double hit = static_cast<double>(inside.size()) / kPoints;
  const double volume = hit * box, volume_se = box * std::sqrt(hit * (1 - hit) / kPoints);
  EXPECT_LE(std::abs(m.volume_m3 - volume), 4 * std::hypot(volume_se, m.volume_error_m3));
  Vec3 centroid{};
  for (const Vec3& p : inside) centroid = centroid + p;
  centroid = (1.0 / static_cast<double>(inside.size())) * centroid;
  EXPECT_LT(norm(centroid - m.centroid_m), 1e-3 * span.x);
  // The moment about each principal axis of the quadrature, from the Monte Carlo points: the mean
  // of (|r|^2 - (r.e)^2) 1_inside over the box, times its volume; its standard error likewise.
  for (int a = 0; a < 3; ++a) {
    const Vec3 e = m.principal_axes[a];
    double sum = 0, sum2 = 0;
    for (const Vec3& p : inside) {
      const Vec3 r = p - m.centroid_m;
      const double g = norm2(r) - dot(r, e) * dot(r, e);
      sum += g, sum2 += g * g;
    }
    const double mean = sum / kPoints, var = sum2 / kPoints - mean * mean;
    const double moment = box * mean, moment_se = box * std::sqrt(var / kPoints);
    EXPECT_LE(std::abs(m.principal_inertia_m5[a] - moment), 4 * std::hypot(moment_se, m.inertia_error_m5[a]))
        << "axis " << a << ": quadrature " << m.principal_inertia_m5[a] << ", Monte Carlo " << moment << " +- " << moment_se;
    EXPECT_LT(moment_se, 0.01 * moment);  // the test can tell a 4 % error
  }
}

TEST(Grain, ClumpFollowsTheTargetProportions) {
  for (auto [ei, fi] : {std::pair{0.7, 0.65}, std::pair{0.5, 0.5}, std::pair{0.9, 0.8}}) {
    const FilledGrain f = fill_polyhedron(ballast_polyhedron(0.04, ei, fi, 14, 2), 30);
    const GrainDimensions d = clump_dimensions(f.grain, union_mass_properties(f.grain));
    EXPECT_NEAR(d.elongation(), ei, 0.1) << ei << " " << fi;
    EXPECT_NEAR(d.flatness(), fi, 0.1) << ei << " " << fi;
    EXPECT_LT(d.long_m, 1.05 * 0.04);
  }
}

TEST(Grain, SameSeedSameGrain) {
  const FilledGrain a = fill_polyhedron(ballast_polyhedron(0.04, 0.7, 0.65, 14, 5), 25);
  const FilledGrain b = fill_polyhedron(ballast_polyhedron(0.04, 0.7, 0.65, 14, 5), 25);
  const FilledGrain c = fill_polyhedron(ballast_polyhedron(0.04, 0.7, 0.65, 14, 6), 25);
  EXPECT_EQ(a.grain.radius_m, b.grain.radius_m);
  EXPECT_NE(a.grain.radius_m, c.grain.radius_m);
}

TEST(Grain, SampleOfAngularGrainsCompresses) {
  const FilledGrain f = fill_polyhedron(ballast_polyhedron(0.0532, 0.7, 0.65, 14, 1), 25);
  const auto path = std::filesystem::temp_directory_path() / "demcal_test_grain.csv";
  {
    std::ofstream out(path);
    out.precision(17);
    out << "x_m,y_m,z_m,radius_m\n";
    for (size_t k = 0; k < f.grain.radius_m.size(); ++k)
      out << f.grain.centre_m[k].x << "," << f.grain.centre_m[k].y << "," << f.grain.centre_m[k].z << "," << f.grain.radius_m[k] << "\n";
  }
  const TriaxialSpec spec = load_spec(DEMCAL_SOURCE_DIR "/experiments/jimenez/clean_ballast.toml",
                                      {{"sample.particles", "40"}, {"sample.shape", "\"clump\""},
                                       {"sample.clump_template", "\"" + path.string() + "\""}, {"triaxial.final_axial_strain", "0.005"}});
  const TriaxialResult r = run_triaxial(spec, 1);
  std::filesystem::remove(path);
  ASSERT_TRUE(r.ok()) << r.outcome.text();
  EXPECT_EQ(r.particles, 40u);
  EXPECT_GT(r.e0, 0.3);
  EXPECT_LT(r.e0, 2.0);
}

// The shipped library (experiments/shapes/make_ngo_ballast.sh): six grains of 25 to 40 spheres
// with the proportions they were made for.
TEST(Grain, ShippedNgoLibraryHasSixGrainsOfTwentyFiveToFortySpheres) {
  for (int k = 1; k <= 6; ++k) {
    const ClumpTemplate t = find_clump_template("ngo_ballast_" + std::to_string(k), DEMCAL_SOURCE_DIR "/experiments/shapes");
    EXPECT_GE(t.radius_m.size(), 25u) << k;
    EXPECT_LE(t.radius_m.size(), 40u) << k;
    const GrainDimensions d = clump_dimensions(t, union_mass_properties(t, 30, 4));
    EXPECT_NEAR(d.elongation(), 0.7, 0.05) << k;
    EXPECT_NEAR(d.flatness(), 0.65, 0.07) << k;
  }
}
