# bench_rd_auto.sh -- encode's scheme choice per request against both
# schemes: on every shared mesh and its level-2 version, at every rate of
# bench_rd.sh's list, `srstream encode X.srm --rate R` with --scheme
# classical, optimized and auto (the default: both schemes, then kinds per
# level, docs/notes/RD.md §5d), each decoded and measured with `srstream
# dist X.srm` (surface PSNR, dB). Prints auto - max(classical, optimized)
# and what auto kept; target (issue 16): >= -0.05 dB at every rate.
# Figures are printed, never asserted; tests/cli/cli_shallow.sh asserts a
# subset. AUTO_MESHES: the shared meshes to run (default all three);
# AUTO_WHICH: deep, shallow or both (default).
. bench/common.sh
echo "== encode --scheme auto against classical and optimized, per request"
machine
RATES=${RD_RATES:-"0.25 0.5 1 1.5 2 3 4 6 8 10 12 16 20 24"}
D=$(for d in "${SRS_DATA:-}" ../shared/data; do [ -n "$d" ] && [ -f "$d/README.md" ] && { echo "$d"; break; }; done)
[ -n "$D" ] || { echo "  ../shared/data not found: skipped"; exit 0; }
psnr() { "$SRS" dist "$1" "$2" --json 2>/dev/null | sed -n 's/.*"psnr": \([-0-9.e+]*\).*/\1/p'; }
# coded IN OPTS...: the PSNR of IN encoded with OPTS ("none": no stream fits);
# the encoder's JSON in $W/e.json
coded() {
    i=$1; shift
    "$SRS" -f -q encode "$i" -o "$W/c.srz" --json "$@" > "$W/e.json" 2>/dev/null || { echo none; return; }
    "$SRS" -f -q decode "$W/c.srz" -o "$W/c.srm" 2>/dev/null || { echo fail; return; }
    psnr "$i" "$W/c.srm"
}
f2() { case $1 in none|fail|'') echo "${1:--}" ;; *) awk -v x="$1" 'BEGIN { printf "%.2f", x }' ;; esac; }
worst=
for f in ${AUTO_MESHES:-bunny-octa6.off bunny-disk3.obj torusknot4.off}; do
    [ -f "$D/$f" ] || continue
    n=${f%.*}
    "$SRS" -f -q import "$D/$f" -o "$W/$n.srm" && "$SRS" -f -q export "$W/$n.srm" --level 2 -o "$W/$n-l2.obj" &&
        "$SRS" -f -q import "$W/$n-l2.obj" -o "$W/$n-l2.srm" || { echo "  $n: import/export failed"; continue; }
    case ${AUTO_WHICH:-both} in deep) ms=$n ;; shallow) ms=$n-l2 ;; *) ms="$n $n-l2" ;; esac
    for m in $ms; do
        echo
        echo "-- $m"
        printf '  %6s %9s %9s %9s %8s  %s\n' bpv classical optimized auto "auto-max" "auto kept"
        for r in $RATES; do
            c=$(coded "$W/$m.srm" --rate "$r" --scheme classical)
            o=$(coded "$W/$m.srm" --rate "$r" --scheme optimized)
            a=$(coded "$W/$m.srm" --rate "$r")
            k=$(sed -n 's/.*"scheme": "\([a-z-]*\)".*/\1/p' "$W/e.json")
            l=$(sed -n 's/.*"fitted_levels": \[\([0-9, ]*\)\].*/ fitted levels \1/p' "$W/e.json")
            d=$(awk -v a="$a" -v c="$c" -v o="$o" 'BEGIN {
                if (a == "none") { print "-"; exit }
                b = c == "none" ? o : (o == "none" ? c : (o + 0 > c + 0 ? o : c)); printf "%+.2f", a - b }')
            printf '  %6s %9s %9s %9s %8s  %s\n' "$r" "$(f2 "$c")" "$(f2 "$o")" "$(f2 "$a")" "$d" "${k:-none}$l"
            [ "$d" = - ] || worst=$(awk -v w="${worst:-1e9}" -v d="$d" 'BEGIN { print (d + 0 < w + 0) ? d : w }')
        done
    done
done
echo
echo "  target (measured, not asserted): auto >= max(classical, optimized) - 0.05 dB; worst auto-max ${worst:-none} dB"
