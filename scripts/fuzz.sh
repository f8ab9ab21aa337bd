#!/usr/bin/env bash
# Coverage-guided fuzzing of every reader a user feeds (tests/fuzz/fuzz_parsers.cpp) with clang's
# libFuzzer, ASan and UBSan, from the seed corpus in tests/fuzz/corpus, for longer than the ctest
# (which replays a fixed number of mutations with any compiler). Usage: scripts/fuzz.sh [SECONDS]
# (default 300). New interesting inputs go to build-fuzz/corpus; a crash leaves crash-* there.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-300}"
pkgs=(clang libclang-rt-14-dev)
missing=(); for p in "${pkgs[@]}"; do dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p"); done
if [ ${#missing[@]} -gt 0 ]; then sudo=""; [ "$(id -u)" != 0 ] && sudo=sudo; $sudo apt-get install -y --no-install-recommends "${missing[@]}"; fi
cmake -S . -B build-fuzz -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ -DDEMCAL_FUZZ=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo
cmake --build build-fuzz -j2 --target demcal_libfuzzer
mkdir -p build-fuzz/corpus
cd build-fuzz
UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 ./tests/demcal_libfuzzer -max_total_time="$seconds" -timeout=5 -max_len=8192 \
  corpus ../tests/fuzz/corpus
