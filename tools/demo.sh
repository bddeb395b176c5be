#!/bin/sh
# demo.sh BUILDDIR -- generates the default mesh and runs the main job on it.
set -e
B=${1:-build}
mkdir -p out
"$B/srstream" -f gen --base octahedron --levels 8 -o out/demo.srm
if "$B/srstream" --help | grep -q '^  analyze'; then
    "$B/srstream" analyze out/demo.srm
else
    "$B/srstream" info out/demo.srm
fi
