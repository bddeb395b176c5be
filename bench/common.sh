# common.sh -- sourced by the benchmarks: machine description, timing, RSS.
# Figures are printed, never asserted (these machines are noisy): compare
# variants as ratios measured in the same run.
B=${B:-build}
SRS="$PWD/$B/srstream"
W=${BENCH_DIR:-$(mktemp -d "${TMPDIR:-/tmp}/srs-bench-XXXXXX")}
trap 'rm -rf "$W"' EXIT

machine() {
    echo "machine: $(uname -srm); $(grep -m1 'model name' /proc/cpuinfo | sed 's/.*: //'); $(nproc) cores; $(awk '/MemTotal/ {printf "%.1f GiB", $2/1048576}' /proc/meminfo)"
    echo "date:    $(date -u '+%Y-%m-%d %H:%M UTC'); srstream $("$SRS" --version | sed 's/srstream //')"
}

# measure LABEL CMD...: runs CMD under /usr/bin/time; sets SECS and RSS_MB.
measure() {
    label=$1; shift
    /usr/bin/time -f '%e %M' -o "$W/time" "$@" > "$W/stdout" 2> "$W/stderr" || {
        echo "  $label: FAILED: $(tail -n 3 "$W/stderr")"; SECS=0; RSS_MB=0; return 1; }
    SECS=$(awk '{print $1}' "$W/time")
    RSS_MB=$(awk '{printf "%.1f", $2/1024}' "$W/time")
}

# rate COUNT SECS -> millions per second
rate() { awk -v n="$1" -v s="$2" 'BEGIN { if (s > 0) printf "%.2f", n / s / 1e6; else print "inf" }'; }

# run_cpu LABEL CMD...: wall time, CPU time (user + system), millions of
# vertices per CPU second for $V vertices, and peak RSS of CMD.
cpu() { awk '{printf "%.2f", $3 + $4}' "$W/time2"; }
run_cpu() {
    label=$1; shift
    /usr/bin/time -f '%e %M %U %S' -o "$W/time2" "$@" >/dev/null 2>"$W/stderr" || {
        echo "  $label: FAILED: $(tail -n 3 "$W/stderr")"; return 1; }
    echo "  $label: $(awk '{print $1}' "$W/time2") s wall, $(cpu) s CPU ($(rate $V "$(cpu)") M vertices/s of CPU), peak RSS $(awk '{printf "%.1f", $2/1024}' "$W/time2") MiB"
}
