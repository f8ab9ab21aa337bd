#pragma once
// A temporary name beside a file that no other process or thread uses at the same time: files are
// written there and renamed over their final name, so two studies that store the same run at once
// never write into one half-finished file.
#include <unistd.h>

#include <atomic>
#include <string>

namespace demcal {

inline std::string unique_temporary_path(const std::string& path) {
  static std::atomic<unsigned long> counter{0};
  return path + ".tmp." + std::to_string(static_cast<long>(::getpid())) + "." + std::to_string(counter.fetch_add(1));
}

}  // namespace demcal
