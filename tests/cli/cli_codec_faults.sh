# cli_codec_faults.sh -- encode and decode within --mem past a file-size
# limit (ulimit -f): the temporary files of the bounded codec (spilled
# coefficient stores, the block-stream spill, decode's temporary .srw)
# cannot grow, and each run ends with one line on stderr, exit 1, no output
# file and no temporary file left; the same runs without the limit
# succeed, so the limit is what failed them. Run by tools/run-tests.sh.
. "$(dirname "$0")/clitest.sh"

mkdir -p "$T/tmp"
# octahedron, 8 levels: 262,146 vertices, 4.5 MiB in the finest level's
# coefficients (a spilled store at --mem 32M), past the 4 MiB limit
"$SRS" gen --base octahedron --levels 8 --f32 -o "$T/m.srm" 2>/dev/null || fail "gen"
"$SRS" forward "$T/m.srm" -o "$T/m.srw" 2>/dev/null || fail "forward"
"$SRS" encode --bits 25 "$T/m.srw" -o "$T/ram.srz" 2>/dev/null || fail "encode in RAM"

# limited CMD...: CMD run by sh with a 4 MiB file-size limit (512-byte
# blocks) and TMPDIR=$T/tmp; its stderr in $T/err, its exit status printed
limited() {
    TMPDIR="$T/tmp" sh -c 'ulimit -f 8192 && exec "$@"' sh "$@" >"$T/out" 2>"$T/err"
    echo $?
}

# case NAME CMD...: CMD fails under the limit as it should, and succeeds
# without it (so the limit is what failed it)
case_() {
    n="$1 past a file-size limit"; shift
    rm -f "$T/x.srz" "$T/x.srm"
    rc=$(limited "$@")
    left=$(ls -A "$T/tmp" | wc -l)
    if [ "$rc" -ne 1 ]; then fail "$n: exit $rc ($(head -c 200 "$T/err"))"
    elif [ "$(wc -l <"$T/err")" -ne 1 ] || ! grep -qi "too large" "$T/err"; then
        fail "$n: message '$(head -c 200 "$T/err")'"
    elif ls -A "$T" | grep -q '^x\.\|^\.x\.'; then fail "$n: an output was left: $(ls -A "$T")"
    elif [ "$left" -ne 0 ]; then fail "$n: $left temporary files left"
    else ok "$n"; fi
    if TMPDIR="$T/tmp" "$@" >/dev/null 2>"$T/err"; then ok "$n: without the limit"
    else fail "$n: without the limit: $(head -c 200 "$T/err")"; fi
    rm -f "$T/x.srz" "$T/x.srm"
}

case_ "encode .srw --mem 32M" "$SRS" encode -T 2 --bits 25 --mem 32M "$T/m.srw" -o "$T/x.srz"
case_ "encode .srm --mem 32M" "$SRS" encode -T 1 --bits 25 --mem 32M "$T/m.srm" -o "$T/x.srz"
case_ "decode --mem 32M" "$SRS" decode -T 2 --mem 32M "$T/ram.srz" -o "$T/x.srm"
summary
