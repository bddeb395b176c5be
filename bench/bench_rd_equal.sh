# bench_rd_equal.sh -- srstream against Draco at equal rate, on every shared
# mesh and its shallow version (exported at level 2: 2 levels over a base
# of a few hundred faces): for each Draco stream (draco_encoder -qp Q -cl 10
# on the exported OBJ, Q = 6..16) up to 16 bits per vertex, srstream encode
# --rate at Draco's bits per vertex (the defaults: --scheme auto, the base
# grid chosen for the budget, docs/spec/BASECODE.md §4), then decode. Both
# are measured against the same original with srstream dist (surface PSNR)
# and with bench/vpsnr.c (vertex PSNR by nearest vertex: neither coder keeps
# the vertex order). Figures are printed, never asserted; targets (issue
# 16): shallow meshes srstream >= Draco + 3 dB surface PSNR at every rate
# from Draco's smallest stream (qp 6..10) up to 16 bpv. See docs/notes/RD.md.
. bench/common.sh
echo "== srstream encode --rate vs Draco at equal rate: surface and vertex PSNR"
machine
QPS=${DRACO_QP:-"6 7 8 9 10 11 12 13 14 16"}
command -v draco_encoder >/dev/null 2>&1 && command -v draco_decoder >/dev/null 2>&1 || {
    echo "  draco_encoder/draco_decoder not found (Debian package draco): nothing to compare"; exit 0; }
D=$(for d in "${SRS_DATA:-}" ../shared/data; do [ -n "$d" ] && [ -f "$d/README.md" ] && { echo "$d"; break; }; done)
[ -n "$D" ] || { echo "  ../shared/data not found: skipped"; exit 0; }
cc -O2 -o "$W/vpsnr" bench/vpsnr.c -lm || exit 0
psnr() { "$SRS" dist "$1" "$2" --json 2>/dev/null | sed -n 's/.*"psnr": \([-0-9.e+]*\).*/\1/p'; }
f2() { case $1 in -|'') echo - ;; inf) echo inf ;; *) awk -v x="$1" 'BEGIN { printf "%.2f", x }' ;; esac; }
for f in ${EQUAL_MESHES:-bunny-disk3.obj torusknot4.off bunny-octa6.off}; do
    [ -f "$D/$f" ] || continue
    n=${f%.*}
    "$SRS" -f -q import "$D/$f" -o "$W/$n.srm" && "$SRS" -f -q export "$W/$n.srm" -o "$W/$n.obj" &&
        "$SRS" -f -q export "$W/$n.srm" --level 2 -o "$W/$n-l2.obj" &&
        "$SRS" -f -q import "$W/$n-l2.obj" -o "$W/$n-l2.srm" || { echo "  $n: import/export failed"; continue; }
    for m in $n-l2 $n; do
        nv=$("$SRS" info --json "$W/$m.srm" | sed 's/.*"vertices":\([0-9]*\).*/\1/')
        echo
        case $m in
        *-l2) echo "-- $m ($nv vertices; srstream export $n.srm --level 2, then import)" ;;
        *) echo "-- $m ($nv vertices)" ;;
        esac
        echo "  surface PSNR (dB, srstream dist) | vertex PSNR (dB, bench/vpsnr.c); srstream at Draco's bpv"
        printf '  %-4s %7s %7s | %7s %7s %7s %7s | %7s %7s %7s | %s\n' "-qp" "Draco B" bpv "srs B" Draco srstream diff \
            Draco srstream diff "srstream kept"
        for q in $QPS; do
            draco_encoder -i "$W/$m.obj" -o "$W/d.drc" -qp "$q" -cl 10 > /dev/null 2>&1 &&
                draco_decoder -i "$W/d.drc" -o "$W/d.obj" > /dev/null 2>&1 || { echo "  draco -qp $q: failed"; continue; }
            bytes=$(wc -c < "$W/d.drc")
            bpv=$(awk -v b="$bytes" -v n="$nv" 'BEGIN { printf "%.6f", 8 * b / n }')
            awk -v r="$bpv" 'BEGIN { exit !(r <= 16) }' || continue
            dp=$(psnr "$W/$m.srm" "$W/d.obj")
            dv=$("$W/vpsnr" "$W/$m.obj" "$W/d.obj")
            if "$SRS" -f -q encode "$W/$m.srm" --rate "$bpv" --json -o "$W/s.srz" > "$W/e.json" 2>/dev/null &&
                "$SRS" -f -q decode "$W/s.srz" -o "$W/s.obj" 2>/dev/null; then
                sb=$(wc -c < "$W/s.srz"); sp=$(psnr "$W/$m.srm" "$W/s.obj"); sv=$("$W/vpsnr" "$W/$m.obj" "$W/s.obj")
                k=$(sed -n 's/.*"scheme": "\([a-z-]*\)".*/\1/p' "$W/e.json")
                k="$k$(sed -n 's/.*"fitted_levels": \[\([0-9, ]*\)\].*/ \1/p' "$W/e.json")"
            else
                sb=- sp=- sv=- k="(the base does not fit)"
            fi
            dd=$(awk -v s="$sp" -v d="$dp" 'BEGIN { if (s == "-") print "-"; else printf "%+.2f", s - d }')
            vd=$(awk -v s="$sv" -v d="$dv" 'BEGIN { if (s == "-" || s == "inf" || d == "inf") print "-"; else printf "%+.2f", s - d }')
            printf '  %-4s %7s %7.3f | %7s %7s %7s %7s | %7s %7s %7s | %s\n' "$q" "$bytes" "$bpv" "$sb" "$(f2 "$dp")" \
                "$(f2 "$sp")" "$dd" "$(f2 "$dv")" "$(f2 "$sv")" "$vd" "$k"
        done
    done
done
