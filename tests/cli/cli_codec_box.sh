# cli_codec_box.sh -- `srstream decode --box`: a region of a stream equals
# the whole decode on its vertices (bit for bit: the same text), holds the
# patches of the faces its box selects, and says how many bytes it read;
# on generated meshes and the shared ones, boxes empty, everything, small,
# across a base edge, on a prefix; bad boxes are usage errors.
# Run by tools/run-tests.sh with $SRS = the binary.
. "$(dirname "$0")/clitest.sh"

# jnum KEY FILE: a number of a one-line JSON object
jnum() { sed -n "s/.*\"$1\": \([-0-9.e+]*\).*/\1/p" "$2"; }

# region NAME SRZ PER FULL.obj BOX [BYTES]: decodes BOX to NAME.obj and
# checks its vertices are among the whole decode's, its triangles PER (4^N)
# per selected base face, and the bytes it read at most the stream's
region() {
    rn=$1 rsrz=$2 rlv=$3 rfull=$4 rbox=$5 rbytes=${6:-}
    set -- "$SRS" -f decode "$rsrz" --box "$rbox" -o "$T/$rn.obj" --json
    [ -n "$rbytes" ] && set -- "$@" --bytes "$rbytes"
    if ! "$@" > "$T/$rn.json" 2>"$T/$rn.err"; then fail "$rn: $(head -c 300 "$T/$rn.err")"; return; fi
    grep -q "region: .* bytes read" "$T/$rn.err" && ok "$rn: reports bytes read" || fail "$rn: no region note"
    grep '^v ' "$T/$rn.obj" | sort -u > "$T/$rn.v"
    grep '^v ' "$rfull" | sort -u > "$T/$rn.fv"
    missing=$(comm -23 "$T/$rn.v" "$T/$rn.fv" | wc -l)
    [ "$missing" = 0 ] && ok "$rn: vertices are the whole decode's" || fail "$rn: $missing vertices not in the whole decode"
    faces=$(jnum region_faces "$T/$rn.json")
    tris=$(grep -c '^f ' "$T/$rn.obj")
    [ "$tris" = $((faces * rlv)) ] && ok "$rn: $faces base faces, $tris triangles" ||
        fail "$rn: $tris triangles for $faces base faces ($rlv each)"
    read_b=$(jnum bytes_read "$T/$rn.json")
    [ "$read_b" -le "$(wc -c < "$rsrz")" ] && ok "$rn: $read_b bytes read" || fail "$rn: $read_b bytes read"
}

# boxes FILE.srm NAME: every check on one mesh
boxes() {
    bm=$1 bn=$2
    check "$bn: encode" "$SRS" -f -q encode "$bm" -o "$T/$bn.srz"
    check "$bn: decode" "$SRS" -f -q decode "$T/$bn.srz" -o "$T/$bn.full.obj"
    # the decoded M^0 at the size of the input: what the box is tested against
    check "$bn: decode M^0" "$SRS" -f -q decode "$T/$bn.srz" --level 0 -o "$T/$bn.base.obj"
    blv=$(($(grep -c '^f ' "$T/$bn.full.obj") / $(grep -c '^f ' "$T/$bn.base.obj")))
    lo=$("$SRS" info "$bm" | sed -n 's/^bbox *\[\([^]]*\)\] - \[\([^]]*\)\].*/\1/p')
    hi=$("$SRS" info "$bm" | sed -n 's/^bbox *\[\([^]]*\)\] - \[\([^]]*\)\].*/\2/p')
    set -- $lo $hi
    x0=$1 y0=$2 z0=$3 x1=$4 y1=$5 z1=$6
    cx=$(awk -v a="$x0" -v b="$x1" 'BEGIN { printf "%.9g", (a + b) / 2 }')
    cy=$(awk -v a="$y0" -v b="$y1" 'BEGIN { printf "%.9g", (a + b) / 2 }')
    cz=$(awk -v a="$z0" -v b="$z1" 'BEGIN { printf "%.9g", (a + b) / 2 }')
    region "$bn.all" "$T/$bn.srz" "$blv" "$T/$bn.full.obj" "-1e30,-1e30,-1e30,1e30,1e30,1e30"
    [ "$(grep -c '^f ' "$T/$bn.all.obj")" = "$(grep -c '^f ' "$T/$bn.full.obj")" ] &&
        cmp -s "$T/$bn.all.obj" "$T/$bn.full.obj" && ok "$bn: everything is the whole decode" ||
        fail "$bn: everything differs from the whole decode"
    [ "$(jnum bytes_read "$T/$bn.all.json")" = "$(wc -c < "$T/$bn.srz")" ] && ok "$bn: everything reads it all" ||
        fail "$bn: everything read $(jnum bytes_read "$T/$bn.all.json") bytes"
    region "$bn.empty" "$T/$bn.srz" "$blv" "$T/$bn.full.obj" "1e20,1e20,1e20,2e20,2e20,2e20"
    [ "$(jnum region_faces "$T/$bn.empty.json")" = 0 ] && [ "$(jnum blocks_read "$T/$bn.empty.json")" = 0 ] &&
        ok "$bn: an empty box reads no block" || fail "$bn: an empty box read blocks"
    region "$bn.half" "$T/$bn.srz" "$blv" "$T/$bn.full.obj" "$x0,$y0,$z0,$cx,$y1,$z1"
    region "$bn.small" "$T/$bn.srz" "$blv" "$T/$bn.full.obj" "$cx,$cy,$cz,$cx,$cy,$cz"
    # across a base edge: around the midpoint of the first base triangle's
    # first edge, which both triangles' bounding boxes hold
    mid=$(awk '/^v / { n++; x[n] = $2; y[n] = $3; z[n] = $4 }
               /^f / { split($2, a, "/"); split($3, b, "/"); i = a[1]; j = b[1];
                       printf "%.9g,%.9g,%.9g", (x[i] + x[j]) / 2, (y[i] + y[j]) / 2, (z[i] + z[j]) / 2; exit }' "$T/$bn.base.obj")
    e=$(awk -v a="$x0" -v b="$x1" 'BEGIN { printf "%.9g", (b - a) / 100 }')
    ebox=$(echo "$mid" | awk -F, -v e="$e" '{ printf "%.9g,%.9g,%.9g,%.9g,%.9g,%.9g", $1 - e, $2 - e, $3 - e, $1 + e, $2 + e, $3 + e }')
    region "$bn.edge" "$T/$bn.srz" "$blv" "$T/$bn.full.obj" "$ebox"
    [ "$(jnum region_faces "$T/$bn.edge.json")" -ge 2 ] && ok "$bn: a box across a base edge selects both faces" ||
        fail "$bn: a box across a base edge selects $(jnum region_faces "$T/$bn.edge.json") faces"
    # threads do not change a region; a coarser level is the whole decode's too
    check "$bn: a region on 2 threads" sh -c "'$SRS' -q decode -T 2 '$T/$bn.srz' --box '$x0,$y0,$z0,$cx,$y1,$z1' --format obj -o - | cmp - '$T/$bn.half.obj'"
    check "$bn: decode level 1" "$SRS" -f -q decode "$T/$bn.srz" --level 1 -o "$T/$bn.l1.obj"
    check "$bn: a region of level 1" "$SRS" -f -q decode "$T/$bn.srz" --level 1 --box "$x0,$y0,$z0,$cx,$y1,$z1" -o "$T/$bn.rl1.obj"
    grep '^v ' "$T/$bn.rl1.obj" | sort -u > "$T/$bn.rl1.v"
    grep '^v ' "$T/$bn.l1.obj" | sort -u > "$T/$bn.l1.v"
    [ -s "$T/$bn.rl1.v" ] && [ "$(comm -23 "$T/$bn.rl1.v" "$T/$bn.l1.v" | wc -l)" = 0 ] &&
        [ "$(grep -c '^f ' "$T/$bn.rl1.obj")" = $(($(jnum region_faces "$T/$bn.half.json") * 4)) ] &&
        ok "$bn: the level-1 region is the level-1 decode's" || fail "$bn: the level-1 region differs"
    # a prefix: the region of the prefix's whole decode
    bb=$(($(wc -c < "$T/$bn.srz") / 2))
    check "$bn: decode prefix" "$SRS" -f -q decode "$T/$bn.srz" --bytes $bb -o "$T/$bn.pfull.obj"
    region "$bn.prefix" "$T/$bn.srz" "$blv" "$T/$bn.pfull.obj" "$x0,$y0,$z0,$cx,$y1,$z1" $bb
}

"$SRS" gen --levels 5 -o "$T/g.srm" 2>/dev/null || fail "gen closed"
"$SRS" gen --base disk --levels 4 -o "$T/d.srm" 2>/dev/null || fail "gen open"
boxes "$T/g.srm" gen-octahedron
boxes "$T/d.srm" gen-disk

D=$(data_dir)
if [ -n "$D" ]; then
    for f in bunny-disk3.obj bunny-octa6.off torusknot4.off; do
        check "import $f" "$SRS" -f -q import "$D/$f" -o "$T/${f%.*}.srm"
        boxes "$T/${f%.*}.srm" "${f%.*}"
    done
else
    skip "shared meshes: ../shared/data is absent"
fi

# usage errors
check "encode for the usage checks" "$SRS" -f -q encode "$T/g.srm" -o "$T/u.srz"
for bad in "1,2,3" "0,0,0,1,1" "1,0,0,0,1,1" "0,0,0,1,1,nan" "0,0,0,1,1,1,1" "a,b,c,d,e,f"; do
    "$SRS" -f decode "$T/u.srz" --box "$bad" -o "$T/u.obj" 2>"$T/err"
    [ $? = 2 ] && ok "bad box '$bad' is a usage error" || fail "bad box '$bad': $(cat "$T/err")"
done
"$SRS" -f decode "$T/u.srz" --box 0,0,0,1,1,1 -o "$T/u.srm" 2>"$T/err"
[ $? = 2 ] && grep -q "flat mesh" "$T/err" && ok "a region to .srm is a usage error" || fail "region to .srm: $(cat "$T/err")"
check "a region to stdout with --format" sh -c "'$SRS' -q decode '$T/u.srz' --box 0,0,0,1,1,1 --format off -o - | head -1 | grep -q OFF"
summary
