# bench_speed.sh -- forward, inverse and analyze on a real base (issue 18):
# level 0 of bunny-disk3 (259 vertices, valences 3-9) refined by 7 levels of
# Butterfly subdivision (4,097,025 vertices). Whole CLI runs from a .srm in
# the page cache, -T 1 and -T 2, each beside a CPU-bound control on 1 and 2
# threads in the same run (bench/spin.c: its 2-thread / 1-thread time ratio
# shows whether the two CPUs are two cores right now); the same operations
# through the API (bench/kernel.c: input in memory, output discarded); and
# callgrind instructions per vertex at 6 levels (1,024,513 vertices).
# SPEED_LEVELS, SPEED_CG_LEVELS, SPEED_MEM, SPEED_REPS override the sizes.
# Working files go to /dev/shm when it is writable (tmpfs: the outputs'
# fsync costs nothing there, so the figures are the process's own work).
[ -z "${BENCH_DIR:-}" ] && [ -d /dev/shm ] && [ -w /dev/shm ] &&
    BENCH_DIR=$(mktemp -d /dev/shm/srs-bench-XXXXXX) && export BENCH_DIR
. bench/common.sh
echo "== speed: forward / inverse / analyze on a real base"
machine
echo "load:    $(cut -d' ' -f1-3 /proc/loadavg) (1, 5, 15 min); working files in $W"
D=$(for d in "${SRS_DATA:-}" ../shared/data; do [ -n "$d" ] && [ -f "$d/bunny-disk3.obj" ] && { echo "$d"; break; }; done)
[ -n "$D" ] || { echo "  skipped: bunny-disk3.obj not found (../shared/data or \$SRS_DATA)"; exit 0; }
LV=${SPEED_LEVELS:-7}; CGLV=${SPEED_CG_LEVELS:-6}; MEM=${SPEED_MEM:-2G}; REPS=${SPEED_REPS:-3}
"$SRS" -q -f import "$D/bunny-disk3.obj" -o "$W/bd.srm" &&
    "$SRS" -q -f export --level 0 "$W/bd.srm" -o "$W/base.obj" &&
    "$SRS" -q -f gen --base "$W/base.obj" --levels "$LV" --refine butterfly -o "$W/m.srm" ||
    { echo "  could not build the mesh"; exit 0; }
V=$("$SRS" info --json "$W/m.srm" | sed 's/.*"vertices":\([0-9]*\).*/\1/')
cat "$W/m.srm" > /dev/null
cc -O2 -pthread -o "$W/spin" bench/spin.c || exit 0
cc -O2 -Iinclude -o "$W/kernel" bench/kernel.c "$B/libsrstream.a" -lzstd -lxxhash -lm -pthread || exit 0
echo "  mesh: gen --base (level 0 of bunny-disk3) --levels $LV --refine butterfly: $V vertices, --mem $MEM"

# best WHAT T CMD...: best of REPS wall times of CMD (and its user+sys), with
# the control on 1 and 2 threads run between the repetitions
# (each pair's 2 x t1 / t2: two threads' throughput over one thread's, the
# lowest and highest pair of the whole script)
ctl_lo=999; ctl_hi=0
best() {
    what=$1; shift; bw=999; bc=0
    for rep in $(seq "$REPS"); do
        c1=$("$W/spin" 1); c2=$("$W/spin" 2)
        r=$(awk -v a="$c1" -v b="$c2" 'BEGIN { printf "%.2f", 2 * a / b }')
        ctl_lo=$(awk -v a="$ctl_lo" -v b="$r" 'BEGIN { print (b < a) ? b : a }')
        ctl_hi=$(awk -v a="$ctl_hi" -v b="$r" 'BEGIN { print (b > a) ? b : a }')
        /usr/bin/time -f '%e %U %S %R %M' -o "$W/time" "$@" > /dev/null 2> "$W/stderr" ||
            { echo "  $what: FAILED: $(tail -n 3 "$W/stderr")"; return 1; }
        read -r e u s flt rss < "$W/time"
        bw=$(awk -v a="$bw" -v b="$e" 'BEGIN { print (b < a) ? b : a }')
        [ "$bw" = "$e" ] && bc=$(awk -v u="$u" -v s="$s" 'BEGIN { print u + s }')
    done
    eval "T_$what=$bw"
    # minor faults and peak RSS of the last run: fresh pages (first touches of
    # anonymous memory) are what the working arrays cost beyond the arithmetic
    printf '  %-12s best of %s: %6.3f s wall, %6.3f s cpu, %6.2f M vertices/s; %s minor faults, peak RSS %s MiB\n' \
        "$what" "$REPS" "$bw" "$bc" "$(rate "$V" "$bw")" "$flt" "$((rss / 1024))"
}
for T in 1 2; do
    best "forward_T$T" "$SRS" -f forward -T $T --mem "$MEM" "$W/m.srm" -o "$W/m.srw"
    best "inverse_T$T" "$SRS" -f inverse -T $T --mem "$MEM" "$W/m.srw" -o "$W/back.srm"
    best "analyze_T$T" "$SRS" analyze -T $T --mem "$MEM" "$W/m.srm"
done
cmp -s "$W/m.srm" "$W/back.srm" && echo "  (inverse of forward: byte-identical .srm)"
echo "  control (bench/spin.c, 1 then 2 threads before each run): 2 threads gave ${ctl_lo}x to ${ctl_hi}x one thread's throughput"
for op in forward inverse analyze; do
    eval "t1=\$T_${op}_T1 t2=\$T_${op}_T2"
    echo "  $op -T 2 / -T 1 speed-up: $(awk -v a="$t1" -v b="$t2" 'BEGIN { if (b > 0) printf "%.2f", a / b }')x"
done
best "forward_256M" "$SRS" -f forward -T 1 "$W/m.srm" -o "$W/m.srw"
mem=$(awk -v m="$MEM" 'BEGIN { n = m + 0; u = substr(m, length(m)); if (u == "G") n *= 1073741824; else if (u == "M") n *= 1048576; printf "%.0f", n }')
for T in 1 2; do
    r=$("$W/kernel" "$W/m.srm" $T "$mem" "$REPS") || { echo "  API run failed"; break; }
    set -- $r
    echo "  API (input in memory, output discarded) -T $T, best of $REPS: forward $1 s ($(rate "$V" "$1") M vertices/s), inverse $2 s ($(rate "$V" "$2")), analyze $3 s ($(rate "$V" "$3"))"
done
rm -f "$W/m.srw" "$W/back.srm"
if command -v valgrind > /dev/null 2>&1; then
    "$SRS" -q -f gen --base "$W/base.obj" --levels "$CGLV" --refine butterfly -o "$W/c.srm"
    CV=$("$SRS" info --json "$W/c.srm" | sed 's/.*"vertices":\([0-9]*\).*/\1/')
    "$SRS" -q -f forward -T 1 --mem "$MEM" "$W/c.srm" -o "$W/c.srw"
    ir() {
        valgrind --tool=callgrind --callgrind-out-file="$W/cg.out" "$@" > /dev/null 2> "$W/cg.err" &&
            sed -n 's/^summary: \([0-9]*\).*/\1/p' "$W/cg.out"
    }
    for op in forward inverse analyze; do
        case $op in
        forward) n=$(ir "$SRS" -f forward -T 1 --mem "$MEM" "$W/c.srm" -o "$W/c2.srw") ;;
        inverse) n=$(ir "$SRS" -f inverse -T 1 --mem "$MEM" "$W/c.srw" -o "$W/c2.srm") ;;
        analyze) n=$(ir "$SRS" analyze -T 1 --mem "$MEM" "$W/c.srm") ;;
        esac
        [ -n "$n" ] && echo "  callgrind $op -T 1, $CV vertices: $(awk -v n="$n" -v v="$CV" 'BEGIN { printf "%.1f M instructions, %.0f per vertex", n / 1e6, n / v }')"
        # -T 2 with one profile per thread: the calling thread runs its half
        # of every pass and everything serial; total / its count bounds the
        # -T 2 speed-up (instructions only: page faults and memory stalls
        # come on top)
        rm -f "$W"/cgt.out*
        case $op in
        forward) valgrind --tool=callgrind --separate-threads=yes --callgrind-out-file="$W/cgt.out" "$SRS" -f forward -T 2 --mem "$MEM" "$W/c.srm" -o "$W/c2.srw" ;;
        inverse) valgrind --tool=callgrind --separate-threads=yes --callgrind-out-file="$W/cgt.out" "$SRS" -f inverse -T 2 --mem "$MEM" "$W/c.srw" -o "$W/c2.srm" ;;
        analyze) valgrind --tool=callgrind --separate-threads=yes --callgrind-out-file="$W/cgt.out" "$SRS" analyze -T 2 --mem "$MEM" "$W/c.srm" ;;
        esac > /dev/null 2>&1
        cat "$W"/cgt.out-* 2>/dev/null | awk -v op="$op" '/^summary:/ { t += $2; if ($2 > mx) mx = $2 }
            END { if (mx > 0) printf "    -T 2: the busiest thread runs %.1f M of %.1f M instructions: speed-up at most %.2fx\n", mx / 1e6, t / 1e6, t / mx }'
        rm -f "$W"/cgt.out*
    done
    rm -f "$W"/c*.sr? "$W/cg.out"
else
    echo "  callgrind: valgrind not installed"
fi
