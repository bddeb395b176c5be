# bench_foundation.sh -- import, export and gen throughput; gen's peak RSS at
# two sizes above 100 M triangles (issue 2).
. bench/common.sh
echo "== foundation: import / export / gen"
machine
# tetrahedron, 9 levels: 1,048,576 faces, 524,290 vertices
"$SRS" -f gen --base tetrahedron --levels 9 -o "$W/t9.srm" 2>/dev/null
NV=$("$SRS" info --json "$W/t9.srm" | sed 's/.*"vertices":\([0-9]*\),"faces":1048576.*/\1/')
measure "export obj" "$SRS" -f export "$W/t9.srm" -o "$W/t9.obj" &&
    echo "  export OBJ        1,048,576 faces: $SECS s ($(rate "$NV" "$SECS") M vertices/s), peak RSS $RSS_MB MiB"
measure "export ply" "$SRS" -f export "$W/t9.srm" --binary -o "$W/t9.ply" &&
    echo "  export PLY bin    1,048,576 faces: $SECS s ($(rate "$NV" "$SECS") M vertices/s), peak RSS $RSS_MB MiB"
measure "import obj" "$SRS" -f import "$W/t9.obj" -o "$W/a.srm" &&
    echo "  import OBJ        1,048,576 faces: $SECS s ($(rate "$NV" "$SECS") M vertices/s), peak RSS $RSS_MB MiB"
measure "import ply" "$SRS" -f import "$W/t9.ply" -o "$W/b.srm" &&
    echo "  import PLY bin    1,048,576 faces: $SECS s ($(rate "$NV" "$SECS") M vertices/s), peak RSS $RSS_MB MiB"
rm -f "$W"/t9.* "$W/a.srm" "$W/b.srm"
for L in 11 12; do
    F=$((8 << (2 * L)))
    measure "gen $L" "$SRS" -f gen --base octahedron --levels $L --f32 -o "$W/g.srm" || continue
    V=$(( (F / 2) + 2 ))
    echo "  gen octahedron L$L f32: $F triangles, $V vertices, $SECS s ($(rate $V "$SECS") M vertices/s), peak RSS $RSS_MB MiB, file $(($(wc -c < "$W/g.srm") >> 20)) MiB"
    if [ "$L" = 11 ]; then
        measure "export 11" sh -c "'$SRS' export '$W/g.srm' --binary --format ply -o - > /dev/null" &&
            echo "  export L11 -> binary PLY (pipe): $SECS s ($(rate $V "$SECS") M vertices/s), peak RSS $RSS_MB MiB"
    fi
    rm -f "$W/g.srm"
done
