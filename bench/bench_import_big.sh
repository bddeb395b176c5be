# bench_import_big.sh -- import of big shuffled meshes within --mem (issue
# 14): a binary PLY of 201 M triangles (bipyramid:24 base, 11 levels) at
# --mem 256M and an OBJ of 50 M triangles (10 levels) at --mem 256M: wall
# and CPU time, peak RSS, and the peak temporary disk (the unlinked files
# the import holds in $TMPDIR, sampled every half second through /proc).
# Hours and about 40 GB of disk at full size, so `make bench` skips it
# unless BIG=1; LEVELS_PLY / LEVELS_OBJ scale it down (each level less is a
# quarter of the triangles).
. bench/common.sh
echo "== import of big shuffled meshes at --mem 256M"
if [ "${BIG:-0}" != 1 ]; then echo "  skipped: set BIG=1 (hours, about 40 GB of disk)"; exit 0; fi
machine
LP=${LEVELS_PLY:-11}
LO=${LEVELS_OBJ:-10}
mkdir -p "$W/tmp"

# temp_peak PID: the largest total size of the files that PID's child (the
# import under GNU time) holds in $W/tmp, sampled until PID is done (a
# zombie still answers kill -0: its state is read instead); in MiB
temp_peak() {
    max=0
    while [ -r /proc/"$1"/stat ] && [ "$(cut -d' ' -f3 /proc/"$1"/stat 2>/dev/null)" != Z ]; do
        s=0
        c=$(cat /proc/"$1"/task/"$1"/children 2>/dev/null)
        for l in /proc/${c:-none}/fd/*; do
            case $(readlink "$l" 2>/dev/null) in
            "$W/tmp/"*) s=$((s + $(stat -L -c %b "$l" 2>/dev/null || echo 0) * 512)) ;;
            esac
        done
        [ $s -gt $max ] && max=$s
        sleep 0.5
    done
    awk -v b=$max 'BEGIN { printf "%.0f", b / 1048576 }'
}

# big LABEL FILE TRIANGLES
big() {
    TMPDIR="$W/tmp" /usr/bin/time -f '%e %M %U %S' -o "$W/time2" "$SRS" -f import --mem 256M "$2" -o "$W/o.srm" \
        >/dev/null 2>"$W/stderr" &
    tp=$(temp_peak $!)
    wait $! || { echo "  $1: FAILED: $(tail -n 3 "$W/stderr")"; return 1; }
    echo "  $1, $3 triangles: $(awk '{print $1}' "$W/time2") s wall, $(cpu) s CPU, peak RSS $(awk '{printf "%.1f", $2/1024}' "$W/time2") MiB, peak temporary disk $tp MiB"
    rm -f "$W/o.srm"
}

for f in ply obj; do
    L=$LP; bin=--binary
    [ $f = obj ] && L=$LO && bin=
    T=$((48 * (1 << (2 * L))))
    "$SRS" -f gen --base bipyramid:24 --levels $L --f32 -o "$W/m.srm" 2>/dev/null || { echo "  gen failed"; exit 0; }
    "$SRS" -f export --mem 256M --order shuffled --seed 1 $bin "$W/m.srm" -o "$W/s.$f" 2>/dev/null || { echo "  export failed"; exit 0; }
    rm -f "$W/m.srm"
    big "import $f (bipyramid:24, $L levels, $(wc -c <"$W/s.$f") bytes)" "$W/s.$f" $T
    rm -f "$W/s.$f"
done
