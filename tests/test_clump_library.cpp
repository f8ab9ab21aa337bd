// A library of clump templates in one sample (sample.clump_template = "a, b, ..."): the spec reads
// every template into the canonical text, one template keeps its old canonical text, each grain
// takes a template by sample.clump_choice (uniformly at random, or the nearest in size), and the
// sample's clumps are built from the templates chosen, with the grains' volumes. A sieve table
// (sample.grading) gives the sizes by mass.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <fstream>
#include <set>
#include <sstream>

#include "shear_box.hpp"
#include "spec.hpp"
#include "triaxial.hpp"
#include "vec3.hpp"

using namespace demcal;

namespace {
const std::string kSpheres = DEMCAL_SOURCE_DIR "/experiments/jimenez/clean_ballast.toml";
const std::string kLibrary = "ngo_ballast_1, ngo_ballast_2, ngo_ballast_3, ngo_ballast_4, ngo_ballast_5, ngo_ballast_6";

// Each template's mass properties take a voxel integration: a spec is read once per choice and size.
const TriaxialSpec& library_spec(const std::string& choice, long particles = 60) {
  static std::map<std::pair<std::string, long>, TriaxialSpec> read;
  const auto key = std::make_pair(choice, particles);
  if (read.count(key)) return read.at(key);
  std::vector<Override> o = {{"sample.shape", "\"clump\""}, {"sample.clump_template", "\"" + kLibrary + "\""},
                             {"sample.particles", std::to_string(particles)}, {"sample.diameter_m", "0.033"},
                             {"sample.diameter_spread", "0.6"}};
  if (!choice.empty()) o.push_back({"sample.clump_choice", "\"" + choice + "\""});
  return read.emplace(key, load_spec(kSpheres, o)).first->second;
}

double own_diameter(const TriaxialSpec& s, size_t t) {
  return std::cbrt(6.0 * s.clumps.properties[t].volume_m3 / kPi);
}
}  // namespace

TEST(ClumpLibrary, TheSpecReadsEveryTemplateAndKeepsOneTemplatesText) {
  const TriaxialSpec& lib = library_spec("nearest_size");
  ASSERT_EQ(lib.clumps.size(), 6u);
  size_t geometry_lines = 0;
  for (size_t at = 0; (at = lib.canonical_toml.find("# clump template geometry", at)) != std::string::npos; ++at) ++geometry_lines;
  EXPECT_EQ(geometry_lines, 6u);
  EXPECT_NE(lib.canonical_toml.find("clump_choice"), std::string::npos);
  // One template: no clump_choice in the canonical text, which is the text it had before libraries.
  const TriaxialSpec one = load_spec(kSpheres, {{"sample.shape", "\"clump\""}, {"sample.clump_template", "\"ngo_ballast_3\""}});
  EXPECT_EQ(one.clumps.size(), 1u);
  EXPECT_EQ(one.canonical_toml.find("clump_choice"), std::string::npos);
  // The choice differs: a different experiment.
  EXPECT_NE(library_spec("random").canonical_toml, lib.canonical_toml);
}

TEST(ClumpLibrary, BadListsAndChoicesAreRefusedByName) {
  auto refused = [](const std::vector<Override>& o, const std::string& needle) {
    try {
      load_spec(kSpheres, o);
      ADD_FAILURE() << "accepted: " << needle;
    } catch (const SpecError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  refused({{"sample.shape", "\"clump\""}, {"sample.clump_template", "\"ngo_ballast_1,,ngo_ballast_2\""}}, "an empty name");
  refused({{"sample.shape", "\"clump\""}, {"sample.clump_template", "\"ngo_ballast_1,no_such_grain\""}}, "no_such_grain");
  refused({{"sample.shape", "\"clump\""}, {"sample.clump_template", "\"ngo_ballast_1\""}, {"sample.clump_choice", "\"random\""}},
          "sample.clump_choice");
  refused({{"sample.shape", "\"clump\""}, {"sample.clump_template", "\"ngo_ballast_1,ngo_ballast_2\""},
           {"sample.clump_choice", "\"largest\""}},
          "sample.clump_choice");
}

TEST(ClumpLibrary, GrainsTakeTheNearestTemplateInSizeOrOneAtRandom) {
  const TriaxialSpec& nearest = library_spec("nearest_size");
  // A grain at a template's own size takes that template; one between two sizes the nearer (log scale).
  for (size_t t = 0; t < nearest.clumps.size(); ++t) {
    const std::vector<uint32_t> pick = grain_templates(nearest, {0.5 * own_diameter(nearest, t) * 1.01}, 1);
    EXPECT_EQ(pick[0], t);
  }
  const double d1 = own_diameter(nearest, 0), d2 = own_diameter(nearest, 1);
  EXPECT_EQ(grain_templates(nearest, {0.5 * std::sqrt(d1 * d2) * 0.99}, 1)[0], 0u);
  EXPECT_EQ(grain_templates(nearest, {0.5 * std::sqrt(d1 * d2) * 1.01}, 1)[0], 1u);
  // At random: every template, each about a sixth of 3000 grains (binomial sd about 20).
  const TriaxialSpec& random = library_spec("random");
  const std::vector<double> radii(3000, 0.0165);
  std::map<uint32_t, int> count;
  for (uint32_t t : grain_templates(random, radii, 7)) ++count[t];
  ASSERT_EQ(count.size(), 6u);
  for (const auto& [t, c] : count) EXPECT_NEAR(c, 500, 100) << "template " << t;
  EXPECT_EQ(grain_templates(random, radii, 7), grain_templates(random, radii, 7));
  EXPECT_NE(grain_templates(random, radii, 7), grain_templates(random, radii, 8));
}

// The sample's clumps have the spheres of the templates chosen for their grains, and the grains' volumes.
TEST(ClumpLibrary, TheSampleIsBuiltFromTheTemplatesChosen) {
  const TriaxialSpec& spec = library_spec("nearest_size", 80);
  Model model;
  const State s = prepare_sample(spec, 3, model);
  ASSERT_EQ(s.clumps.size(), 80u);
  std::map<size_t, int> members_seen;
  for (size_t k = 0; k < s.clumps.size(); ++k) ++members_seen[s.clumps.member_start[k + 1] - s.clumps.member_start[k]];
  std::map<size_t, int> templates_used;  // by sphere count, which differs between the six grains
  std::map<size_t, size_t> spheres_of;
  for (size_t t = 0; t < spec.clumps.size(); ++t) spheres_of[t] = spec.clumps.shapes[t].radius_m.size();
  std::set<size_t> counts;
  for (const auto& [t, n] : spheres_of) counts.insert(n);
  ASSERT_GE(counts.size(), 3u) << "the library's grains should differ in sphere count";
  EXPECT_GE(members_seen.size(), 3u) << "a sample over 13-53 mm should use several templates";
  for (const auto& [n, c] : members_seen) EXPECT_TRUE(counts.count(n)) << n << " spheres is no template's count";
  // The solid volume is the grains' equal-volume spheres, whatever template each took.
  Rng size_rng(3, RngStream::sizes);
  const std::vector<double> radii = sample_radii(spec.sizes, 80, size_rng);
  double volume = 0;
  for (double r : radii) volume += 4.0 / 3.0 * kPi * r * r * r;
  EXPECT_NEAR(s.solid_volume_m3, volume, 1e-12 * volume);
}

// sample.grading: sizes drawn to a sieve table by mass (log-linear between sieves), the spec's
// checks, and its D50 as sample.diameter_m.
namespace {
// The mass fraction of grains finer than d.
double mass_passing(const std::vector<double>& radii, double d) {
  double below = 0, all = 0;
  for (double r : radii) {
    const double m = r * r * r;
    all += m;
    if (2.0 * r < d) below += m;
  }
  return below / all;
}
}  // namespace

TEST(Grading, SizesFollowTheSieveTableByMass) {
  SizeDistribution g;
  g.grading = {{0.0132, 0.0}, {0.019, 0.1}, {0.0265, 0.35}, {0.0375, 0.75}, {0.053, 1.0}};
  Rng rng(11, RngStream::sizes);
  const std::vector<double> r = sample_radii(g, 40000, rng);
  ASSERT_EQ(r.size(), 40000u);
  for (double x : r) {
    EXPECT_GE(2.0 * x, 0.0132);
    EXPECT_LE(2.0 * x, 0.053);
  }
  // At every sieve and half-way (log) between them, the mass passing is the table's (log-linear).
  for (size_t k = 0; k + 1 < g.grading.size(); ++k) {
    const auto [d0, p0] = g.grading[k];
    const auto [d1, p1] = g.grading[k + 1];
    EXPECT_NEAR(mass_passing(r, d1), p1, 0.015) << "sieve " << d1;
    EXPECT_NEAR(mass_passing(r, std::sqrt(d0 * d1)), 0.5 * (p0 + p1), 0.015) << "between " << d0 << " and " << d1;
  }
}

TEST(Grading, TheSpecTakesItsD50AndRefusesWhatContradictsIt) {
  const std::string table = "[[0.0132, 0.0], [0.0265, 0.5], [0.053, 1.0]]";
  const std::vector<Override> base = {{"sample.grading", table}};
  // clean_ballast.toml sets diameter_m and its spread: they go, the grading gives the sizes.
  auto with_grading = [&](std::vector<Override> extra) {
    std::ifstream in(kSpheres);
    std::stringstream text;
    for (std::string line; std::getline(in, line);)
      if (line.rfind("diameter_m", 0) != 0 && line.rfind("diameter_spread", 0) != 0) text << line << "\n";
    extra.insert(extra.begin(), base.begin(), base.end());
    return parse_spec(text.str(), "graded.toml", extra);
  };
  const TriaxialSpec s = with_grading({});
  EXPECT_NEAR(s.sizes.diameter_m, 0.0265, 1e-15);
  EXPECT_EQ(s.sizes.grading.size(), 3u);
  EXPECT_NE(s.canonical_toml.find("grading"), std::string::npos);
  EXPECT_EQ(s.canonical_toml.find("\ndiameter_spread"), std::string::npos);  // not fine_diameter_spread
  EXPECT_EQ(load_spec(kSpheres).canonical_toml.find("grading"), std::string::npos);  // no grading: the text it had
  auto refused = [&](std::vector<Override> extra, const std::string& needle) {
    try {
      with_grading(extra);
      ADD_FAILURE() << "accepted: " << needle;
    } catch (const SpecError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  refused({{"sample.diameter_m", "0.03"}}, "sample.diameter_m");
  refused({{"sample.grading", "[[0.02, 0.0], [0.01, 1.0]]"}}, "ascending");
  refused({{"sample.grading", "[[0.01, 0.0], [0.02, 0.9]]"}}, "1 passing the last");
  refused({{"sample.grading", "[[0.01, 0.2], [0.02, 1.0]]"}}, "0 passing the first");
  refused({{"sample.grading", "[[0.01, 0.0], [0.02, 0.6], [0.03, 0.5], [0.04, 1.0]]"}}, "not to fall");
  refused({{"sample.grading", "[[0.01, 0.0, 3], [0.02, 1.0]]"}}, "row 1");
  refused({{"sample.fine_mass_fraction", "0.2"}, {"sample.fine_diameter_m", "0.005"}}, "sample.fine_mass_fraction");
}

// Ngo's six grains drawn to a ballast grading, each grain the template nearest its size.
TEST(Grading, ALibrarySampleToAGrading) {
  std::ifstream in(kSpheres);
  std::stringstream text;
  for (std::string line; std::getline(in, line);)
    if (line.rfind("diameter_m", 0) != 0 && line.rfind("diameter_spread", 0) != 0) text << line << "\n";
  const TriaxialSpec spec = parse_spec(text.str(), "graded.toml",
                                       {{"sample.shape", "\"clump\""}, {"sample.clump_template", "\"" + kLibrary + "\""},
                                        {"sample.clump_choice", "\"nearest_size\""}, {"sample.particles", "60"},
                                        {"sample.grading", "[[0.0132, 0.0], [0.019, 0.1], [0.0375, 0.6], [0.053, 1.0]]"}});
  Model model;
  const State s = prepare_sample(spec, 5, model);
  EXPECT_EQ(s.clumps.size(), 60u);
  Rng size_rng(5, RngStream::sizes);
  const std::vector<double> radii = sample_radii(spec.sizes, 60, size_rng);
  double volume = 0;
  for (double r : radii) volume += 4.0 / 3.0 * kPi * r * r * r;
  EXPECT_NEAR(s.solid_volume_m3, volume, 1e-12 * volume);
}
