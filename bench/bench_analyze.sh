# bench_analyze.sh -- analyze time and peak RSS at ~1.3 M triangles and at
# 134 M triangles within --mem 256M (issue 4); encode/decode speed (issue 5);
# a 210 M-triangle `gen | analyze` pipeline (issue 6).
. bench/common.sh
echo "== analyze / encode / decode"
machine
"$SRS" -f gen --base icosahedron --levels 8 -o "$W/i8.srm" 2>/dev/null   # 1,310,720 triangles
V=655362
for T in 1 2; do
    best=999
    for rep in 1 2 3; do
        measure "analyze T$T" "$SRS" analyze -T $T "$W/i8.srm" || break
        best=$(awk -v a="$best" -v b="$SECS" 'BEGIN { print (b < a) ? b : a }'); RSS=$RSS_MB
    done
    echo "  analyze 1.31 M triangles -T $T: best of 3 $best s, peak RSS $RSS MiB"
done
measure "encode" "$SRS" -f encode "$W/i8.srm" -o "$W/i8.srz" &&
    echo "  encode 1.31 M triangles: $SECS s ($(rate $V "$SECS") M vertices/s), peak RSS $RSS_MB MiB, $(wc -c < "$W/i8.srz") bytes"
measure "decode" "$SRS" -f decode "$W/i8.srz" -o "$W/i8b.srm" &&
    echo "  decode 1.31 M triangles: $SECS s ($(rate $V "$SECS") M vertices/s), peak RSS $RSS_MB MiB"
rm -f "$W"/i8*
"$SRS" -f gen --base octahedron --levels 12 --f32 -o "$W/big.srm" 2>/dev/null
measure "analyze 134M" "$SRS" analyze --mem 256M "$W/big.srm" &&
    echo "  analyze 134 M triangles --mem 256M: $SECS s, peak RSS $RSS_MB MiB (kernel's count, mapped file pages included)"
rm -f "$W/big.srm"
# bipyramid:25 has 50 faces: 50 * 4^11 = 209,715,200 triangles
measure "gen | analyze 210M" sh -c "'$SRS' gen --base bipyramid:25 --levels 11 --f32 -o - | '$SRS' analyze --mem 256M -" &&
    echo "  gen | analyze 210 M triangles --mem 256M: $SECS s, peak RSS of the pipeline's largest process $RSS_MB MiB"
