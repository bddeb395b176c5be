#!/bin/sh
# run.sh BUILDDIR -- every benchmark, in order. Prints figures and the machine.
cd "$(dirname "$0")/.." || exit 1
export B=${1:-build}
for b in bench/bench_*.sh; do sh "$b"; echo; done
