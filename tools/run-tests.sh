#!/bin/sh
# run-tests.sh BUILDDIR... -- runs every unit-test binary and CLI test script
# against each build directory and prints one summary line; exits non-zero on
# any failure. Each test prints a line "N passed, N failed[, N skipped]".
top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top" || exit 1
P=0; F=0; S=0
log=$(mktemp); trap 'rm -f "$log"' EXIT
run_one() {  # label command...
    label=$1; shift
    t0=$(date +%s)
    "$@" >"$log" 2>&1
    rc=$?
    secs=$(( $(date +%s) - t0 ))
    line=$(grep -E '^[0-9]+ passed, [0-9]+ failed' "$log" | tail -n 1)
    if [ -z "$line" ]; then
        echo "FAIL $label: no summary line (exit $rc)"; tail -n 20 "$log"; F=$((F + 1)); return
    fi
    p=$(echo "$line" | sed 's/^\([0-9]*\) passed.*/\1/')
    f=$(echo "$line" | sed 's/.* \([0-9]*\) failed.*/\1/')
    s=$(echo "$line" | sed -n 's/.* \([0-9]*\) skipped.*/\1/p'); s=${s:-0}
    if [ "$rc" != 0 ] && [ "$f" = 0 ]; then f=1; echo "FAIL $label: exit $rc"; fi
    grep -E '^(FAIL|skip) ' "$log" | sed "s|^|  [$label] |"
    if [ "$f" != 0 ]; then tail -n 30 "$log" | sed "s|^|  [$label] |"; fi
    echo "$label: $line (${secs} s)"
    P=$((P + p)); F=$((F + f)); S=$((S + s))
}
run_one layout tools/check-layout.sh
for b in "$@"; do
    for t in "$b"/tests/test_*; do
        [ -x "$t" ] || continue
        run_one "$b/$(basename "$t")" "$t"
    done
    for t in tests/cli/cli_*.sh; do
        [ -f "$t" ] || continue
        run_one "$b/$(basename "$t")" env SRS="$top/$b/srstream" SRS_BUILD="$top/$b" sh "$t"
    done
done
echo "$P passed, $F failed, $S skipped"
[ "$F" = 0 ]
