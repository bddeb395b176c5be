# bench_codec_mem.sh -- encode and decode within --mem (issue 15, item 4):
# a 4.2 M-vertex mesh coded and decoded in memory (--mem 8G) and at --mem
# 256M, 64M and 32M, in the same run: wall and CPU time, peak RSS, and the
# temporary disk the run held at most (its unlinked temporary files, the
# blocks of /proc/PID/fd entries marked deleted, sampled every 0.05 s).
# Every bounded stream and decoded mesh is compared with the in-memory one.
. bench/common.sh
echo "== codec within --mem: encode and decode, in memory and bounded"
machine
# octahedron, 10 levels: 4,194,306 vertices, 8,388,608 triangles
"$SRS" -f gen --base octahedron --levels 10 --f32 -o "$W/m.srm" 2>/dev/null || { echo "  gen failed"; exit 0; }
"$SRS" -f forward "$W/m.srm" -o "$W/m.srw" 2>/dev/null || { echo "  forward failed"; exit 0; }
rm -f "$W/m.srm"
V=4194306
mkdir -p "$W/tmp"

# run_disk LABEL CMD...: run_cpu's figures plus the peak temporary disk
run_disk() {
    label=$1; shift
    TMPDIR="$W/tmp" /usr/bin/time -f '%e %M %U %S' -o "$W/time2" "$@" >/dev/null 2>"$W/stderr" &
    pid=$!
    most=0
    while kill -0 $pid 2>/dev/null; do
        kib=0
        for p in $(pgrep -P $pid) $pid; do
            for f in /proc/$p/fd/*; do
                case $(readlink "$f" 2>/dev/null) in
                *"(deleted)") kib=$((kib + $(stat -L -c '%b * %B / 1024' "$f" 2>/dev/null || echo 0))) ;;
                esac
            done
        done
        [ $kib -gt $most ] && most=$kib
        sleep 0.05
    done
    wait $pid || { echo "  $label: FAILED: $(tail -n 3 "$W/stderr")"; return 1; }
    echo "  $label: $(awk '{print $1}' "$W/time2") s wall, $(cpu) s CPU ($(rate $V "$(cpu)") M vertices/s of CPU), peak RSS $(awk '{printf "%.1f", $2/1024}' "$W/time2") MiB, temporary disk $(awk -v k=$most 'BEGIN {printf "%.1f", k / 1024}') MiB"
}

run_disk "encode, in memory (--mem 8G)" "$SRS" -f encode --mem 8G "$W/m.srw" -o "$W/ram.srz"
for m in 256M 64M 32M; do
    run_disk "encode --mem $m" "$SRS" -f encode --mem $m "$W/m.srw" -o "$W/b.srz"
    cmp -s "$W/ram.srz" "$W/b.srz" && echo "    same stream" || echo "    STREAMS DIFFER"
done
run_disk "decode, in memory (--mem 8G)" "$SRS" -f decode --mem 8G "$W/ram.srz" -o "$W/ram.srm"
for m in 256M 64M 32M; do
    run_disk "decode --mem $m" "$SRS" -f decode --mem $m "$W/ram.srz" -o "$W/b.srm"
    cmp -s "$W/ram.srm" "$W/b.srm" && echo "    same mesh" || echo "    MESHES DIFFER"
done
echo "  stream: $(wc -c <"$W/ram.srz") bytes; left in \$TMPDIR: $(ls -A "$W/tmp" | wc -l) files"
