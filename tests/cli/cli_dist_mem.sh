# cli_dist_mem.sh -- `dist --mem`: two .srm of 262,146 vertices whose arrays
# and spatial indexes take about 55 MiB in RAM peak near a 24 MiB budget,
# with results identical to the default budget's to the last digit, and no
# temporary file left; a missing $TMPDIR fails with one line and exit 1.
# (Any -T gives the same bits spilled: test_surfdist.) Peak RSS as
# cli_mem.sh measures it.
. "$(dirname "$0")/clitest.sh"

[ -x /usr/bin/time ] || { skip "/usr/bin/time missing (Debian package time)"; summary; exit; }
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

TMPDIR="$T/gone" "$SRS" dist --mem 1M "$T/a.srm" "$T/b.srm" >"$T/out" 2>"$T/err"; rc=$?
if [ $rc -eq 1 ] && [ "$(wc -l <"$T/err")" -eq 1 ] && [ ! -s "$T/out" ]; then ok "missing \$TMPDIR: $(cat "$T/err")"
else fail "missing \$TMPDIR: exit $rc, $(wc -l <"$T/err") lines, stdout $(wc -c <"$T/out") bytes"; fi

left=$(ls -A "$T/tmp" | wc -l)
[ "$left" -eq 0 ] && ok "no temporary file left" || fail "$left temporary files left in \$TMPDIR"
summary
