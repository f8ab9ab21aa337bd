// A libFuzzer stand-in for compilers without it: replays every file of the seed corpus, then a
// fixed number of inputs made from them by byte-level mutations (flips, insertions of bytes and of
// tokens these formats care about, deletions, duplications, splices), from a fixed seed so a
// failure repeats. Not coverage-guided: scripts/fuzz.sh runs the real libFuzzer for longer.
// Usage: demcal_fuzz CORPUS_DIR [MUTATIONS] [SEED]. Exit 1 if an input throws anything but
// SpecError or runs over 5 s (a hang); the input is saved as fuzz-failure-N in the working folder.
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

namespace {

uint64_t next(uint64_t& s) {  // splitmix64
  uint64_t z = (s += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

const char* const kTokens[] = {"=", "[", "]", "\"", "\n", ",", "#", ".", "-", "e", "1e308", "-1", "0", "nan", "inf",
                               "1e-320", "9999999999999999999", "[[", "]]", "{", "}", "'''", "\"\"\"", "\\u0000", "\r\n",
                               "sample.", "material.", "shape = \"clump\"", "axial_strain", "q_pa", "asperity", ":log", "@"};

std::string mutate(std::string s, const std::vector<std::string>& corpus, uint64_t& rng) {
  const int edits = 1 + static_cast<int>(next(rng) % 4);
  for (int k = 0; k < edits; ++k) {
    const size_t at = s.size() > 1 ? 1 + next(rng) % (s.size() - 1) : s.size();  // keep byte 0 (the reader)
    switch (next(rng) % 6) {
      case 0: if (at < s.size()) s[at] = static_cast<char>(s[at] ^ (1u << (next(rng) % 8))); break;
      case 1: s.insert(at, 1, static_cast<char>(next(rng) % 256)); break;
      case 2: s.insert(at, kTokens[next(rng) % (sizeof kTokens / sizeof *kTokens)]); break;
      case 3: if (at < s.size()) s.erase(at, 1 + next(rng) % std::min<size_t>(16, s.size() - at)); break;
      case 4: if (at < s.size()) s.insert(at, s.substr(at, 1 + next(rng) % 32)); break;
      case 5: {
        const std::string& other = corpus[next(rng) % corpus.size()];
        if (other.size() > 1) {
          const size_t from = 1 + next(rng) % (other.size() - 1);
          s = s.substr(0, at) + other.substr(from, next(rng) % 200);
        }
        break;
      }
    }
  }
  return s;
}

bool run_one(const std::string& input, long index) {
  const auto t0 = std::chrono::steady_clock::now();
  std::string error;
  try {
    LLVMFuzzerTestOneInput(reinterpret_cast<const uint8_t*>(input.data()), input.size());
  } catch (const std::exception& e) {
    error = std::string("exception other than SpecError: ") + e.what();
  } catch (...) {
    error = "unknown exception";
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (error.empty() && seconds > 5.0) error = "took " + std::to_string(seconds) + " s (a hang?)";
  if (error.empty()) return true;
  const std::filesystem::path saved = std::filesystem::current_path() / ("fuzz-failure-" + std::to_string(index));
  std::ofstream(saved, std::ios::binary) << input;
  std::fprintf(stderr, "FAIL: input %ld (saved as %s): %s\n", index, saved.c_str(), error.c_str());
  return false;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s CORPUS_DIR [MUTATIONS] [SEED]\n", argv[0]);
    return 2;
  }
  const std::filesystem::path dir(argv[1]);
  const long mutations = argc > 2 ? std::atol(argv[2]) : 2000;
  uint64_t rng = argc > 3 ? std::strtoull(argv[3], nullptr, 10) : 1;
  std::vector<std::string> corpus;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    std::ifstream in(entry.path(), std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();
    corpus.push_back(text.str());
  }
  if (corpus.empty()) {
    std::fprintf(stderr, "%s: no seed inputs\n", dir.c_str());
    return 2;
  }
  std::sort(corpus.begin(), corpus.end());  // directory order is not fixed
  long failures = 0, index = 0;
  for (const std::string& seed : corpus) failures += !run_one(seed, index++);
  for (long k = 0; k < mutations; ++k) failures += !run_one(mutate(corpus[next(rng) % corpus.size()], corpus, rng), index++);
  std::printf("fuzz: %zu seeds and %ld mutations, %ld failures\n", corpus.size(), mutations, failures);
  return failures ? 1 : 0;
}
