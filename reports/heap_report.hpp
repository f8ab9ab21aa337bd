#pragma once
// Outputs of `demcal heap`: heap.json (angle and the heap's measures), profile.csv (the surface
// rings, which of them the flank fit used), spheres.csv (every grain sphere at rest), and heap.svg
// (the surface with the fitted flank, over a side view of the grains) drawn by heap.gp.
#include <string>

#include "heap.hpp"

namespace demcal {

// command: the command line that reproduces the run (printed in heap.json and on the plot script).
void write_heap_outputs(const std::string& dir, const HeapResult& result, const std::string& command, bool plot);

}  // namespace demcal
