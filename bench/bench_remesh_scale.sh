# bench_remesh_scale.sh -- srstream remesh at scale: a shared irregular mesh
# refined K x K per triangle and perturbed (bench/refine_ply.c, binary PLY),
# then remeshed end to end (parse, simplify to 1 % of the faces, place
# SCALE_LEVELS levels, write, measure the distance) on one core: wall and
# CPU time, peak RSS per input triangle (issue 17's target: <= 200 bytes),
# input triangles per CPU second (target: >= 1 M/s). The defaults make
# 10.24 M triangles (bunny-7k, K = 26), an hour or more of CPU, so that size
# runs only when asked: BIG=1 (as every hours-long benchmark); without it
# the run is K = 2 and 4. SCALE_K="4 8" chooses the inputs.
# --mem is the remesh's own estimate of its need (the run is refused below
# it), read from a refused run. With Embree 3 (Debian's libembree-dev)
# present, bench/embree_vs_bvh.c compares the placement's two queries on
# each input. Figures are printed, never asserted.
. bench/common.sh
echo "== remesh at scale: refined irregular input, one core"
machine
D=$(for d in "${SRS_DATA:-}" ../shared/data; do [ -n "$d" ] && [ -d "$d/irregular" ] && { echo "$d"; break; }; done)
if [ -z "$D" ]; then echo "  ../shared/data/irregular not found: nothing to measure"; exit 0; fi
MESH=${SCALE_MESH:-bunny-7k}
if [ "${BIG:-0}" = 1 ]; then KS=${SCALE_K:-26}; else KS=${SCALE_K:-"2 4"}; fi
LEVELS=${SCALE_LEVELS:-3}
NOISE=${SCALE_NOISE:-1e-5}
CC=${CC:-cc}
# one core: remesh has no -T (its distance pass would use every CPU)
PIN=; command -v taskset >/dev/null 2>&1 && PIN="taskset -c 0"

$CC -O2 -o "$W/refine_ply" bench/refine_ply.c -lm || { echo "  refine_ply: build failed"; exit 1; }
have_embree=0
if [ -f /usr/include/embree3/rtcore.h ] && [ -f "$B/libsrstream.a" ] &&
    $CC -O2 -Isrc -Iinclude -o "$W/embree_vs_bvh" bench/embree_vs_bvh.c "$B/libsrstream.a" \
        -lembree3 -lzstd -lxxhash -lm -pthread 2>"$W/cc.err"; then
    have_embree=1
else
    echo "  Embree 3 (libembree-dev) absent or bench/embree_vs_bvh.c did not build: no query comparison"
fi

for k in $KS; do
    ply="$W/$MESH-k$k.ply"
    echo
    echo "-- $MESH refined $k x $k per triangle, noise $NOISE x diagonal"
    measure "refine_ply" "$W/refine_ply" "$D/irregular/$MESH.obj" "$k" "$ply" "$NOISE" || continue
    sed 's/^/  /' "$W/stderr"
    nf=$(sed -n 's/^element face \([0-9]*\).*/\1/p' "$ply" | head -n 1)
    bf=$((nf / 100))
    # the size the remesh needs, from its refusal of a 1 MiB budget
    "$SRS" remesh "$ply" -o "$W/r.srm" --levels "$LEVELS" --base-faces "$bf" --mem 1M 2>"$W/need" >/dev/null
    need=$(sed -n 's/.*--mem \([0-9]*\)M or more.*/\1/p' "$W/need")
    [ -n "$need" ] || { echo "  no estimate: $(cat "$W/need")"; continue; }
    echo "  $PIN srstream remesh $MESH-k$k.ply -o r.srm --levels $LEVELS --base-faces $bf --mem ${need}M --json"
    /usr/bin/time -f '%e %M %U %S' -o "$W/time2" $PIN "$SRS" -f remesh "$ply" -o "$W/r.srm" --levels "$LEVELS" \
        --base-faces "$bf" --mem "${need}M" --json >"$W/r.json" 2>"$W/stderr" || {
        echo "  remesh FAILED: $(tail -n 3 "$W/stderr")"; continue; }
    awk -v nf="$nf" -v need="$need" '{
        cpu = $3 + $4
        printf "  %d input triangles: %.1f s wall, %.1f s CPU, %.3f M input triangles per CPU second (target 1)\n", nf, $1, cpu, nf / cpu / 1e6
        printf "  peak RSS %.1f MiB = %.0f bytes per input triangle (target 200); estimate (--mem) %d MiB\n", $2 / 1024, $2 * 1024 / nf, need
    }' "$W/time2"
    sed 's/.*"base_faces": \([0-9]*\).*"faces": \([0-9]*\).*"psnr": \([^,]*\),.*/  base \1 faces, output \2 faces, PSNR to the input \3 dB/' "$W/r.json"
    if [ $have_embree = 1 ]; then
        "$W/embree_vs_bvh" "$ply" 200000 | sed 's/^/  /'
    fi
    rm -f "$ply" "$W/r.srm"
done
