# clitest.sh -- sourced by tests/cli_*.sh. Provides ok/fail/skip and summary.
# $SRS is the srstream binary under test; $T a scratch directory.
T=$(mktemp -d); trap 'rm -rf "$T"' EXIT
_p=0; _f=0; _s=0
ok()   { echo "ok $1"; _p=$((_p + 1)); }
fail() { echo "FAIL $1"; _f=$((_f + 1)); }
skip() { echo "skip $1"; _s=$((_s + 1)); }
# check NAME CMD...: passes when CMD exits 0
check() { n=$1; shift; if "$@" >"$T/out" 2>"$T/err"; then ok "$n"; else fail "$n: $(head -c 300 "$T/err")"; fi; }
# check_fails NAME PATTERN CMD...: passes when CMD exits non-zero, prints PATTERN on stderr, and does not crash
check_fails() {
    n=$1; pat=$2; shift 2
    "$@" >"$T/out" 2>"$T/err"; rc=$?
    if [ $rc -eq 0 ]; then fail "$n: succeeded"; elif [ $rc -ge 128 ]; then fail "$n: crashed ($rc)";
    elif ! grep -qi -- "$pat" "$T/err"; then fail "$n: message '$(head -c 200 "$T/err")' lacks '$pat'"; else ok "$n"; fi
}
# peak CMD...: prints "KIB EXIT" of CMD run with TMPDIR=$T/tmp, KIB its peak
# resident set by GNU time's %M (the kernel's count for the command after
# exec, mapped file pages included); CMD's stdout is kept in $T/peak.out.
peak() {
    TMPDIR="$T/tmp" /usr/bin/time -f "%M %x" -o "$T/peak" "$@" >"$T/peak.out" 2>/dev/null
    cat "$T/peak"
}
# need_gnu_time: ends the test as skipped when GNU time, which peak reads,
# is missing.
need_gnu_time() {
    [ -x /usr/bin/time ] || { skip "/usr/bin/time missing (Debian package time)"; summary; exit; }
}
# check_peak NAME BUDGET_MIB MARGIN_MIB CMD...: CMD exits 0 and peaks at most
# $floor KiB (a run on a tiny mesh) + the budget + the margin; under
# AddressSanitizer ($san set) the peak is mostly shadow memory: not compared.
check_peak() {
    n=$1; bud=$2; mar=$3; shift 3
    set -- $(peak "$@")
    lim=$((floor + (bud + mar) * 1024))
    if [ "$2" != 0 ]; then fail "$n: exit $2"
    elif [ -n "${san:-}" ]; then skip "$n: peak $1 KiB not compared under AddressSanitizer"
    elif [ "$1" -gt "$lim" ]; then fail "$n: peak $1 KiB > $lim KiB (floor $floor KiB + $bud MiB + $mar MiB)"
    else ok "$n ($1 KiB, floor $floor KiB)"; fi
}
# san=1 when $SRS is a sanitizer build: its peaks are mostly shadow memory
# (check_peak skips them) and the slow sweeps run shorter.
san=; if ldd "${SRS:-}" 2>/dev/null | grep -q libasan; then san=1; fi
data_dir() { for d in "${SRS_DATA:-}" ../shared/data; do [ -n "$d" ] && [ -f "$d/README.md" ] && { echo "$d"; return; }; done; }
summary() { echo "$_p passed, $_f failed, $_s skipped"; [ $_f -eq 0 ]; }
