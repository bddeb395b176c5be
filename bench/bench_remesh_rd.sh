# bench_remesh_rd.sh -- end to end on irregular meshes: srstream remesh
# (--levels 4 and 5), encode (classical), decode prefixes, distance to the
# ORIGINAL irregular mesh; against Draco (draco_encoder -qp 6..16 -cl 10 /
# draco_decoder) on the original. Both rates in bits per INPUT vertex, both
# distances with srstream dist (surface PSNR on the original's diagonal).
# Writes a table ($RD_OUT/remesh-rd.txt) and one SVG plot per mesh
# ($RD_OUT/remesh-rd-MESH.svg, and .png with rsvg-convert), and after each
# table issue 17's targets as measured. Figures are printed, never asserted.
. bench/common.sh
echo "== rate-distortion end to end: srstream remesh + encode vs Draco, against the original"
machine
OUT=${RD_OUT:-$B/bench-rd}
mkdir -p "$OUT"
QPS=${DRACO_QP:-"6 7 8 9 10 11 12 13 14 16"}
LEVELS=${REMESH_LEVELS:-"4 5"}
RATES=${REMESH_RATES:-"0.25 0.5 0.75 1 1.5 2 3 4 6 8 12 16 24"}
REMESH_OPTS=${REMESH_OPTS:-}

if [ "$(id -u)" = 0 ]; then tools/install-deps.sh /usr/bin/draco_encoder:draco || true; fi
have_draco=1
command -v draco_encoder >/dev/null 2>&1 && command -v draco_decoder >/dev/null 2>&1 || {
    have_draco=0; echo "  draco_encoder/draco_decoder not found (Debian package draco): srstream only"; }

D=$(for d in "${SRS_DATA:-}" ../shared/data; do [ -n "$d" ] && [ -d "$d/irregular" ] && { echo "$d"; break; }; done)
if [ -z "$D" ]; then echo "  ../shared/data/irregular not found: nothing to measure"; exit 0; fi
MESHES=${REMESH_MESHES:-"bunny-7k rocker-arm-10k bunny-open-9k fat-dragon-16k"}

psnr_of() { sed 's/.*"psnr": \([^,}]*\).*/\1/' "$1"; }

# PSNR of curve K at rate R (awk; the rows' curve, rate and PSNR in c[],
# x[], y[]), linear between measured points; "nan" outside them
AT='
function at(K, R,   i, px, py, have) {
    have = 0
    for (i = 1; i <= NR; i++) if (c[i] == K) {
        if (have && px <= R && R <= x[i]) return py + (y[i] - py) * (R - px) / (x[i] - px)
        px = x[i]; py = y[i]; have = 1
    }
    return "nan"
}
'

# targets CURVES: issue 17's end-to-end targets, measured, not asserted:
# Draco's smallest stream over -qp 6..10 (at -cl 10), the next two -qp
# settings above it, the best PSNR at <= 2 bits per input vertex, and where
# each remesh curve crosses Draco's (linear in bpv between Draco's points).
targets() {
    awk -v levels="$LEVELS" "$AT"'
        { c[NR] = $1; p[NR] = $2; x[NR] = $4; y[NR] = $5 }
        function vs(K, i,   v) { v = at(K, x[i]); return v == "nan" ? "no point" : sprintf("%.2f (%+.2f)", v, v - y[i]) }
        END {
            n = split(levels, lv, " "); small = 0
            for (i = 1; i <= NR; i++)
                if (c[i] == "draco") {
                    q = substr(p[i], 3) + 0; row[q] = i
                    if (q >= 6 && q <= 10 && (!small || x[i] < x[small])) small = i
                }
            if (!small) { print "  targets: no Draco stream at -qp 6..10"; exit }
            q0 = substr(p[small], 3) + 0
            print "  targets (measured, not asserted):"
            for (k = 1; k <= n; k++) {
                K = "L" lv[k]
                printf "    %s: Draco smallest (-qp %d, %.2f bpv, %.2f dB): %s, target +12\n", K, q0, x[small], y[small], vs(K, small)
                for (d = 1; d <= 2; d++) if ((q0 + d) in row)
                    printf "    %s: Draco -qp %d (%.2f bpv, %.2f dB): %s, target +3\n", K, q0 + d, x[row[q0 + d]], y[row[q0 + d]], vs(K, row[q0 + d])
                best = ""
                for (i = 1; i <= NR; i++) if (c[i] == K && x[i] <= 2 && (best == "" || y[i] > best)) best = y[i]
                printf "    %s: best at <= 2 bpv: %s, target 60 dB\n", K, best == "" ? "no point" : sprintf("%.2f dB", best)
                # crossing: Draco points by rate, first sign change from ahead to behind
                cross = ""; pd = ""; px = 0
                for (r = 1; r <= NR; r++) {
                    j = 0
                    for (i = 1; i <= NR; i++) if (c[i] == "draco" && (!j || x[i] < x[j]) && (r == 1 || x[i] > lastx)) j = i
                    if (!j) break
                    lastx = x[j]; v = at(K, x[j])
                    if (v == "nan") continue
                    dd = v - y[j]
                    if (pd != "" && pd >= 0 && dd < 0 && cross == "") cross = sprintf("%.1f", px + (x[j] - px) * pd / (pd - dd))
                    pd = dd; px = x[j]
                }
                if (cross == "") printf "    %s: no crossing with Draco measured\n", K
                else printf "    %s: crosses Draco at about %s bits per input vertex\n", K, cross
            }
        }' "$1"
}

TABLE="$OUT/remesh-rd.txt"
: > "$TABLE"
for m in $MESHES; do
    orig="$D/irregular/$m.obj"
    [ -f "$orig" ] || { echo "  $orig absent"; continue; }
    nv=$(grep -c '^v ' "$orig")
    : > "$W/$m.curves"
    if [ $have_draco = 1 ]; then
        for q in $QPS; do
            draco_encoder -i "$orig" -o "$W/d.drc" -qp "$q" -cl 10 > /dev/null 2>&1 &&
                draco_decoder -i "$W/d.drc" -o "$W/d.ply" > /dev/null 2>&1 || { echo "  draco -qp $q: failed"; continue; }
            bytes=$(wc -c < "$W/d.drc")
            "$SRS" dist "$orig" "$W/d.ply" --json > "$W/d.json" 2> /dev/null || continue
            echo "draco qp$q $bytes $(awk -v b="$bytes" -v n="$nv" 'BEGIN { printf "%.4f", 8 * b / n }') $(psnr_of "$W/d.json")" >> "$W/$m.curves"
        done
    fi
    for L in $LEVELS; do
        # shellcheck disable=SC2086
        "$SRS" -f remesh "$orig" -o "$W/r.srm" --levels "$L" --json $REMESH_OPTS > "$W/r.json" 2> /dev/null || {
            echo "  remesh $m L$L failed"; continue; }
        bf=$(sed 's/.*"base_faces": \([0-9]*\).*/\1/' "$W/r.json")
        rp=$(psnr_of "$W/r.json")
        echo "  $m: remesh L$L, base $bf faces, PSNR to the original $rp dB" >> "$TABLE"
        "$SRS" -f encode "$W/r.srm" -o "$W/r.srz" 2> /dev/null || { echo "  encode $m L$L failed"; continue; }
        total=$(wc -c < "$W/r.srz")
        for r in $RATES; do
            bytes=$(awk -v r="$r" -v n="$nv" 'BEGIN { printf "%d", r * n / 8 }')
            [ "$bytes" -gt "$total" ] && bytes=$total
            "$SRS" -f decode "$W/r.srz" -o "$W/r.ply" --bytes "$bytes" --f64 2> /dev/null || continue
            "$SRS" dist "$orig" "$W/r.ply" --json > "$W/d.json" 2> /dev/null || continue
            echo "L$L $r $bytes $(awk -v b="$bytes" -v n="$nv" 'BEGIN { printf "%.4f", 8 * b / n }') $(psnr_of "$W/d.json")" >> "$W/$m.curves"
            [ "$bytes" -eq "$total" ] && break
        done
    done
    {
        echo "$m ($nv input vertices): rate in bits per input vertex, PSNR to the original"
        echo "  curve     point      bytes      bpv   PSNR dB   remesh L4 / L5 at this rate (dB above Draco)"
        awk -v levels="$LEVELS" "$AT"'
            { c[NR] = $1; p[NR] = $2; by[NR] = $3; x[NR] = $4; y[NR] = $5 }
            END {
                n = split(levels, lv, " ")
                for (i = 1; i <= NR; i++) {
                    line = sprintf("  %-8s %-6s %10d %8.3f %9.2f", c[i], p[i], by[i], x[i], y[i])
                    if (c[i] == "draco")
                        for (k = 1; k <= n; k++) {
                            v = at("L" lv[k], x[i])
                            line = line (v == "nan" ? "        -" : sprintf("  %6.2f (%+.2f)", v, v - y[i]))
                        }
                    print line
                }
            }' "$W/$m.curves"
        targets "$W/$m.curves"
    } >> "$TABLE"
    # the plot: one polyline per curve, PSNR against bpv (log2 axis)
    awk -v title="$m: remesh + srstream vs Draco, distance to the original" '
        { c[NR] = $1; x[NR] = log($4) / log(2); y[NR] = $5
          if (NR == 1 || x[NR] < x0) x0 = x[NR]; if (NR == 1 || x[NR] > x1) x1 = x[NR]
          if (NR == 1 || y[NR] < y0) y0 = y[NR]; if (NR == 1 || y[NR] > y1) y1 = y[NR] }
        END {
            W = 640; H = 420; L = 60; R = 20; T = 30; Bm = 50
            x0 = int(x0 - 1); x1 = int(x1 + 1); y0 = 10 * int(y0 / 10); y1 = 10 * int(y1 / 10 + 1)
            printf "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%d\" height=\"%d\" font-family=\"sans-serif\" font-size=\"12\">\n", W, H
            printf "<rect width=\"%d\" height=\"%d\" fill=\"white\"/>\n<text x=\"%d\" y=\"18\">%s</text>\n", W, H, L, title
            for (v = x0; v <= x1; v++) { px = L + (v - x0) / (x1 - x0) * (W - L - R)
                printf "<line x1=\"%.1f\" y1=\"%d\" x2=\"%.1f\" y2=\"%d\" stroke=\"#ddd\"/><text x=\"%.1f\" y=\"%d\" text-anchor=\"middle\">%g</text>\n", px, T, px, H - Bm, px, H - Bm + 15, 2 ^ v }
            for (v = y0; v <= y1; v += 10) { py = H - Bm - (v - y0) / (y1 - y0) * (H - T - Bm)
                printf "<line x1=\"%d\" y1=\"%.1f\" x2=\"%d\" y2=\"%.1f\" stroke=\"#ddd\"/><text x=\"%d\" y=\"%.1f\" text-anchor=\"end\">%d</text>\n", L, py, W - R, py, L - 5, py + 4, v }
            printf "<text x=\"%d\" y=\"%d\" text-anchor=\"middle\">bits per input vertex</text>\n", (W + L) / 2, H - 12
            printf "<text x=\"14\" y=\"%d\" transform=\"rotate(-90 14 %d)\" text-anchor=\"middle\">PSNR dB</text>\n", H / 2, H / 2
            split("#d62728 #1f77b4 #2ca02c #9467bd", col, " ")
            k = 0
            for (i = 1; i <= NR; i++) if (!(c[i] in seen)) { seen[c[i]] = ++k; name[k] = c[i] }
            for (j = 1; j <= k; j++) {
                pts = ""
                for (i = 1; i <= NR; i++) if (c[i] == name[j])
                    pts = pts sprintf("%.1f,%.1f ", L + (x[i] - x0) / (x1 - x0) * (W - L - R), H - Bm - (y[i] - y0) / (y1 - y0) * (H - T - Bm))
                label = name[j] == "draco" ? "Draco -cl 10 (-qp 6..16)" : "remesh " name[j] " + srstream encode"
                printf "<polyline points=\"%s\" fill=\"none\" stroke=\"%s\" stroke-width=\"2\"/>\n", pts, col[j]
                printf "<text x=\"%d\" y=\"%d\" fill=\"%s\">%s</text>\n", L + 10, T + 16 * j, col[j], label
            }
            print "</svg>"
        }' "$W/$m.curves" > "$OUT/remesh-rd-$m.svg"
    # a PNG beside it where librsvg's converter exists, as bench_rd.sh does
    if command -v rsvg-convert > /dev/null 2>&1; then rsvg-convert -o "$OUT/remesh-rd-$m.png" "$OUT/remesh-rd-$m.svg"; fi
done
cat "$TABLE"
echo "  table: $TABLE; plots: $OUT/remesh-rd-*.svg"
