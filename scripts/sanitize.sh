#!/usr/bin/env bash
# The sanitizer job of CI: the whole ctest suite (unit tests and the CLI scripts) built with
# AddressSanitizer and UndefinedBehaviorSanitizer in build-asan/. Any report fails the job. The
# 200-truth coverage tests (sbc_*) are statistics, not memory: here they run the same code on 20
# truths each (5 with conditions) and only report (20 truths are too few for the gate; a sanitizer report still fails).
set -euo pipefail
cd "$(dirname "$0")/.."
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1
export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
cmake -S . -B build-asan -DDEMCAL_SANITIZE=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo
cmake --build build-asan -j2
ctest --test-dir build-asan --output-on-failure -j2 -E '^sbc_|^mpi_'
# Open MPI's components are unloaded before LeakSanitizer looks, so their allocations at start-up
# show as leaks of "<unknown module>" that no suppression can name: the MPI tests run with every
# check but the leak check (the code they reach beyond mpi_dispatch.cpp is leak-checked above).
# (Listed into a variable first: `ctest | grep -q` under pipefail fails when grep exits early and
# ctest gets SIGPIPE, which skipped these tests silently.)
mpi_tests=$(ctest --test-dir build-asan -N -L mpi)
if [[ $mpi_tests == *mpi_* ]]; then
  ASAN_OPTIONS="$ASAN_OPTIONS:detect_leaks=0" ctest --test-dir build-asan --output-on-failure -L mpi
fi
build-asan/tests/demcal_sbc --truths 20 --report-only
build-asan/tests/demcal_sbc --truths 20 --negative-control --report-only
build-asan/tests/demcal_sbc --truths 5 --conditions --report-only
