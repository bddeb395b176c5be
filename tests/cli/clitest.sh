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
data_dir() { for d in "${SRS_DATA:-}" ../shared/data; do [ -n "$d" ] && [ -f "$d/README.md" ] && { echo "$d"; return; }; done; }
summary() { echo "$_p passed, $_f failed, $_s skipped"; [ $_f -eq 0 ]; }
