#!/bin/sh
# cli_shallow.sh -- coding shallow meshes (2 levels over a base of a few
# hundred faces, the shared meshes exported at level 2), where the base
# mesh takes most of the stream (docs/spec/BASECODE.md §4.1, §5):
#  - with a budget, the encoder's own base grid is within 0.05 dB (surface
#    PSNR, as `dist` measures it) of the best fixed --base-bits at every
#    rate of a sweep;
#  - the smallest rate: 1.5 bits per vertex decodes at 55 dB or more;
#  - --scheme auto (the default) is within 0.05 dB of the better of
#    classical and optimized at each rate tried (the deep meshes too).
. "$(dirname "$0")/clitest.sh"
SRS=${SRS:-build/srstream}
psnr() { "$SRS" dist "$1" "$2" --json 2>/dev/null | sed -n 's/.*"psnr": \([-0-9.e+]*\).*/\1/p'; }
ge() { awk -v x="$1" -v y="$2" 'BEGIN { exit !(x + 0 >= y + 0) }'; }
# the PSNR of IN.srm encoded with the options after it, or "none" when it
# does not encode (a base that does not fit the budget)
coded() {
    i=$1; shift
    "$SRS" -f -q encode "$i" -o "$T/c.srz" "$@" 2>/dev/null || { echo none; return; }
    "$SRS" -f -q decode "$T/c.srz" -o "$T/c.srm" 2>/dev/null || { echo fail; return; }
    psnr "$i" "$T/c.srm"
}
# auto_scheme IN.srm NAME R: the default (auto) within 0.05 dB of the
# better of classical and optimized at R bits per vertex, or above
auto_scheme() {
    c=$(coded "$1" --rate $3 --scheme classical) o=$(coded "$1" --rate $3 --scheme optimized)
    a=$(coded "$1" --rate $3)
    awk -v a="$a" -v c="$c" -v o="$o" 'BEGIN { exit !(a + 0 >= c - 0.05 && a + 0 >= o - 0.05) }' \
        && ok "${2}_auto_scheme_${3}bpv ($a dB; classical $c, optimized $o)" \
        || fail "${2}_auto_scheme_${3}bpv: $a dB; classical $c, optimized $o"
}

# The sanitizer build runs the same paths on a shorter sweep: the full one
# is about compression, which the plain build asserts.
grid_rates="2 4 12" grid_bits="6 7 8 9 10 11 12 13 14 15 16" scheme_rates="2 6"
if [ -n "$san" ]; then grid_rates=2 grid_bits="8 9 10" scheme_rates=2; fi

D=$(data_dir)
if [ -z "$D" ]; then
    skip "shallow meshes: no ../shared/data"
    summary
    exit
fi
for f in bunny-disk3.obj torusknot4.off; do
    n=${f%.*}
    "$SRS" -f -q import "$D/$f" -o "$T/$n.srm" && "$SRS" -f -q export "$T/$n.srm" --level 2 -o "$T/$n-l2.obj" &&
        "$SRS" -f -q import "$T/$n-l2.obj" -o "$T/$n-l2.srm" || { fail "shallow $n"; continue; }
    m=$T/$n-l2.srm
    # the smallest rate (docs/spec/BASECODE.md §5)
    p=$(coded "$m" --rate 1.5)
    bytes=$(wc -c < "$T/c.srz")
    v=$("$SRS" dist "$m" "$m" --json | sed -n 's/.*"vertices_a": \([0-9]*\).*/\1/p')
    ge "$p" 55 && [ $((bytes * 8 * 2)) -le $((v * 3)) ] && ok "${n}_1.5bpv ($p dB, $bytes bytes for $v vertices)" ||
        fail "${n}_1.5bpv: $p dB for $bytes bytes, $v vertices"
    for r in $grid_rates; do
        a=$(coded "$m" --rate $r --scheme classical) best=none bb=
        for b in $grid_bits; do
            p=$(coded "$m" --rate $r --base-bits $b --scheme classical)
            [ "$p" = none ] && continue
            if [ "$best" = none ] || ge "$p" "$best"; then best=$p bb=$b; fi
        done
        awk -v a="$a" -v b="$best" 'BEGIN { exit !(b != "none" && a + 0 >= b - 0.05) }' \
            && ok "${n}_auto_grid_${r}bpv ($a dB; best fixed $best dB at $bb bits)" \
            || fail "${n}_auto_grid_${r}bpv: $a dB < best fixed $best dB at $bb bits - 0.05"
    done
    # the scheme: auto at or above both (each with its own grid)
    for r in $scheme_rates; do auto_scheme "$m" "$n" "$r"; done
done
# the deep meshes, a subset of bench/bench_rd_auto.sh (every rate of
# bench-rd's list there): bunny-octa6 where the schemes cross (classical
# ahead at 0.5 bpv, docs/notes/RD.md §5.2) and where kinds per level win
# (1.5 bpv, §5d), bunny-disk3 and torusknot4 at a low rate
if [ -n "$san" ]; then
    skip "deep meshes' scheme choice in the sanitizer build (asserted in the plain build)"
    summary
    exit
fi
for c in bunny-octa6.off:0.5 bunny-octa6.off:1.5 bunny-disk3.obj:2 torusknot4.off:0.5; do
    f=${c%:*} r=${c#*:} n=${f%.*}
    [ -f "$T/$n.srm" ] || "$SRS" -f -q import "$D/$f" -o "$T/$n.srm" || { fail "import $f"; continue; }
    auto_scheme "$T/$n.srm" "$n" "$r"
done
summary
