#!/bin/sh
# make-seeds.sh SRSTREAM -- regenerates the valid seeds of fuzz/corpus/ with
# the CLI (run after a format change; the hand-written malformed seeds and
# fuzz/regress/ are kept). Each seed stays well under 20 KB.
set -e
S=${1:?usage: fuzz/make-seeds.sh path/to/srstream}
cd "$(dirname "$0")/corpus"
t=$(mktemp -d); trap 'rm -rf "$t"' EXIT
$S -q gen --base tetrahedron --levels 1 -o "$t/tet1.srm"
$S -q gen --base octahedron --levels 2 --f32 -o "$t/oct2f32.srm"
$S -q gen --base torus --levels 1 --zstd -o "$t/torus1z.srm"
$S -q gen --base disk --levels 2 --faces-per-block 1 -o "$t/disk2.srm"
$S -q gen --base bipyramid:7 --levels 1 --refine butterfly --detail -o "$t/bip7.srm"
$S -q gen --base icosahedron --levels 1 --zstd=1 --faces-per-block 3 -o "$t/ico1z.srm"
$S -q export "$t/disk2.srm" --level 2 -o "$t/disk2.obj"
$S -q export "$t/tet1.srm" --level 1 -o "$t/tet1.ply"
$S -q export "$t/oct2f32.srm" -o "$t/oct2.off"
$S -q export "$t/torus1z.srm" --binary -o "$t/torus1b.ply"
$S -q export "$t/bip7.srm" -o "$t/bip7.obj"
$S -q export "$t/tet1.srm" -o "$t/tet1.off"
$S -q export "$t/ico1z.srm" -o "$t/ico1.ply"
$S -q import "$t/disk2.obj" -o "$t/disk2imp.srm"
$S -q import "$t/tet1.ply" --zstd -o "$t/tet1impz.srm"
$S -q import "$t/oct2.off" --levels 1 --f32 -o "$t/oct2imp.srm"
mkdir -p obj ply off srm import
cp "$t/disk2.obj" "$t/bip7.obj" obj/
cp "$t/tet1.ply" "$t/torus1b.ply" "$t/ico1.ply" ply/
cp "$t/oct2.off" "$t/tet1.off" off/
cp "$t"/*.srm srm/
cp "$t/bip7.obj" "$t/tet1.ply" "$t/torus1b.ply" "$t/tet1.off" "$t/disk2.obj" import/
# damaged containers
head -c 3000 "$t/disk2.srm" > srm/trunc_disk2.srm
python3 - "$t/tet1.srm" <<'PY'
import sys
d = bytearray(open(sys.argv[1], 'rb').read())
m = bytearray(d); m[0] = 0x09; open('srm/magic_7bit.srm', 'wb').write(m)
m = bytearray(d); m[300] ^= 0xff; open('srm/flip_base.srm', 'wb').write(m)
m = bytearray(d).replace(b'\r\n', b'\n'); open('srm/crlf_damage.srm', 'wb').write(m)
PY
# .srz streams (the decode target), from the containers above
mkdir -p decode
$S -f -q encode "$t/tet1.srm" -o decode/tet1.srz
$S -f -q encode "$t/tet1.srm" --base-bits 0 -o decode/tet1_exact.srz
$S -f -q encode "$t/disk2.srm" -o "$t/disk2.srz"
cp "$t/disk2.srz" decode/disk2.srz
head -c 150 "$t/disk2.srz" > decode/disk2_head150.srz
$S -f -q encode "$t/disk2.srm" --scheme optimized -o decode/disk2_opt.srz
$S -f -q encode "$t/bip7.srm" -o decode/bip7.srz
$S -f -q encode "$t/oct2imp.srm" -o decode/oct2imp.srz
$S -f -q encode "$t/torus1z.srm" --bytes 400 -o decode/torus1_cut400.srz
$S -f -q encode "$t/ico1z.srm" --base-bits 6 -o decode/ico1_bits6.srz
# several blocks (a split below level 1) and layers, within a budget; lag 0
$S -q gen --base octahedron --levels 7 -o "$t/oct7.srm"
$S -f -q encode "$t/oct7.srm" --bytes 6000 -o decode/oct7_bytes6000.srz
# small blocks: context priors in the block table
$S -f -q encode "$t/oct7.srm" --block-coefs 64 --bytes 6000 -o decode/oct7_blocks64.srz
$S -f -q encode "$t/disk2.srm" --tangent-lag 0 -o decode/disk2_lag0.srz
