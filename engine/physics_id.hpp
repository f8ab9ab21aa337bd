#pragma once
// The physics id: the name of the numbers this build produces. It is part of every run key, so a
// run database never hands a build the runs of other physics (DESIGN.md's run cache).
//
// The rule (Box2D's determinism test is the model): the golden runs of tests/test_golden.cpp are
// short runs of every physics path (sphere triaxial test into the shear, mixture, clump, asperity
// bonds, rolling resistance, heap, fouled samples, a grain library drawn to a grading, a tall cell,
// the shear box); their state hashes are pinned below. When a change alters any of them, ctest
// fails and prints the new hashes; then the change alters stored results, and the same commit bumps
// kPhysicsId and pins the new hashes beside it. A change that keeps every hash keeps the id, so a
// refactor keeps the database's runs.
namespace demcal {

// History: physics-1, the first pinned hashes (commit 7d66f3b); physics-2, replace-placed clumps
// start inside walls that hold every sphere (only the clump golden run moved). The contact-law
// registry kept every hash; the hertz_mindlin run was added with the law (no stored run changed).
// Threads inside a run (forces.cpp) keep every hash at every thread count. The fouled run was pinned
// when the fines' own material came (its curves checked byte-equal to the build before); the
// fines_own_material run was added with it. Rolling resistance as a sub-model of both laws kept every
// hash; the hertz_mindlin_rolling and hertz_mindlin_yade_rolling runs were added with it.
// The grain_library_grading, height_ratio and shear_box runs were pinned on paths whose code was
// already there (no stored run changed).
inline constexpr const char* kPhysicsId = "physics-2";

struct GoldenHash {
  const char* run;
  const char* xxh3_128;  // of the golden run's final state, 32 hex digits
};

inline constexpr GoldenHash kGoldenHashes[] = {
    {"sphere_triaxial", "7743bed30d06459572b56817dbeaa2a0"},
    {"binary_mixture", "131c95ff3b8aa6e7555fa9228fc5ff06"},
    {"clump", "562f9773cf4e655d0cf3ab1be7b5a982"},
    {"asperity_bonds", "859e7df54c89b3b570eee1dc74196224"},
    {"rolling_resistance", "188d706ae24266b272df9008f05a61b0"},
    {"heap", "1f05f1490f3d19e49adcbacdc5e6cac3"},
    {"hertz_mindlin", "c04234718f4a8938e96e1ae8b51633fc"},
    {"fouled", "08cb651822a5c1cf03ddfdaa4f8b222d"},
    {"fines_own_material", "63045dc1adabc659efd41b5d24527cff"},
    {"hertz_mindlin_rolling", "3e99eb41ac70fa96da04986105ef1ff0"},
    {"hertz_mindlin_yade_rolling", "389bcbd3e124d88e45595c5a763123a5"},
    {"grain_library_grading", "b927b543798442c871cce2fb0607b164"},
    {"height_ratio", "858a253b25a66822e188b64da0a47db6"},
    {"shear_box", "a909478a8d31da74fa9588ba8905ca8a"},
};

}  // namespace demcal
