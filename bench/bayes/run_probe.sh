#!/usr/bin/env bash
# Builds and runs the OpenTURNS probes of the Bayesian method's design (needs libopenturns-dev and libeigen3-dev):
# noisy kriging against the textbook GP posterior, Metropolis-Hastings against an analytic posterior.
set -euo pipefail
cd "$(dirname "$0")"
for probe in ot_kriging_probe ot_mcmc_probe; do
  out="${TMPDIR:-/tmp}/demcal_$probe"
  g++ -std=c++17 -O2 "$probe.cpp" -o "$out" $(pkg-config --cflags eigen3) -I/usr/include/openturns -lOT
  echo "== $probe"
  "$out" 2> /dev/null
done
