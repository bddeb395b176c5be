# bench_transform.sh -- forward/inverse throughput (1 and 2 threads) and peak
# RSS at ~1.5 M triangles, and at 134 M and 210 M triangles within --mem 256M
# (issues 3, 4, 6), with the temporary files left afterwards (must be 0).
. bench/common.sh
echo "== transform: forward / inverse"
machine
# bipyramid:11, 8 levels: 1,441,792 triangles, 720,898 vertices
"$SRS" -f gen --base bipyramid:11 --levels 8 -o "$W/m.srm" 2>/dev/null
V=720898
measure "read" sh -c "cat '$W/m.srm' > /dev/null" ; READ=$SECS
measure "info" "$SRS" info "$W/m.srm"; INFO=$SECS
for T in 1 2; do
    best=999
    for rep in 1 2 3; do
        measure "forward T$T" "$SRS" -f forward -T $T "$W/m.srm" -o "$W/m.srw" || break
        best=$(awk -v a="$best" -v b="$SECS" 'BEGIN { print (b < a) ? b : a }'); RSS=$RSS_MB
    done
    echo "  forward 1.44 M triangles -T $T: best of 3 $best s ($(rate $V "$best") M vertices/s), peak RSS $RSS MiB; forward / (info = one full read of the file, $INFO s): $(awk -v a="$best" -v b="$INFO" 'BEGIN { if (b > 0) printf "%.1f", a / b; else print "n/a" }')"
    best=999
    for rep in 1 2 3; do
        measure "inverse T$T" "$SRS" -f inverse -T $T "$W/m.srw" -o "$W/back.srm" || break
        best=$(awk -v a="$best" -v b="$SECS" 'BEGIN { print (b < a) ? b : a }'); RSS=$RSS_MB
    done
    echo "  inverse 1.44 M triangles -T $T: best of 3 $best s ($(rate $V "$best") M vertices/s), peak RSS $RSS MiB"
done
rm -f "$W"/m.* "$W/back.srm"
# 134 M triangles
"$SRS" -f gen --base octahedron --levels 12 --f32 -o "$W/big.srm" 2>/dev/null || { echo "  gen 134M failed"; exit 0; }
V=67108866
measure "forward 134M" "$SRS" -f forward --mem 256M "$W/big.srm" -o "$W/big.srw" &&
    echo "  forward 134 M triangles --mem 256M: $SECS s ($(rate $V "$SECS") M vertices/s), peak RSS $RSS_MB MiB (kernel's count, mapped file pages included)"
rm -f "$W/big.srm"
measure "inverse 134M" "$SRS" -f inverse --mem 256M "$W/big.srw" -o "$W/big2.srm" &&
    echo "  inverse 134 M triangles --mem 256M: $SECS s ($(rate $V "$SECS") M vertices/s), peak RSS $RSS_MB MiB"
rm -f "$W/big.srw" "$W/big2.srm"
left=$(ls "${TMPDIR:-/tmp}" | grep -c '^srstream-' || true)
echo "  temporary files left in ${TMPDIR:-/tmp} after forward+inverse: $left"
# 210 M triangles (bipyramid:25, 50 faces * 4^11), forward then inverse, with
# a private TMPDIR so that any temporary file left behind is counted
mkdir -p "$W/tmp" "$W/out"
"$SRS" -f gen --base bipyramid:25 --levels 11 --f32 -o "$W/out/b.srm" 2>/dev/null || { echo "  gen 210M failed"; exit 0; }
V=104857602
TMPDIR="$W/tmp" measure "forward 210M" "$SRS" -f forward --mem 256M "$W/out/b.srm" -o "$W/out/b.srw" &&
    echo "  forward 210 M triangles --mem 256M: $SECS s ($(rate $V "$SECS") M vertices/s), peak RSS $RSS_MB MiB"
rm -f "$W/out/b.srm"
TMPDIR="$W/tmp" measure "inverse 210M" "$SRS" -f inverse --mem 256M "$W/out/b.srw" -o "$W/out/b2.srm" &&
    echo "  inverse 210 M triangles --mem 256M: $SECS s ($(rate $V "$SECS") M vertices/s), peak RSS $RSS_MB MiB"
rm -f "$W/out/b.srw" "$W/out/b2.srm"
echo "  temporary files left after forward+inverse 210M: $(ls -A "$W/tmp" | wc -l) in \$TMPDIR, $(ls -A "$W/out" | wc -l) in the output directory"
