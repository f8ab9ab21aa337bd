// The contact-network measures (engine/fabric.hpp) against known answers: synthetic contact sets
// drawn from prescribed second-order distributions, an isotropically compressed sample, and a
// sheared one (Love-Weber stress against the walls', and the stress-force-fabric relation):
// seeds/TARGETS.md c.8 check 2.
#include <gtest/gtest.h>

#include <cmath>

#include "fabric.hpp"
#include "triaxial.hpp"
#include "vec3.hpp"

using namespace demcal;

namespace {

const std::string kSpec = DEMCAL_SOURCE_DIR "/experiments/jimenez/clean_ballast.toml";

Tensor3 diagonal(double x, double y, double z) { return {{{x, 0, 0}, {0, y, 0}, {0, 0, z}}}; }

// R t R^T for a rotation by `deg` about x.
Tensor3 rotated_about_x(const Tensor3& t, double deg) {
  const double c = std::cos(deg * kPi / 180.0), s = std::sin(deg * kPi / 180.0);
  const double r[3][3] = {{1, 0, 0}, {0, c, -s}, {0, s, c}};
  Tensor3 out{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k)
        for (int l = 0; l < 3; ++l) out[i][j] += r[i][k] * t[k][l] * r[j][l];
  return out;
}

double form(const Tensor3& t, Vec3 n) {
  double q = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) q += t[i][j] * n[i] * n[j];
  return q;
}

double relative_difference(const Tensor3& got, const Tensor3& want) {
  double d = 0, w = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) d += (got[i][j] - want[i][j]) * (got[i][j] - want[i][j]), w += want[i][j] * want[i][j];
  return std::sqrt(d / w);
}

// n drawn from E(n) = (1 + a_ij n_i n_j)/(4 pi) by rejection; f_n = f0 (1 + a^n_ij n_i n_j);
// f_t = f0 (a^t_ij n_j - (a^t_kl n_k n_l) n_i): the forms TARGETS.md c.6 fits.
std::vector<FabricContact> synthetic(const Tensor3& a, const Tensor3& an, const Tensor3& at, double f0, size_t count) {
  Rng rng(11, RngStream::cloud);
  std::vector<FabricContact> out;
  while (out.size() < count) {
    const double z = 2.0 * rng.uniform() - 1.0, phi = 2.0 * kPi * rng.uniform(), s = std::sqrt(1.0 - z * z);
    const Vec3 n{s * std::cos(phi), s * std::sin(phi), z};
    if (rng.uniform() * 3.0 > 1.0 + form(a, n)) continue;  // 1 + a nn < 3 for the tensors used here
    Vec3 atn{};
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) atn[i] += at[i][j] * n[j];
    const Vec3 ft = f0 * (atn - form(at, n) * n);
    out.push_back({n, f0 * (1.0 + form(an, n)), ft, 0.1 * n});
  }
  return out;
}

// The rms of sign sqrt((3/2) a_ij a_ij) for N independent isotropic normals: E[a_ij a_ij] =
// (15/2)^2 (1/N) sum_ij var(n_i n_j) = (225/4)(2/3)/N, so rms = 7.5 / sqrt(N). (TARGETS.md c.8's
// "about 1/sqrt(N_c)" leaves out the 15/2 scaling.) Bounds below are 2.5 times it: chi with 5
// degrees of freedom exceeds that with probability 1e-5.
double isotropic_noise_bound(long contacts) { return 2.5 * 7.5 / std::sqrt(static_cast<double>(contacts)); }

// The estimate of each component within 4 standard errors of the prescribed value, the standard
// error from 10 batches of the contacts (the sampling noise of a tensor component at 1e5 contacts
// is about 1 % of these tensors' norms, so the components are held to their noise, the scalars to 2 %).
void expect_within_batch_error(const std::vector<FabricContact>& contacts, const Tensor3 Anisotropy::*field, const Tensor3& want,
                               const char* name) {
  const Tensor3 full = second_order_anisotropy(contacts).*field;
  const size_t batches = 10, size = contacts.size() / batches;
  Tensor3 sum{}, sum2{};
  for (size_t b = 0; b < batches; ++b) {
    const std::vector<FabricContact> part(contacts.begin() + b * size, contacts.begin() + (b + 1) * size);
    const Tensor3 x = second_order_anisotropy(part).*field;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) sum[i][j] += x[i][j], sum2[i][j] += x[i][j] * x[i][j];
  }
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const double mean = sum[i][j] / batches, var = (sum2[i][j] / batches - mean * mean) * batches / (batches - 1.0);
      const double se = std::sqrt(var / batches);
      EXPECT_NEAR(full[i][j], want[i][j], 4.0 * se + 1e-12) << name << "_" << i << j;
    }
}

}  // namespace

TEST(Fabric, RecoversPrescribedAnisotropiesAtOneHundredThousandContacts) {
  const Tensor3 a = diagonal(-1.0 / 3.0, -1.0 / 3.0, 2.0 / 3.0), an = diagonal(-0.4, -0.4, 0.8), at = diagonal(-0.2, -0.2, 0.4);
  for (double tilt : {0.0, 30.0}) {
    const Tensor3 ra = rotated_about_x(a, tilt), ran = rotated_about_x(an, tilt), rat = rotated_about_x(at, tilt);
    const std::vector<FabricContact> contacts = synthetic(ra, ran, rat, 250.0, 100000);
    const Anisotropy r = second_order_anisotropy(contacts);
    EXPECT_EQ(r.contacts, 100000);
    EXPECT_NEAR(r.a_scalar, 1.0, 0.02) << "tilt " << tilt;  // sqrt(3/2 a:a) of the prescribed tensors: 1, 1.2, 0.6
    EXPECT_NEAR(r.an_scalar, 1.2, 0.02 * 1.2) << "tilt " << tilt;
    EXPECT_NEAR(r.at_scalar, 0.6, 0.02 * 0.6) << "tilt " << tilt;
    expect_within_batch_error(contacts, &Anisotropy::a, ra, "a");
    expect_within_batch_error(contacts, &Anisotropy::a_n, ran, "a_n");
    expect_within_batch_error(contacts, &Anisotropy::a_t, rat, "a_t");
    EXPECT_LT(relative_difference(r.a, ra), 0.05) << "tilt " << tilt;  // a gross check on the whole tensor
    EXPECT_NEAR(r.f0_n, 250.0, 0.02 * 250.0);
    EXPECT_NEAR(r.major_tilt_deg, tilt, 1.0);
    EXPECT_NEAR(r.rb_q_over_p, 0.4 * (1.0 + 1.2 + 1.5 * 0.6), 0.02 * 1.24);
    // phi_1 - phi_3 = (2/15) (a_1 - a_3) = (2/15) (2/3 + 1/3).
    EXPECT_NEAR(r.fabric_spread, 2.0 / 15.0, 0.02 * 2.0 / 15.0);
  }
  // Major direction across the loading axis (extension): negative scalars.
  const Anisotropy ext = second_order_anisotropy(synthetic(diagonal(2.0 / 3.0, -1.0 / 3.0, -1.0 / 3.0), diagonal(0, 0, 0),
                                                           diagonal(0, 0, 0), 1.0, 100000));
  EXPECT_NEAR(ext.a_scalar, -1.0, 0.02);
  // Isotropic: near zero, at the sampling noise of 1e5 contacts (rms 0.024).
  const Anisotropy iso = second_order_anisotropy(synthetic(diagonal(0, 0, 0), diagonal(0, 0, 0), diagonal(0, 0, 0), 1.0, 100000));
  EXPECT_LT(std::abs(iso.a_scalar), isotropic_noise_bound(100000));
  EXPECT_LT(std::abs(iso.an_scalar), 0.01);   // a constant normal force: only a's error enters, through the weights
  EXPECT_LT(std::abs(iso.at_scalar), 1e-12);  // no tangential force at all
}

TEST(Fabric, FrictionCarriedIsTheSumOfTangentialOverTheSumOfNormalForces) {
  // Two contacts: f_n 3 N with |f_t| 1.2 N in its plane, and f_n 1 N with none: 1.2 / 4.
  std::vector<FabricContact> c(2);
  c[0].normal = {0, 0, 1}, c[0].normal_force_n = 3.0, c[0].tangential_force_n = {0.72, 0.96, 0};
  c[1].normal = {1, 0, 0}, c[1].normal_force_n = 1.0, c[1].tangential_force_n = {0, 0, 0};
  EXPECT_DOUBLE_EQ(second_order_anisotropy(c).ft_over_fn, 1.2 / 4.0);
  EXPECT_EQ(second_order_anisotropy({}).ft_over_fn, 0.0);
}

TEST(Fabric, IsotropicallyCompressedSampleIsNearlyIsotropic) {
  const TriaxialSpec spec = load_spec(kSpec, {{"sample.particles", "3000"}});
  Model model;
  State s = prepare_sample(spec, 2, model);
  ASSERT_EQ(compress_isotropically(spec, model, s), "");
  const FabricSnapshot f = measure_fabric(model, s);
  EXPECT_GT(f.all.contacts, 5000);
  // Near zero at its sampling noise (about 0.09 rms at 6700 contacts; TARGETS.md's 0.03 needs 2e5).
  const double bound = isotropic_noise_bound(f.all.contacts);
  EXPECT_LT(std::abs(f.all.a_scalar), bound) << f.all.contacts << " contacts";
  EXPECT_LT(std::abs(f.all.an_scalar), bound);
  EXPECT_LT(std::abs(f.all.at_scalar), bound);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(f.love_weber_pa[a][a], 50e3, 0.03 * 50e3) << "axis " << a;
  // Counts add up: bins hold every contact; rattlers lower the count, not raise it.
  long binned = 0;
  for (long c : f.rose_count) binned += c;
  EXPECT_EQ(binned, f.all.contacts);
  long histogram = 0;
  for (long c : f.force_histogram) histogram += c;
  EXPECT_EQ(histogram, f.all.contacts);
  EXPECT_NEAR(f.coordination, coordination_number(s), 0.05);
  EXPECT_GT(f.coordination_no_rattlers, f.coordination);
  EXPECT_GT(f.rattlers, 0u);
  EXPECT_LT(f.rattlers, f.bodies / 5);
  EXPECT_EQ(f.contacts_by_kind[coarse_coarse], f.all.contacts);
}

TEST(Fabric, LoveWeberStressIsTheWallStressAndFabricExplainsQOverP) {
  const TriaxialSpec spec = load_spec(kSpec, {{"sample.particles", "1000"}, {"triaxial.final_axial_strain", "0.04"}});
  std::vector<FabricSnapshot> snaps;
  std::vector<double> strains;
  const ShearObserver observer = [&](const Model& m, const State& s, const CurveRow& row) {
    if (row.axial_strain == 0.0 || std::abs(row.axial_strain - 0.02) < 1e-3 || row.axial_strain >= 0.04) {
      snaps.push_back(measure_fabric(m, s));
      strains.push_back(row.axial_strain);
    }
  };
  const TriaxialResult r = run_triaxial(spec, 3, {}, 1, observer);
  ASSERT_TRUE(r.ok()) << r.outcome.text();
  ASSERT_GE(snaps.size(), 3u);
  for (size_t k = 0; k < snaps.size(); ++k) {
    const FabricSnapshot& f = snaps[k];
    for (int a = 0; a < 3; ++a)
      EXPECT_NEAR(f.love_weber_pa[a][a], f.wall_stress_pa[a], 0.03 * f.wall_stress_pa[a]) << "strain " << strains[k] << " axis " << a;
    if (strains[k] < 0.015) continue;
    const Tensor3& sg = f.love_weber_pa;
    const double p = (sg[0][0] + sg[1][1] + sg[2][2]) / 3.0, q = sg[2][2] - 0.5 * (sg[0][0] + sg[1][1]);
    EXPECT_GT(q / p, 0.3) << "sheared";
    EXPECT_NEAR(f.all.rb_q_over_p, q / p, 0.10 * q / p) << "strain " << strains[k] << ": a " << f.all.a_scalar << " a_n "
                                                          << f.all.an_scalar << " a_t " << f.all.at_scalar;
    EXPECT_GT(f.all.a_scalar, 0.0);   // more contacts along the loading axis
    EXPECT_GT(f.all.an_scalar, 0.0);  // and larger normal forces there
  }
}

// Contacts by kind in a fouled sample: fines counted apart, and the coarse skeleton's fabric alone.
TEST(Fabric, FouledSampleCountsContactsByKind) {
  const TriaxialSpec spec = load_spec(kSpec, {{"sample.particles", "80"}, {"fouling.vci", "0.1"}, {"fouling.density_scale", "100"},
                                              {"triaxial.final_axial_strain", "0.003"}});
  FabricSnapshot first;
  bool seen = false;
  const ShearObserver observer = [&](const Model& m, const State& s, const CurveRow&) {
    if (!seen) first = measure_fabric(m, s, {.fine_radius_below_m = 0.02}), seen = true;
  };
  const TriaxialResult r = run_triaxial(spec, 2, {}, 1, observer);
  ASSERT_TRUE(r.ok()) << r.outcome.text();
  ASSERT_TRUE(seen);
  EXPECT_GT(first.contacts_by_kind[coarse_coarse], 0);
  EXPECT_GT(first.contacts_by_kind[coarse_fine], 0);
  EXPECT_GT(first.contacts_by_kind[fine_fine], 0);
  EXPECT_EQ(first.all.contacts, first.contacts_by_kind[0] + first.contacts_by_kind[1] + first.contacts_by_kind[2]);
  EXPECT_EQ(first.coarse.contacts, first.contacts_by_kind[coarse_coarse]);
  EXPECT_EQ(first.bodies, 80 + r.fines);
}
