# bench_rd.sh -- rate-distortion of srstream (classical and optimized, one
# embedded stream each: srstream rd) against Draco (Debian's draco_encoder /
# draco_decoder at -qp 6..16, -cl 10), both measured with srstream dist
# against the same original. Prints the curves side by side and writes the
# plots (SVG, and PNG when rsvg-convert exists) to $RD_OUT (default
# $B/bench-rd). Figures are printed, never asserted. See docs/notes/RD.md.
. bench/common.sh
echo "== rate-distortion: srstream rd vs Draco"
machine
OUT=${RD_OUT:-$B/bench-rd}
mkdir -p "$OUT"
QPS=${DRACO_QP:-"6 7 8 9 10 11 12 13 14 16"}
# the default series, extended to the rates Draco reaches (a rate above the
# whole stream decodes the whole stream)
RATES=${RD_RATES:-0.25,0.5,1,1.5,2,3,4,6,8,10,12,16,20,24}

if [ "$(id -u)" = 0 ]; then tools/install-deps.sh /usr/bin/draco_encoder:draco || true; fi
have_draco=1
command -v draco_encoder >/dev/null 2>&1 && command -v draco_decoder >/dev/null 2>&1 || {
    have_draco=0; echo "  draco_encoder/draco_decoder not found (Debian package draco): srstream only"; }

D=$(for d in "${SRS_DATA:-}" ../shared/data; do [ -n "$d" ] && [ -f "$d/README.md" ] && { echo "$d"; break; }; done)
MESHES=""
if [ -n "$D" ]; then
    for f in bunny-octa6.off bunny-disk3.obj torusknot4.off; do [ -f "$D/$f" ] && MESHES="$MESHES $D/$f"; done
fi
if [ -z "$MESHES" ]; then
    echo "  ../shared/data not found: a generated octahedron (6 levels) instead"
    "$SRS" -f gen --levels 6 -o "$W/gen-octa6.srm" 2>/dev/null
    MESHES="$W/gen-octa6.srm"
fi

# draco_curve NAME V: Draco at each -qp; rows "label,bpv,psnr" in $W/NAME.draco.csv,
# details in $W/NAME.draco.txt
draco_curve() {
    name=$1; nv=$2
    : > "$W/$name.draco.csv"; : > "$W/$name.draco.txt"; : > "$W/$name.draco.qp"
    for q in $QPS; do
        draco_encoder -i "$W/$name.obj" -o "$W/d.drc" -qp "$q" -cl 10 > /dev/null 2>&1 &&
            draco_decoder -i "$W/d.drc" -o "$W/d.ply" > /dev/null 2>&1 || {
            echo "  draco -qp $q: failed"; continue; }
        bytes=$(wc -c < "$W/d.drc")
        if "$SRS" dist "$W/$name.srm" "$W/d.ply" --json > "$W/d.json" 2> "$W/d.err"; then
            psnr=$(sed 's/.*"psnr": \([^,]*\),.*/\1/' "$W/d.json")
            haus=$(sed 's/.*"hausdorff": \([^,]*\),.*/\1/; s/"//g' "$W/d.json")
            diag=$(sed 's/.*"diagonal": \([^,]*\),.*/\1/' "$W/d.json")
            bpv=$(awk -v b="$bytes" -v n="$nv" 'BEGIN { printf "%.6f", 8 * b / n }')
            echo "Draco -cl 10,$bpv,$psnr" >> "$W/$name.draco.csv"
            printf '%s ' "$q" >> "$W/$name.draco.qp"
            awk -v q="$q" -v b="$bytes" -v r="$bpv" -v p="$psnr" -v h="$haus" -v d="$diag" \
                'BEGIN { printf "  draco -qp %-3s %8d bytes %8.4f bpv  PSNR %7.2f dB  Hausdorff/diag %.3e\n", q, b, r, p, h / d }' \
                >> "$W/$name.draco.txt"
        else
            echo "  draco -qp $q: $bytes bytes, dist failed: $(head -c 200 "$W/d.err")" >> "$W/$name.draco.txt"
        fi
    done
}

# side_by_side NAME: our two curves and Draco's at equal rate (linear
# interpolation of the other curves in bpv, only inside their measured
# range), then the benchmark targets, measured, not asserted.
side_by_side() {
    awk -F, '
    function interp(s, x,   i, n) {
        n = cnt[s]
        for (i = 1; i <= n; i++) if (X[s, i] == x) return Y[s, i]
        for (i = 1; i < n; i++)
            if (X[s, i] <= x && x <= X[s, i + 1] && X[s, i + 1] > X[s, i])
                return Y[s, i] + (Y[s, i + 1] - Y[s, i]) * (x - X[s, i]) / (X[s, i + 1] - X[s, i])
        return "-"
    }
    function f2(v) { return v == "-" ? sprintf("%8s", "-") : sprintf("%8.2f", v) }
    function row(what, x,   c, o, d, b) {
        c = interp("classical", x); o = interp("optimized", x); d = interp("draco", x)
        b = (c == "-") ? o : (o == "-" ? c : (o > c ? o : c))
        printf "  %-16s %8.4f %s %s %s %s %s\n", what, x, f2(c), f2(o), f2(d),
            (c != "-" && o != "-") ? sprintf("%8.2f", o - c) : sprintf("%8s", "-"),
            (b != "-" && d != "-") ? sprintf("%8.2f", b - d) : sprintf("%8s", "-")
        if (c != "-" && o != "-") { ncmp++; if (o + 0 < c + 0) { nworse++; worse = worse sprintf(" %.2f", x) } }
        if (d != "-") for (k = 1; k <= 2; k++) { # k, v: globals, fine here
            v = (k == 1) ? c : o
            if (v == "-") continue
            dn[k]++; if (v + 0 <= d + 0) { dl[k]++; dlost[k] = dlost[k] sprintf(" %.2f", x) }
        }
    }
    FNR == 1 && FILENAME !~ /draco/ { next }
    FILENAME ~ /draco/ { s = "draco"; x = $2; y = $3 }
    FILENAME !~ /draco/ {
        if ($1 != "classical" && $1 != "optimized") next
        if (!(($3 "") in seen)) { seen[$3 ""] = 1; ours[++nours] = $3 }
        if ($5 == "" || $5 == "inf") next
        s = $1; x = $3; y = $5
        if (x <= 2 && y > best2[s]) best2[s] = y
    }
    { n = ++cnt[s]; X[s, n] = x; Y[s, n] = y }
    END {
        printf "  %-16s %8s %8s %8s %8s %8s %8s\n", "rate of", "bpv", "classic", "optim", "Draco", "opt-cla", "best-Dr"
        for (i = 1; i <= nours; i++) row("srstream", ours[i])
        nq = split(qps, qp, " ")
        for (i = 1; i <= cnt["draco"]; i++) row("Draco -qp " qp[i], X["draco", i])
        print "  targets (measured, not asserted):"
        printf "    >= 60 dB at <= 2 bpv:           classical %s, optimized %s\n",
            best2["classical"] ? sprintf("%.2f dB", best2["classical"]) : "no point",
            best2["optimized"] ? sprintf("%.2f dB", best2["optimized"]) : "no point"
        printf "    optimized >= classical:          %d of %d rates%s\n", ncmp - nworse, ncmp,
            nworse ? " (below at bpv" worse ")" : ""
        for (k = 1; k <= 2; k++)
            printf "    %-9s above Draco:           %d of %d compared rates%s\n", k == 1 ? "classical" : "optimized",
                dn[k] - dl[k], dn[k], dl[k] ? " (not at bpv" dlost[k] ")" : ""
    }' qps="$(cat "$W/$1.draco.qp")" "$W/$1.rd.csv" "$W/$1.draco.csv"
}

for M in $MESHES; do
    name=$(basename "$M"); name=${name%.*}
    echo
    echo "-- $name"
    case "$M" in
    *.srm) cp "$M" "$W/$name.srm" ;;
    *) "$SRS" -f -q import "$M" -o "$W/$name.srm" || { echo "  import failed"; continue; } ;;
    esac
    nv=$("$SRS" info --json "$W/$name.srm" | sed 's/.*"vertices":\([0-9]*\).*/\1/')
    extra=""
    if [ $have_draco = 1 ]; then
        "$SRS" -f -q export "$W/$name.srm" -o "$W/$name.obj"
        draco_curve "$name" "$nv"
        extra="--extra $W/$name.draco.csv"
    fi
    echo "  srstream rd $name.srm --rates $RATES --svg $OUT/$name-rd.svg --csv $name.rd.csv $extra"
    measure "rd" "$SRS" -f rd "$W/$name.srm" --rates "$RATES" --svg "$OUT/$name-rd.svg" --csv "$W/$name.rd.csv" $extra || continue
    sed 's/^/  /' "$W/stdout"
    echo "  ($SECS s for both sweeps, peak RSS $RSS_MB MiB)"
    if [ $have_draco = 1 ]; then
        echo "  Draco (draco_encoder -qp Q -cl 10 on the exported OBJ; bpv = 8 x .drc size / V):"
        cat "$W/$name.draco.txt"
        echo "  side by side at equal rate (dB; the other curves interpolated linearly in bpv):"
        side_by_side "$name"
        echo "  note: Draco's bytes include the connectivity of all $nv vertices (Edgebreaker);"
        echo "  srstream's include only the base mesh's, the rest being implied by subdivision."
    fi
    if command -v rsvg-convert > /dev/null 2>&1; then
        rsvg-convert -o "$OUT/$name-rd.png" "$OUT/$name-rd.svg" && echo "  plot: $OUT/$name-rd.svg, $OUT/$name-rd.png"
    else
        echo "  plot: $OUT/$name-rd.svg"
    fi
done
