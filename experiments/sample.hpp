#pragma once
// Sample preparation, shared by the triaxial test, the heap and the shear box: the grains' sizes
// and shapes drawn from the spec, a loose cloud (or grains inserted into a box), the State, and the
// Model that goes with them (law, time step, skin). Nothing here steps the engine.
#include <cstdint>
#include <string>
#include <vector>

#include "engine.hpp"
#include "spec.hpp"

namespace demcal {

// A sample the spec cannot give (a cloud that cannot be placed, grains that start outside the cell,
// bonds so stiff that the run could not finish): bad input, refused before any step, never stored.
struct SampleError : SpecError {
  using SpecError::SpecError;
};

// Asperity bonds may shorten the contacts' time step at most this many times (McDowell & Li's
// calibrated bonds on their grains: 1.3); beyond it the sample is refused (SampleError).
constexpr double kMaxBondTimeStepRatio = 10.0;

// The Model a spec describes; the time step needs the sample's smallest radius.
Model build_model(const TriaxialSpec& spec, const std::vector<double>& radii);

// The loose cloud and State of the test before compression (for tests and benchmarks). Throws
// SampleError naming the keys to change when the spec cannot give a sample that runs.
State prepare_sample(const TriaxialSpec& spec, uint64_t seed, Model& model_out);

// Sample building, shared with other protocols. Clouds are drawn for spheres `inflation` times the
// grains' equal-volume spheres: 1, or with clump_placement = "insert" the clump's bounding sphere.
double cloud_inflation(const TriaxialSpec& spec);
// Spheres, or clumps (with their asperities and bonds) of the cloud spheres' volumes after
// deflation; sets the Model (time step from the smallest sphere and the bonds). grain_radii: the
// grains' equal-volume radii in the order they were drawn (the sphere Model is built from them).
// orientations: the clumps', or null to draw them at random. Throws SampleError when asperity bonds
// would cut the contacts' time step more than kMaxBondTimeStepRatio times (every protocol).
// templates: the clumps' (their indices in spec.clumps), or null to choose them by grain_templates.
State state_from_cloud(const TriaxialSpec& spec, const std::vector<double>& grain_radii, Cloud cloud, double inflation,
                       uint64_t seed, Model& model_out, const std::vector<Quaternion>* orientations = nullptr,
                       const std::vector<uint32_t>* templates = nullptr);
// The spec's grains of these equal-volume radii inserted at random into the box [0, box_m]
// (random_box_cloud: no overlaps, clumps by their own spheres, each of its grain_templates
// template), shifted by offset_m, as a State with its Model. Throws SampleError "cannot build
// <what> ... (<remedy>)" when they do not fit, and as state_from_cloud does.
State grains_in_box(const TriaxialSpec& spec, const std::vector<double>& radii, Vec3 box_m, Vec3 offset_m, uint64_t seed,
                    Model& model_out, const std::string& what, const std::string& remedy);
// Which template of spec.clumps each grain of these equal-volume radii takes: the first with one
// template; from a library by sample.clump_choice ("random": uniformly, from the seed's own
// stream; "nearest_size": by equal-volume diameter on a log scale).
std::vector<uint32_t> grain_templates(const TriaxialSpec& spec, const std::vector<double>& grain_radii, uint64_t seed);
}  // namespace demcal
