# bench_dist_speed.sh -- dist speed (issue 14, item 4): a mesh on a real base
# (gen --base bunny-disk3.obj, DIST_LEVELS levels: 3 = 1.0 M vertices, 4 =
# 4.1 M) against its decode at 2 bits per vertex, -T 1, BVH build and all
# I/O included, in memory and at --mem 64M. Samples per CPU second (user +
# system: the machine is shared) and, when valgrind is there, callgrind
# instructions per sample on the level-1 pair (64 K vertices). With
# DIST_REF=/path/to/another/srstream the same runs of that build follow in
# the same run, and the ratios are printed. The target of issue 14 is
# printed beside the figures: >= 2 M samples per second per core (CPU
# seconds of one thread, -T 1), in memory and at --mem 64M.
. bench/common.sh
echo "== dist: speed"
machine
base=../shared/data/bunny-disk3.obj
[ -f "$base" ] || { echo "  $base absent: skipped"; exit 0; }
L=${DIST_LEVELS:-3}
REF=${DIST_REF:-}
new_ram=0 new_mem=0
[ -n "$REF" ] && [ ! -x "$REF" ] && { echo "  DIST_REF=$REF is not executable: ignored"; REF=; }

pair() { # pair LEVELS NAME RATE: NAME.srm and NAME-dec.srm in $W
    "$SRS" gen --base "$base" --levels "$1" -o "$W/$2.srm" 2>/dev/null &&
        "$SRS" encode "$W/$2.srm" -o "$W/$2.srz" --rate "$3" 2>/dev/null &&
        "$SRS" decode "$W/$2.srz" -o "$W/$2-dec.srm" 2>/dev/null
}
pair "$L" m 2 || { echo "  gen/encode/decode failed"; exit 0; }
pair 1 s 12 || { echo "  gen/encode/decode (small) failed"; exit 0; }

# run BIN TAG ARGS...: one dist; sets SPS (samples per CPU second), CPU
run() {
    bin=$1 tag=$2; shift 2
    /usr/bin/time -f '%e %M %U %S' -o "$W/time" "$bin" dist -T 1 --json "$@" "$W/m.srm" "$W/m-dec.srm" \
        >"$W/$tag.json" 2>"$W/stderr" || { echo "  $tag: FAILED: $(tail -n 2 "$W/stderr")"; SPS=0; return 1; }
    n=$(sed 's/.*"samples_ab": \([0-9]*\), "samples_ba": \([0-9]*\).*/\1 \2/' "$W/$tag.json" | awk '{print $1 + $2}')
    CPU=$(awk '{printf "%.2f", $3 + $4}' "$W/time")
    SPS=$(rate "$n" "$CPU")
    echo "  $tag: $n samples, $CPU s CPU ($(awk '{print $1}' "$W/time") s wall), peak RSS $(awk '{printf "%.0f", $2 / 1024}' "$W/time") MiB: $SPS M samples/s/core"
}

# instr BIN: callgrind instructions per sample of dist on the small pair
instr() {
    valgrind --tool=callgrind --callgrind-out-file=/dev/null "$1" dist -T 1 --json "$W/s.srm" "$W/s-dec.srm" \
        >"$W/cg.json" 2>"$W/cg.err" || { echo 0; return; }
    refs=$(grep -o 'refs: *[0-9,]*' "$W/cg.err" | tr -d ', refs:')
    n=$(sed 's/.*"samples_ab": \([0-9]*\), "samples_ba": \([0-9]*\).*/\1 \2/' "$W/cg.json" | awk '{print $1 + $2}')
    awk -v r="$refs" -v n="$n" 'BEGIN { printf "%.0f", r / n }'
}

echo "  input: gen --base bunny-disk3.obj --levels $L and its encode --rate 2 + decode"
run "$SRS" "this build, in memory" && new_ram=$SPS
run "$SRS" "this build, --mem 64M" --mem 64M && new_mem=$SPS
cmp -s "$W/this build, in memory.json" "$W/this build, --mem 64M.json" && echo "  same JSON in memory and at --mem 64M" ||
    echo "  JSON DIFFERS between in memory and --mem 64M"
# target: 2 M samples/s per core, both runs
target() { awk -v s="$2" 'BEGIN { printf "%s", (s >= 2 ? "met" : "NOT met") }'; }
echo "  target >= 2 M samples/s/core: in memory $new_ram ($(target ram "$new_ram")), --mem 64M $new_mem ($(target mem "$new_mem"))"
if [ -n "$REF" ]; then
    run "$REF" "reference, in memory" && ref_ram=$SPS
    run "$REF" "reference, --mem 64M" --mem 64M && ref_mem=$SPS
    cmp -s "$W/this build, in memory.json" "$W/reference, in memory.json" && echo "  same JSON as the reference" ||
        echo "  JSON DIFFERS from the reference"
    echo "  speed ratio, this build / reference: in memory $(awk -v a="$new_ram" -v b="$ref_ram" 'BEGIN { printf "%.2f", (b > 0 ? a / b : 0) }'), --mem 64M $(awk -v a="$new_mem" -v b="$ref_mem" 'BEGIN { printf "%.2f", (b > 0 ? a / b : 0) }')"
fi
if command -v valgrind >/dev/null 2>&1; then
    i_new=$(instr "$SRS")
    echo "  callgrind, level-1 pair: this build $i_new instructions per sample"
    if [ -n "$REF" ]; then
        i_ref=$(instr "$REF")
        echo "  callgrind, level-1 pair: reference $i_ref instructions per sample; ratio $(awk -v a="$i_new" -v b="$i_ref" 'BEGIN { printf "%.3f", (b > 0 ? a / b : 0) }')"
    fi
else
    echo "  valgrind missing: no instruction counts"
fi
