# bench_codec.sh -- the .srz coder's throughput at the full rate (all bit
# planes) of a 4.2 M-vertex mesh (srstream gen --levels 10), on 1 and 2
# threads: wall and CPU seconds (CPU: the figure to read on a loaded
# machine) and peak RSS; the streams of both thread counts must be the same
# bytes. Printed, never asserted (CODER.md §2).
. bench/common.sh
echo "== codec: encode / decode at the full rate"
machine
mkdir -p "$W"
"$SRS" -f gen --levels 10 -o "$W/m.srm" 2>/dev/null || { echo "  gen failed"; exit 0; }
"$SRS" -f forward "$W/m.srm" -o "$W/m.srw" 2>/dev/null || { echo "  forward failed"; exit 0; }
V=4194306 # octahedron, 10 levels: 4^10 * 4 + 2
rm -f "$W/m.srm"
# run LABEL CMD...: wall s, CPU s (user + sys), peak RSS MiB into WALL CPU RSS
run() {
    label=$1; shift
    /usr/bin/time -f '%e %U %S %M' -o "$W/time" "$@" > /dev/null 2> "$W/err" || {
        echo "  $label: FAILED: $(tail -n 2 "$W/err")"; return 1; }
    WALL=$(awk '{print $1}' "$W/time"); CPU=$(awk '{printf "%.2f", $2 + $3}' "$W/time")
    RSS=$(awk '{printf "%.1f", $4 / 1024}' "$W/time")
}
# a .srw with the default step of this mesh (diagonal / 2^16): the encoder
# reads and codes, no transform
for T in 1 2; do
    run "encode T$T" "$SRS" -f -q encode -T $T "$W/m.srw" --step 5.3e-5 -o "$W/m$T.srz" || break
    echo "  encode .srw -T $T ($V vertices, $(wc -c < "$W/m$T.srz") bytes): $WALL s wall, $CPU s CPU ($(rate "$V" "$CPU") M vertices per CPU second), peak RSS $RSS MiB"
done
cmp -s "$W/m1.srz" "$W/m2.srz" && echo "  streams of -T 1 and -T 2: identical" || echo "  streams of -T 1 and -T 2: DIFFERENT"
for T in 1 2; do
    run "decode T$T" "$SRS" -f -q decode -T $T "$W/m1.srz" -o "$W/d.srm" || break
    echo "  decode to .srm -T $T (decoding, inverse transform, writing): $WALL s wall, $CPU s CPU ($(rate "$V" "$CPU") M vertices per CPU second), peak RSS $RSS MiB"
done
