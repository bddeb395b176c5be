# cli_export_order.sh -- `export --order original|shuffled` within --mem: on a
# mesh of 1 M vertices whose reordering takes 50 MiB in RAM, --mem 8M peaks
# near the budget and writes the same bytes as the default budget; the
# shuffled order imports back to the same .srm; a missing $TMPDIR and a full
# one fail with one line, exit 1, no output and no temporary file left. Peak
# RSS as cli_mem.sh measures it (GNU time's %M, mapped pages included).
. "$(dirname "$0")/clitest.sh"

need_gnu_time
mkdir -p "$T/tmp"
levels=9
if [ -n "$san" ]; then levels=7; fi

"$SRS" gen --base octahedron --levels $levels --f32 -o "$T/m.srm" 2>/dev/null || fail "gen"
"$SRS" gen --base octahedron --levels 2 --f32 -o "$T/s.srm" 2>/dev/null || fail "gen small"
"$SRS" export --order shuffled --seed 5 --binary "$T/m.srm" -o "$T/sh.ply" 2>/dev/null || fail "export shuffled"
"$SRS" import --f32 "$T/sh.ply" -o "$T/i.srm" 2>/dev/null || fail "import shuffled"
"$SRS" export --order original --binary "$T/i.srm" -o "$T/ram.ply" 2>/dev/null || fail "export original in RAM"

# the bound of cli_mem.sh: floor (a run on a tiny mesh) + budget + 20 MiB
set -- $(peak "$SRS" export --binary "$T/s.srm" -o "$T/s.ply")
floor=$1
check_peak "export --order original --mem 8M" 8 20 "$SRS" export --mem 8M --order original --binary "$T/i.srm" -o "$T/o8.ply"
check "original order: same bytes at 8M as at the default budget" cmp "$T/ram.ply" "$T/o8.ply"
check_peak "export --order shuffled --mem 8M" 8 20 "$SRS" export --mem 8M --order shuffled --seed 5 --binary "$T/m.srm" -o "$T/sh8.ply"
check "shuffled order: same bytes at 8M" cmp "$T/sh.ply" "$T/sh8.ply"
# the original order of the import gives back the shuffled input's vertices
# (the header and vertex section of the binary PLY; faces stay canonical)
nv=$(sed -n 's/^element vertex //p' "$T/sh.ply" | head -1)
hdr=$(grep -a -b -m1 '^end_header' "$T/sh.ply" | cut -d: -f1)
bytes=$((hdr + 11 + 12 * nv))
check "original order == the shuffled input's vertices" cmp -n $bytes "$T/sh.ply" "$T/ram.ply"
check "--seed changes the order" sh -c "! \"$SRS\" export --order shuffled --seed 6 --binary \"$T/m.srm\" -o - | cmp -s - \"$T/sh.ply\""
check_fails "--seed without shuffled" "shuffled" "$SRS" export --seed 3 "$T/m.srm" -o "$T/x.obj"

# $TMPDIR removed: one line, exit 1, no output
TMPDIR="$T/gone" "$SRS" export --mem 1M --order original "$T/i.srm" -o "$T/gone.obj" >/dev/null 2>"$T/err"; rc=$?
if [ $rc -eq 1 ] && [ "$(wc -l <"$T/err")" -eq 1 ] && [ ! -e "$T/gone.obj" ]; then ok "missing \$TMPDIR: $(cat "$T/err")"
else fail "missing \$TMPDIR: exit $rc, $(wc -l <"$T/err") lines, output $(ls "$T/gone.obj" 2>&1)"; fi

# a full $TMPDIR (a 256 KiB tmpfs; needs root, as CI runs)
mkdir -p "$T/full"
if mount -t tmpfs -o size=256k tmpfs "$T/full" 2>/dev/null; then
    trap 'umount "$T/full" 2>/dev/null; rm -rf "$T"' EXIT
    TMPDIR="$T/full" "$SRS" export --mem 1M --order original "$T/i.srm" -o "$T/full.obj" >/dev/null 2>"$T/err"; rc=$?
    left=$(ls -A "$T/full" | wc -l)
    if [ $rc -eq 1 ] && [ "$(wc -l <"$T/err")" -eq 1 ] && grep -q "No space" "$T/err" && [ ! -e "$T/full.obj" ] && [ "$left" -eq 0 ]
    then ok "full \$TMPDIR: $(cat "$T/err")"
    else fail "full \$TMPDIR: exit $rc, '$(cat "$T/err")', $left files left, output $(ls "$T/full.obj" 2>&1)"; fi
    umount "$T/full"
else
    skip "full \$TMPDIR: cannot mount a tmpfs (not root)"
fi

left=$(ls -A "$T/tmp" | wc -l)
[ "$left" -eq 0 ] && ok "no temporary file left" || fail "$left temporary files left in \$TMPDIR"
summary
