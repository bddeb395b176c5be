# cli_dist_mem.sh -- `dist --mem`: two .srm of 262,146 vertices whose arrays
# and spatial indexes take about 55 MiB in RAM peak near a 24 MiB budget,
# with results identical to the default budget's to the last digit; so do
# two meshes of 65,538 vertices shuffled as binary PLY and OBJ (parsed into
# the budget's stores, then renumbered for locality) peak near an 8 MiB
# budget, within 1e-12 relative of the in-RAM results, the same digits for
# -T 1 and -T 2, and a text mesh from stdin; no temporary file left; a missing $TMPDIR fails with one line and
# exit 1.
# (Any -T gives the same bits spilled: test_surfdist.) Peak RSS as
# cli_mem.sh measures it.
. "$(dirname "$0")/clitest.sh"

need_gnu_time
mkdir -p "$T/tmp"
levels=8
if [ -n "$san" ]; then levels=6; fi
"$SRS" gen --base octahedron --levels $levels --f32 -o "$T/a.srm" 2>/dev/null || fail "gen a"
"$SRS" gen --base octahedron --levels $levels --seed 2 --f32 -o "$T/b.srm" 2>/dev/null || fail "gen b"
"$SRS" gen --base octahedron --levels 2 --f32 -o "$T/s.srm" 2>/dev/null || fail "gen small"
"$SRS" dist -T 2 --json "$T/a.srm" "$T/b.srm" >"$T/ram.json" 2>/dev/null || fail "dist in RAM"

set -- $(peak "$SRS" dist --json "$T/s.srm" "$T/s.srm")
floor=$1
for t in 2; do
    check_peak "dist -T $t --mem 24M" 24 12 "$SRS" dist -T $t --json --mem 24M "$T/a.srm" "$T/b.srm"
    check "dist -T $t --mem 24M == in RAM, every digit" cmp "$T/ram.json" "$T/peak.out"
done

# text inputs: parsed within the budget (srs_mesh_parse_pool) and, beyond
# it, renumbered for locality; the same samples and distances, summed in
# another order: every number within 1e-12 relative of the in-RAM run
close() {
    tr ',{}' '\n\n\n' <"$1" | sed -n 's/.*": \([-0-9.e+]*\)$/\1/p' >"$T/n1"
    tr ',{}' '\n\n\n' <"$2" | sed -n 's/.*": \([-0-9.e+]*\)$/\1/p' >"$T/n2"
    [ -s "$T/n1" ] && paste "$T/n1" "$T/n2" | awk '{ d = $1 - $2; if (d < 0) d = -d; m = $1 < 0 ? -$1 : $1;
        if (NF != 2 || d > 1e-12 * m) bad = 1 } END { exit bad }'
}
tl=7
if [ -n "$san" ]; then tl=5; fi
"$SRS" gen --base octahedron --levels $tl --f32 -o "$T/ta.srm" 2>/dev/null || fail "gen ta"
"$SRS" gen --base octahedron --levels $tl --seed 2 --f32 -o "$T/tb.srm" 2>/dev/null || fail "gen tb"
"$SRS" export --order shuffled --seed 5 --binary "$T/ta.srm" -o "$T/a.ply" 2>/dev/null || fail "export a"
"$SRS" export --order shuffled --seed 5 "$T/tb.srm" -o "$T/b.obj" 2>/dev/null || fail "export b"
"$SRS" dist -T 1 --json "$T/a.ply" "$T/b.obj" >"$T/tram.json" 2>/dev/null || fail "dist text in RAM"
check_peak "dist -T 2 --mem 8M of a shuffled PLY and OBJ" 8 6 "$SRS" dist -T 2 --json --mem 8M "$T/a.ply" "$T/b.obj"
check "text inputs: --mem 8M -T 2 within 1e-12 of in RAM -T 1" close "$T/tram.json" "$T/peak.out"
TMPDIR="$T/tmp" "$SRS" dist -T 1 --json --mem 8M "$T/a.ply" "$T/b.obj" >"$T/t1.json" 2>/dev/null || fail "dist -T 1 --mem 8M"
check "text inputs: --mem 8M -T 1 == -T 2, every digit" cmp "$T/t1.json" "$T/peak.out"
"$SRS" gen --base octahedron --levels 5 --seed 3 -o "$T/c.srm" 2>/dev/null || fail "gen c"
"$SRS" export --order shuffled --seed 1 "$T/c.srm" -o "$T/c.off" 2>/dev/null || fail "export c"
"$SRS" dist --json --mem 1M "$T/s.srm" "$T/c.off" | sed 's/"b": "[^"]*", //' >"$T/c1.json" || fail "dist c"
cat "$T/c.off" | TMPDIR="$T/tmp" "$SRS" dist --json --mem 1M "$T/s.srm" - 2>"$T/err" | sed 's/"b": "[^"]*", //' >"$T/c2.json"
check "a text mesh from stdin at --mem 1M: the same digits as from its file" cmp "$T/c1.json" "$T/c2.json"
grep -q rms "$T/c2.json" || fail "dist from stdin: $(cat "$T/err")"

TMPDIR="$T/gone" "$SRS" dist --mem 1M "$T/a.srm" "$T/b.srm" >"$T/out" 2>"$T/err"; rc=$?
if [ $rc -eq 1 ] && [ "$(wc -l <"$T/err")" -eq 1 ] && [ ! -s "$T/out" ]; then ok "missing \$TMPDIR: $(cat "$T/err")"
else fail "missing \$TMPDIR: exit $rc, $(wc -l <"$T/err") lines, stdout $(wc -c <"$T/out") bytes"; fi

left=$(ls -A "$T/tmp" | wc -l)
[ "$left" -eq 0 ] && ok "no temporary file left" || fail "$left temporary files left in \$TMPDIR"
summary
