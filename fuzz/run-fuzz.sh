#!/bin/sh
# run-fuzz.sh BUILD_DIR SECONDS TARGET... -- runs each libFuzzer target for
# SECONDS on its corpus and copies every crash, leak, timeout or OOM input it
# finds to fuzz/regress/<target>/ (replayed by `make tests` from then on).
# New corpus entries go to BUILD_DIR/corpus/<target>/ (not into the source
# tree); `fuzz/run-fuzz.sh --merge BUILD_DIR TARGET...` adds those that bring
# new coverage (a greedy set cover) to
# fuzz/corpus/<target>/. Prints one summary line per target
# (executions, cov, ft, corpus size, crashes) and exits 1 if any crashed.
top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top" || exit 2
if [ "$1" = "--merge" ]; then
    b=$2; shift 2
    for t in "$@"; do
        mkdir -p "fuzz/corpus/$t"
        "$b/fuzz_$t" -set_cover_merge=1 "fuzz/corpus/$t" "$b/corpus/$t" 2>&1 | grep MERGE-OUTER | tail -n 1
    done
    exit 0
fi
b=$1; secs=$2; shift 2
status=0
for t in "$@"; do
    bin=$b/fuzz_$t
    [ -x "$bin" ] || { echo "fuzz_$t: $bin not built"; status=1; continue; }
    work=$b/corpus/$t; art=$b/artifacts/$t; log=$b/fuzz_$t.log
    mkdir -p "$work" "$art" "fuzz/corpus/$t" "fuzz/regress/$t"
    dict=; [ -f "fuzz/$t.dict" ] && dict="-dict=fuzz/$t.dict"
    # artifacts of earlier runs stay in $art (they are in fuzz/regress
    # already): only those newer than this mark are this run's finds
    mark=$b/.fuzz_$t.start; : > "$mark"
    # -timeout: an input slower than 10 s is a bug (limits keep runs short)
    timeout $((secs + 120)) "$bin" -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 \
        -print_final_stats=1 -artifact_prefix="$art/" $dict \
        "$work" "fuzz/corpus/$t" "fuzz/regress/$t" >"$log" 2>&1
    rc=$?
    found=0
    for f in "$art"/crash-* "$art"/leak-* "$art"/timeout-* "$art"/oom-*; do
        [ -f "$f" ] && [ "$f" -nt "$mark" ] || continue
        cp "$f" "fuzz/regress/$t/" && found=$((found + 1))
    done
    last=$(grep -E '^#[0-9]+' "$log" | tail -n 1)
    execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)
    echo "fuzz_$t: rc=$rc execs=${execs:-?} last: ${last:-none} artifacts=$found (log $log)"
    if [ "$rc" != 0 ] || [ "$found" != 0 ]; then status=1; fi
done
exit $status
