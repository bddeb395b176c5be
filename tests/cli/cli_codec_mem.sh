# cli_codec_mem.sh -- encode and decode within --mem (issue 15 item 4): a
# 1 M-vertex mesh coded and decoded at --mem 32M, from files and from
# pipes, peaks within the budget and streams / outputs byte-identical to
# the runs at the default budget (where everything fits in RAM); a budget
# of bytes (rate allocation over spilled truncation tables); a missing
# $TMPDIR gives one line, exit 1, no output. Run by tools/run-tests.sh.
. "$(dirname "$0")/clitest.sh"

need_gnu_time

mkdir -p "$T/tmp"
levels=9
if [ -n "$san" ]; then levels=7; fi
# octahedron, 9 levels: 1 M vertices; --bits 25 makes a 3 MB stream, past
# the sixteenth of the budget that block streams may keep in RAM, so they
# go to the temporary file
"$SRS" gen --base octahedron --levels $levels --f32 -o "$T/m.srm" 2>/dev/null || fail "gen"
"$SRS" forward "$T/m.srm" -o "$T/m.srw" 2>/dev/null || fail "forward"
"$SRS" gen --base octahedron --levels 2 --f32 -o "$T/s.srm" 2>/dev/null || fail "gen small"
"$SRS" forward "$T/s.srm" -o "$T/s.srw" 2>/dev/null || fail "forward small"
"$SRS" encode --bits 25 "$T/m.srw" -o "$T/ram.srz" 2>/dev/null || fail "encode in RAM"
"$SRS" decode "$T/ram.srz" -o "$T/ram.srm" 2>/dev/null || fail "decode in RAM"
"$SRS" encode --bits 25 --bytes 600K "$T/m.srw" -o "$T/ramcut.srz" 2>/dev/null || fail "encode --bytes in RAM"

# the process's own floor: the same commands on a tiny mesh
set -- $(peak "$SRS" encode --bits 25 "$T/s.srw" -o "$T/s.srz")
floor=$1

# the bound: floor + budget + 16 MiB (two threads' blocks on the heap,
# SRS_CODEC_BLOCK_SCRATCH, plus the guard's quanta)
check_peak "encode --mem 32M" 32 16 "$SRS" encode -T 2 --bits 25 --mem 32M "$T/m.srw" -o "$T/a.srz"
check "encode --mem 32M == in RAM" cmp "$T/ram.srz" "$T/a.srz"
check_peak "encode --mem 32M from a pipe" 32 16 sh -c "cat '$T/m.srw' | '$SRS' encode -T 2 --bits 25 --mem 32M - -o '$T/p.srz'"
check "encode from a pipe == in RAM" cmp "$T/ram.srz" "$T/p.srz"
check_peak "encode --mem 32M --bytes 600K" 32 16 "$SRS" encode -T 1 --bits 25 --bytes 600K --mem 32M "$T/m.srw" -o "$T/cut.srz"
check "encode --bytes within --mem == in RAM" cmp "$T/ramcut.srz" "$T/cut.srz"

check_peak "decode --mem 32M" 32 16 "$SRS" decode -T 2 --mem 32M "$T/ram.srz" -o "$T/a.srm"
check "decode --mem 32M == in RAM" cmp "$T/ram.srm" "$T/a.srm"
check_peak "decode --mem 32M from a pipe" 32 16 sh -c "cat '$T/ram.srz' | '$SRS' decode -T 2 --mem 32M - -o '$T/p.srm'"
check "decode from a pipe == in RAM" cmp "$T/ram.srm" "$T/p.srm"

left=$(ls -A "$T/tmp" | wc -l)
[ "$left" -eq 0 ] && ok "no temporary file left" || fail "$left temporary files left in \$TMPDIR"

# no temporary directory: one line, exit 1, no output
for c in "encode --bits 25 --mem 32M $T/m.srw -o $T/x.srz" "decode --mem 32M $T/ram.srz -o $T/x.srm"; do
    rm -f "$T/x.srz" "$T/x.srm"
    TMPDIR="$T/none" "$SRS" $c >"$T/out" 2>"$T/err"; rc=$?
    n="${c%% *} with a missing \$TMPDIR"
    if [ $rc -ne 1 ]; then fail "$n: exit $rc"
    elif [ "$(wc -l <"$T/err")" -ne 1 ] || ! grep -q "temporary" "$T/err"; then fail "$n: message '$(head -c 200 "$T/err")'"
    elif [ -e "$T/x.srz" ] || [ -e "$T/x.srm" ]; then fail "$n: an output was left"
    else ok "$n"; fi
done
summary
