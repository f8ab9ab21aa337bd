// Spec validation: each class of bad input stops before anything runs, naming file, key and
// what was expected.
#include <gtest/gtest.h>

#include "spec.hpp"

#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "calibration.hpp"
#include "heap.hpp"
#include "shear_box.hpp"
#include "study_table.hpp"

using namespace demcal;

namespace {
const char* kGood = R"(
[sample]
particles = 100
diameter_m = 0.1
diameter_spread = 0.2
density_kg_m3 = 2600
[material]
young_pa = 15e6
friction_deg = 30
[triaxial]
confining_pa = 50e3
strain_rate_per_s = 0.01
final_axial_strain = 0.2
)";

std::string error_of(const std::string& text, std::vector<Override> o = {}) {
  try {
    parse_spec(text, "bad.toml", o);
  } catch (const SpecError& e) {
    return e.what();
  }
  return "";
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  text.replace(text.find(from), from.size(), to);
  return text;
}

#define EXPECT_HAS(haystack, needle) EXPECT_NE((haystack).find(needle), std::string::npos) << (haystack)
}  // namespace

TEST(Spec, GoodSpecParsesWithDefaults) {
  TriaxialSpec s = parse_spec(kGood, "good.toml");
  EXPECT_EQ(s.particles, 100);
  EXPECT_DOUBLE_EQ(s.material.young_pa, 15e6);
  EXPECT_DOUBLE_EQ(s.material.stiffness_ratio, 0.25);
  EXPECT_DOUBLE_EQ(s.compaction_friction_deg, 30.0);  // defaults to the shearing friction
  EXPECT_DOUBLE_EQ(s.servo.stress_damping, 0.25);
  EXPECT_HAS(s.canonical_toml, "stability_criterion");
}

TEST(Spec, OverridesApplyAndChangeTheCanonicalText) {
  TriaxialSpec a = parse_spec(kGood, "good.toml");
  TriaxialSpec b = parse_spec(kGood, "good.toml", {parse_override("material.friction_deg=25")});
  EXPECT_DOUBLE_EQ(b.friction_deg, 25.0);
  EXPECT_NE(a.canonical_toml, b.canonical_toml);
  // Overriding a value with the value it has is the same spec, hence the same run key.
  TriaxialSpec c = parse_spec(kGood, "good.toml", {parse_override("material.friction_deg=30")});
  EXPECT_EQ(a.canonical_toml, c.canonical_toml);
  TriaxialSpec d = parse_spec(kGood, "good.toml", {parse_override("material.friction_deg=30.0")});
  EXPECT_EQ(a.canonical_toml, d.canonical_toml);
}

TEST(Spec, UnknownKey) {
  std::string e = error_of(replaced(kGood, "young_pa", "yung_pa"));
  EXPECT_HAS(e, "bad.toml");
  EXPECT_HAS(e, "material.yung_pa");
  EXPECT_HAS(e, "young_pa");  // lists what is known
}

TEST(Spec, UnknownSection) { EXPECT_HAS(error_of(std::string(kGood) + "[wals]\nx = 1\n"), "wals"); }

TEST(Spec, MissingRequiredKey) {
  std::string e = error_of(replaced(kGood, "confining_pa = 50e3", ""));
  EXPECT_HAS(e, "missing required key 'triaxial.confining_pa'");
  EXPECT_HAS(e, "bad.toml");
}

TEST(Spec, WrongType) {
  std::string e = error_of(replaced(kGood, "particles = 100", "particles = \"many\""));
  EXPECT_HAS(e, "sample.particles");
  EXPECT_HAS(e, "expected an integer");
  EXPECT_HAS(error_of(replaced(kGood, "particles = 100", "particles = 100.5")), "expected an integer");
}

TEST(Spec, NegativeStiffness) {
  std::string e = error_of(replaced(kGood, "young_pa = 15e6", "young_pa = -15e6"));
  EXPECT_HAS(e, "material.young_pa");
  EXPECT_HAS(e, "> 0");
}

TEST(Spec, FrictionOutsideRange) {
  EXPECT_HAS(error_of(replaced(kGood, "friction_deg = 30", "friction_deg = 95")), "[0, 90]");
  EXPECT_HAS(error_of(replaced(kGood, "friction_deg = 30", "friction_deg = -1")), "material.friction_deg");
}

TEST(Spec, SpreadOfOneOrMore) {
  std::string e = error_of(replaced(kGood, "diameter_spread = 0.2", "diameter_spread = 1.0"));
  EXPECT_HAS(e, "sample.diameter_spread");
  EXPECT_HAS(e, "[0, 1)");
}

TEST(Spec, SyntaxErrorNamesLine) {
  std::string e = error_of(replaced(kGood, "particles = 100", "particles = = 100"));
  EXPECT_HAS(e, "bad.toml:3:");
}

TEST(Spec, MixtureNeedsAFineDiameter) {
  EXPECT_HAS(error_of(replaced(kGood, "particles = 100", "particles = 100\nfine_mass_fraction = 0.3")),
             "sample.fine_diameter_m");
}

TEST(Spec, BadOverrides) {
  EXPECT_HAS(error_of(kGood, {parse_override("material.nope=3")}), "material.nope");
  EXPECT_HAS(error_of(kGood, {parse_override("material.young_pa=-1")}), "material.young_pa");
  EXPECT_THROW(parse_override("material.young_pa"), SpecError);
}

TEST(Spec, MissingFile) {
  try {
    load_spec("/nonexistent/spec.toml");
    FAIL();
  } catch (const SpecError& e) {
    EXPECT_HAS(std::string(e.what()), "/nonexistent/spec.toml");
  }
}

TEST(Spec, ShippedSpecsAreValid) {
  EXPECT_NO_THROW(load_spec(DEMCAL_SOURCE_DIR "/experiments/jimenez/clean_ballast.toml"));
  EXPECT_NO_THROW(load_spec(DEMCAL_SOURCE_DIR "/experiments/kumara/gravel_sand_30.toml"));
  EXPECT_NO_THROW(load_spec(DEMCAL_SOURCE_DIR "/experiments/kumara/spheres.toml"));
  EXPECT_NO_THROW(load_spec(DEMCAL_SOURCE_DIR "/experiments/kumara/clumps.toml"));
}

// `demcal keys` lists every key of every section, and exactly the keys each section's parser
// accepts: the parser's own list (in its unknown-key message) is compared with the listing.
TEST(Spec, KeysListingMatchesEveryParser) {
  std::set<std::string> listed;
  std::istringstream lines(describe_spec_keys() + describe_study_keys() + describe_heap_keys() + describe_shear_box_keys() +
                           describe_calibration_keys());
  for (std::string line; std::getline(lines, line);) listed.insert(line.substr(0, line.find(' ')));
  auto known_from = [](const std::string& message, const std::string& section) {
    const std::string marker = "known in [" + section + "]: ";
    const auto at = message.find(marker);
    EXPECT_NE(at, std::string::npos) << message;
    std::set<std::string> keys;
    std::istringstream list(message.substr(at + marker.size(), message.find(')', at) - at - marker.size()));
    for (std::string k; std::getline(list, k, ',');) keys.insert(section + "." + k.substr(k.find_first_not_of(' ')));
    return keys;
  };
  const std::string path = (std::filesystem::temp_directory_path() / "demcal_keys_test.toml").string();
  auto error_of = [&](const std::string& section, auto parse) {
    std::ofstream(path) << kGood << "\n[" << section << "]\nno_such_key = 1\n";
    try {
      parse();
    } catch (const SpecError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  std::set<std::string> parsed;
  for (const char* section : {"sample", "material", "triaxial", "servo", "bonds", "fouling", "simulator", "numerics"}) {
    if (std::string(section) == "sample" || std::string(section) == "material" || std::string(section) == "triaxial") {
      // kGood already has these tables: add the key through --set instead.
      try {
        parse_spec(kGood, "<text>", {{std::string(section) + ".no_such_key", "1"}});
        ADD_FAILURE() << section;
      } catch (const SpecError& e) {
        for (const std::string& k : known_from(e.what(), section)) parsed.insert(k);
      }
      continue;
    }
    for (const std::string& k : known_from(error_of(section, [&] { load_spec(path); }), section)) parsed.insert(k);
  }
  for (const std::string& k : known_from(error_of("study", [&] { load_study_defaults(path); }), "study")) parsed.insert(k);
  for (const std::string& k : known_from(error_of("heap", [&] { load_heap_options(path, {}); }), "heap")) parsed.insert(k);
  for (const std::string& k : known_from(error_of("shear_box", [&] { load_shear_box_options(path, {}); }), "shear_box"))
    parsed.insert(k);
  for (const std::string& k : known_from(error_of("calibration", [&] { load_calibration_table(path); }), "calibration"))
    parsed.insert(k);
  EXPECT_EQ(listed, parsed);
  // 64 keys of the triaxial spec (13 of [fouling], 4 of [simulator]), 4 of [study], 7 of [heap], 7 of [shear_box], 7 of [calibration]
  EXPECT_EQ(listed.size(), 89u);
  std::filesystem::remove(path);
}

// Every key `demcal keys` lists is fed back to its parser: at its listed default (or an example) it
// is accepted, unless another key forbids it (listed below, and then refused), and a value of the
// wrong type is refused with a message that names the key and what was expected, not as an unknown key.
TEST(Spec, EveryListedKeyIsReadByItsParser) {
  const std::string dir = (std::filesystem::temp_directory_path() / "demcal_keys_fed_back").string();
  std::filesystem::create_directories(dir);
  std::ofstream(dir + "/lab.csv") << "axial_strain,q_pa\n0.01,1000\n0.02,1500\n";
  const std::string path = dir + "/spec.toml";
  struct Listed {
    std::string section, key, fallback;  // fallback: the listed default's TOML text, "" when none is listed
    bool numeric;                        // listed as a number or an integer
  };
  std::vector<Listed> keys;
  std::istringstream lines(describe_spec_keys() + describe_study_keys() + describe_heap_keys() + describe_shear_box_keys() +
                           describe_calibration_keys());
  for (std::string line; std::getline(lines, line);) {
    const std::string dotted = line.substr(0, line.find(' '));
    const auto at = line.find("  default ");
    std::string fallback;
    if (at != std::string::npos) fallback = line.substr(at + 10, line.find("  ", at + 10) - at - 10);
    const std::string range = line.substr(dotted.size() + 2);
    const bool numeric = range.rfind("a number", 0) == 0 || range.rfind("an integer", 0) == 0;
    keys.push_back({dotted.substr(0, dotted.find('.')), dotted.substr(dotted.find('.') + 1), fallback, numeric});
  }
  // Values for the keys that list no default, and the keys whose default is refused beside kGood
  // for a reason of another key (each named).
  const std::map<std::string, std::string> example = {
      {"study.sizes", "[500, 1000]"},
      {"study.seeds", "4"},
      {"calibration.parameters", "[{ name = \"material.friction_deg\", lower = 10.0, upper = 40.0 }]"},
      {"calibration.targets", "[{ file = \"lab.csv\", confining_pa = 50e3 }]"},
  };
  const std::map<std::string, std::string> refused_beside_kgood = {
      {"sample.clump_choice", "needs several templates"},
      {"sample.clump_placement", "needs shape = \"clump\""},
      {"material.poisson_ratio", "is read by hertz_mindlin, not linear"},
      {"material.rolling_stiffness_nm_per_rad", "is read by yade_mindlin, not relative"},
  };
  // [bonds] is read for grains with asperities only.
  const std::string asperities = DEMCAL_SOURCE_DIR "/experiments/mcdowell/bond_calibration.toml";
  auto parse_with = [&](const std::string& section, const Override& o) {
    if (section == "bonds") return load_spec(asperities, {o});
    return parse_spec(kGood, "<text>", {o});
  };
  auto load_section = [&](const std::string& section) {
    if (section == "study") (void)load_study_defaults(path);
    else if (section == "heap") (void)load_heap_options(path, {});
    else if (section == "shear_box") (void)shear_box_canonical_toml(load_shear_box_options(path, {}));
    else if (section == "calibration") (void)load_calibration_table(path);
    else (void)load_spec(path);
  };
  auto message_of = [&](const std::string& section) {
    try {
      load_section(section);
    } catch (const SpecError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  size_t fed = 0;
  for (const Listed& k : keys) {
    const std::string dotted = k.section + "." + k.key;
    const bool triaxial = k.section != "study" && k.section != "heap" && k.section != "shear_box" && k.section != "calibration";
    std::string value = example.count(dotted) ? example.at(dotted) : k.fallback;
    if (value.empty() || value.rfind("the value of", 0) == 0 || value.rfind(":", 0) == 0) value = "";
    if (refused_beside_kgood.count(dotted)) {
      EXPECT_THROW(parse_with(k.section, {dotted, value}), SpecError) << dotted << " " << refused_beside_kgood.at(dotted);
    } else if (!value.empty()) {
      if (triaxial) {
        EXPECT_NO_THROW(parse_with(k.section, {dotted, value})) << dotted << " = " << value;
      } else {
        std::ofstream(path) << kGood << "\n[" << k.section << "]\n" << k.key << " = " << value << "\n";
        EXPECT_EQ(message_of(k.section), "") << dotted << " = " << value;
        ++fed;
      }
    }
    // The wrong type: a string where a number is expected, a number where anything else is.
    const std::string wrong = k.numeric ? "\"seven\"" : "7";
    std::string message;
    if (triaxial) {
      try {
        parse_with(k.section, {dotted, wrong});
      } catch (const SpecError& e) {
        message = e.what();
      }
    } else {
      std::ofstream(path) << kGood << "\n[" << k.section << "]\n" << k.key << " = " << wrong << "\n";
      message = message_of(k.section);
    }
    EXPECT_NE(message.find(dotted), std::string::npos) << dotted << ": " << message;
    EXPECT_NE(message.find("expected"), std::string::npos) << dotted << ": " << message;
    EXPECT_EQ(message.find("unknown key"), std::string::npos) << dotted << ": " << message;
  }
  EXPECT_EQ(fed, 25u);  // every option-table key: 4 of [study], 7 of [heap], 7 of [shear_box], 7 of [calibration]
  std::filesystem::remove_all(dir);
}
