# cli_import_mem.sh -- `import --mem`: a mesh whose import needs more than the
# budget goes out of core and writes the .srm the in-memory import writes,
# byte for byte, for shuffled OBJ, binary and ASCII PLY and OFF, from a file
# and from stdin, and for the shared meshes as given and shuffled; at --mem
# 16M a shuffled mesh of 1 M vertices peaks near the budget; a truncated
# file, a face index out of range at the end of a shuffled file, refused
# temporary writes and a missing $TMPDIR fail with one line, exit 1, no
# output and no temporary file left.
. "$(dirname "$0")/clitest.sh"

mkdir -p "$T/tmp"
export TMPDIR="$T/tmp"
big=9
if [ -n "$san" ]; then big=7; fi

# same bytes: IN [format] -- at the default budget and at 1M (out of core
# from 4096 vertices)
same() {
    n=$1; shift
    "$SRS" import -f "$@" -o "$T/ram.srm" 2>/dev/null || { fail "$n: in memory"; return; }
    "$SRS" import --mem 1M "$@" -o "$T/ooc.srm" 2>"$T/err" || { fail "$n: out of core: $(head -c 300 "$T/err")"; return; }
    if cmp -s "$T/ram.srm" "$T/ooc.srm"; then ok "$n: same .srm out of core"; else fail "$n: the .srm differ"; fi
    rm -f "$T/ram.srm" "$T/ooc.srm"
}

"$SRS" gen --base octahedron --levels 6 -o "$T/m.srm" 2>/dev/null || fail "gen"
"$SRS" gen --base torus --levels 5 -o "$T/t.srm" 2>/dev/null || fail "gen torus"
for m in m t; do
    "$SRS" export --order shuffled --seed 3 "$T/$m.srm" -o "$T/$m.obj" 2>/dev/null || fail "export obj"
    "$SRS" export --order shuffled --seed 3 "$T/$m.srm" -o "$T/$m.off" 2>/dev/null || fail "export off"
    "$SRS" export --order shuffled --seed 3 --binary "$T/$m.srm" -o "$T/$m.ply" 2>/dev/null || fail "export ply"
    "$SRS" export --order shuffled --seed 3 "$T/$m.srm" -o "$T/${m}a.ply" 2>/dev/null || fail "export ascii ply"
    for f in $m.obj $m.off $m.ply ${m}a.ply; do same "shuffled $f" "$T/$f"; done
done
"$SRS" import "$T/m.ply" -o "$T/ram.srm" 2>/dev/null
cat "$T/m.ply" | "$SRS" import --mem 1M --format ply - -o "$T/pipe.srm" 2>"$T/err"
check "stdin out of core: same .srm" cmp "$T/ram.srm" "$T/pipe.srm"

D=$(data_dir)
if [ -n "$D" ]; then
    for f in bunny-disk3.obj bunny-octa6.off torusknot4.off; do
        same "$f" "$D/$f"
        ext=${f##*.}
        "$SRS" import -f "$D/$f" -o "$T/s.srm" 2>/dev/null && "$SRS" export -f --order shuffled --seed 9 "$T/s.srm" -o "$T/s.$ext" 2>/dev/null || fail "$f: shuffle"
        same "$f shuffled" "$T/s.$ext"
    done
else
    skip "shared meshes: ../shared/data not found"
fi

# peak RSS at --mem 16M on a shuffled mesh of 1 M vertices (the in-memory
# import peaks near 200 MiB): floor + budget + 32 MiB, 12 more than
# cli_mem.sh allows the transform. The adjacency build reports its touches
# (basemesh.c), but at load 10-17 five runs still peaked up to floor +
# budget + 22 MiB, sampled in the first coarsening step of the recovery,
# whose per-vertex loops do not all report and rely on the guard's sampling
# thread, which runs late on a loaded machine (docs/spec/MESHIO.md, Limits)
"$SRS" gen --base octahedron --levels $big --f32 -o "$T/b.srm" 2>/dev/null || fail "gen big"
"$SRS" export --order shuffled --seed 5 --binary "$T/b.srm" -o "$T/b.ply" 2>/dev/null || fail "export big"
"$SRS" gen --base octahedron --levels 1 -o "$T/tiny.srm" 2>/dev/null
"$SRS" export "$T/tiny.srm" -o "$T/tiny.ply" 2>/dev/null
set -- $(peak "$SRS" import "$T/tiny.ply" -o "$T/tiny2.srm")
floor=$1
check_peak "import --mem 16M of $(sed -n 's/^element vertex //p' "$T/b.ply") shuffled vertices" 16 32 \
    "$SRS" import --f32 --mem 16M "$T/b.ply" -o "$T/b16.srm"
"$SRS" import --f32 --mem 2G "$T/b.ply" -o "$T/bram.srm" 2>/dev/null
check "the same .srm at 16M as in memory" cmp "$T/bram.srm" "$T/b16.srm"

# one line, exit 1, no output: NAME OUT CMD...
fails_clean() {
    n=$1; o=$2; shift 2
    "$@" >/dev/null 2>"$T/err"; rc=$?
    if [ $rc -eq 1 ] && [ "$(wc -l <"$T/err")" -eq 1 ] && [ ! -e "$o" ]; then ok "$n: $(cat "$T/err")"
    else fail "$n: exit $rc, $(wc -l <"$T/err") lines ($(head -c 200 "$T/err")), output $(ls "$o" 2>&1)"; fi
}
size=$(wc -c <"$T/m.ply")
head -c $((size - 7)) "$T/m.ply" >"$T/cut.ply"
fails_clean "truncated mid-record" "$T/x.srm" "$SRS" import --mem 1M "$T/cut.ply" -o "$T/x.srm"
sed '$ d' "$T/m.obj" >"$T/late.obj" && echo "f 1 2 99999999" >>"$T/late.obj"
fails_clean "face index out of range on the last line" "$T/x.srm" "$SRS" import --mem 1M "$T/late.obj" -o "$T/x.srm"
grep -q "out of range" "$T/err" || fail "the message names the index: $(cat "$T/err")"
TMPDIR="$T/gone" fails_clean "missing \$TMPDIR" "$T/x.srm" "$SRS" import --mem 1M "$T/m.ply" -o "$T/x.srm"
# refused temporary writes: files limited to 1 MiB, SIGXFSZ ignored, so that
# writes fail with EFBIG as on a full disk (the output would fit)
fails_clean "refused temporary writes" "$T/x.srm" sh -c "trap '' XFSZ; ulimit -f 2048; exec \"$SRS\" import --mem 1M \"$T/b.ply\" -o \"$T/x.srm\""
grep -q "temporary file" "$T/err" || fail "the message names the temporary file: $(cat "$T/err")"

left=$(ls -A "$T/tmp" | wc -l)
[ "$left" -eq 0 ] && ok "no temporary file left" || fail "$left temporary files left in \$TMPDIR"
summary
