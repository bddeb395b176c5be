# bench_dist_big.sh -- dist of two big meshes within --mem (issue 14's
# benchmark): two gen meshes of 50,331,648 triangles (25,165,826 vertices;
# --base bipyramid:24 --levels 10, the second with another seed), measured
# with `dist -T 1 --mem 256M`: time (wall and CPU), peak RSS, and the
# temporary disk used at most (the allocated blocks of the run's unlinked
# temporary files, read through /proc/PID/fd once a second). Hours at that
# size, so it runs only when asked: BIG=1 (as every hours-long benchmark). DIST_BIG_LEVELS (10),
# DIST_BIG_MEM (256M) and DIST_BIG_SAMPLES (dist's default, 10 per vertex)
# scale it down; the JSON is printed for comparison between runs.
. bench/common.sh
echo "== dist: big meshes within --mem"
if [ "${BIG:-0}" != 1 ]; then
    echo "  skipped: set BIG=1 (50 M triangles take hours; DIST_BIG_LEVELS scales it)"
    exit 0
fi
machine
L=${DIST_BIG_LEVELS:-10}
MEM=${DIST_BIG_MEM:-256M}
SAMP=${DIST_BIG_SAMPLES:+--samples $DIST_BIG_SAMPLES}
mkdir -p "$W/tmp"
for s in 1 2; do
    "$SRS" -f gen -T 1 --base bipyramid:24 --levels "$L" --seed $s --f32 -o "$W/m$s.srm" 2>"$W/stderr" ||
        { echo "  gen failed: $(tail -n 2 "$W/stderr")"; exit 0; }
done
echo "  inputs: gen --base bipyramid:24 --levels $L --f32 (seeds 1 and 2): $(($(stat -c %s "$W/m1.srm") / 1048576)) MiB each"

# tmp_kib PID: KiB allocated by PID's open files under $W/tmp (unlinked
# temporary files still count: they are read through the descriptors)
tmp_kib() {
    for f in /proc/"$1"/fd/*; do
        case "$(readlink "$f" 2>/dev/null)" in
        "$W/tmp/"*) stat -L -c '%b %B' "$f" 2>/dev/null ;;
        esac
    done | awk '{ s += $1 * $2 } END { printf "%d", s / 1024 }'
}

TMPDIR="$W/tmp" /usr/bin/time -f '%e %M %U %S' -o "$W/time" "$SRS" dist -T 1 --json --mem "$MEM" $SAMP \
    "$W/m1.srm" "$W/m2.srm" >"$W/d.json" 2>"$W/stderr" &
tp=$!
maxk=0
while kill -0 $tp 2>/dev/null; do
    for c in $(cat /proc/$tp/task/*/children 2>/dev/null); do
        k=$(tmp_kib "$c")
        [ "$k" -gt "$maxk" ] && maxk=$k
    done
    sleep 1
done
wait $tp || { echo "  dist FAILED: $(tail -n 3 "$W/stderr")"; exit 0; }
echo "  dist -T 1 --mem $MEM${SAMP:+ $SAMP}: $(awk '{printf "%s s wall, %.1f s CPU, peak RSS %.1f MiB", $1, $3 + $4, $2 / 1024}' "$W/time"), temporary disk at most $((maxk / 1024)) MiB"
n=$(sed 's/.*"samples_ab": \([0-9]*\), "samples_ba": \([0-9]*\).*/\1 \2/' "$W/d.json" | awk '{print $1 + $2}')
echo "  $n samples: $(rate "$n" "$(awk '{print $3 + $4}' "$W/time")") M samples/s/core"
left=$(ls -A "$W/tmp" | wc -l)
echo "  temporary files left: $left"
echo "  $(cat "$W/d.json")"
