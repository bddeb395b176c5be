# bench_rd_shallow.sh -- the shallow meshes (the shared meshes exported at
# level 2: 2 levels over a base of a few hundred faces) against Draco at
# equal rate: for each Draco stream (draco_encoder -qp Q -cl 10 on the
# exported OBJ, Q = 6..16), srstream encode --rate at Draco's bits per
# vertex (the defaults: --scheme auto and the base grid chosen for the
# budget, docs/spec/BASECODE.md §4), both measured with srstream dist
# against the same original. Figures are printed, never asserted; target
# (issue 16): srstream >= Draco + 3 dB surface PSNR at every rate from
# Draco's smallest stream up to 16 bits per vertex. See docs/notes/RD.md.
. bench/common.sh
echo "== rate-distortion on shallow meshes: srstream encode --rate vs Draco at equal rate"
machine
QPS=${DRACO_QP:-"6 7 8 9 10 11 12 13 14 16"}
command -v draco_encoder >/dev/null 2>&1 && command -v draco_decoder >/dev/null 2>&1 || {
    echo "  draco_encoder/draco_decoder not found (Debian package draco): nothing to compare"; exit 0; }
D=$(for d in "${SRS_DATA:-}" ../shared/data; do [ -n "$d" ] && [ -f "$d/README.md" ] && { echo "$d"; break; }; done)
[ -n "$D" ] || { echo "  ../shared/data not found: skipped"; exit 0; }
psnr() { "$SRS" dist "$1" "$2" --json 2>/dev/null | sed -n 's/.*"psnr": \([-0-9.e+]*\).*/\1/p'; }
for f in bunny-disk3.obj torusknot4.off bunny-octa6.off; do
    [ -f "$D/$f" ] || continue
    n=${f%.*}
    "$SRS" -f -q import "$D/$f" -o "$W/$n.srm" && "$SRS" -f -q export "$W/$n.srm" --level 2 -o "$W/$n-l2.obj" &&
        "$SRS" -f -q import "$W/$n-l2.obj" -o "$W/$n-l2.srm" || { echo "  $n: import/export failed"; continue; }
    m=$W/$n-l2.srm
    nv=$("$SRS" info --json "$m" | sed 's/.*"vertices":\([0-9]*\).*/\1/')
    echo
    echo "-- $n-l2 ($nv vertices; srstream export $n.srm --level 2, then import)"
    printf '  %-8s %8s %8s %8s %10s %10s %8s\n' "draco qp" "bytes" "bpv" "Draco dB" "srs bytes" "srs dB" "diff"
    for q in $QPS; do
        draco_encoder -i "$W/$n-l2.obj" -o "$W/d.drc" -qp "$q" -cl 10 > /dev/null 2>&1 &&
            draco_decoder -i "$W/d.drc" -o "$W/d.ply" > /dev/null 2>&1 || { echo "  draco -qp $q: failed"; continue; }
        bytes=$(wc -c < "$W/d.drc")
        bpv=$(awk -v b="$bytes" -v n="$nv" 'BEGIN { printf "%.6f", 8 * b / n }')
        awk -v r="$bpv" 'BEGIN { exit !(r <= 16) }' || continue
        dp=$(psnr "$m" "$W/d.ply")
        if "$SRS" -f -q encode "$m" --rate "$bpv" -o "$W/s.srz" 2>/dev/null &&
            "$SRS" -f -q decode "$W/s.srz" -o "$W/s.srm" 2>/dev/null; then
            sb=$(wc -c < "$W/s.srz"); sp=$(psnr "$m" "$W/s.srm")
        else
            sb=-; sp=-
        fi
        awk -v q="$q" -v b="$bytes" -v r="$bpv" -v d="$dp" -v sb="$sb" -v s="$sp" \
            'BEGIN { printf "  %-8s %8d %8.4f %8.2f %10s %10s %8s\n", q, b, r, d, sb,
                     s == "-" ? "-" : sprintf("%.2f", s), s == "-" ? "-" : sprintf("%+.2f", s - d) }'
    done
done
