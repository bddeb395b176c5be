# cli_import_shuffled.sh -- import of inputs in random order, made by
# `export --order shuffled`: the shared meshes and a generated one, shuffled
# with two seeds, recover the same hierarchy as in file order; OFF and
# float64 binary PLY of one shuffled mesh give the same .srm bytes (an OBJ's
# differ only where the hierarchy note names a vertex: OBJ counts from 1); `export
# --order original` gives the shuffled vertices back exactly. Bad shuffled
# inputs (a face index out of range on the last line, a file cut inside a
# record) fail with one line, exit 1, no output and no temporary file left.
. "$(dirname "$0")/clitest.sh"
mkdir -p "$T/tmp"
export TMPDIR="$T/tmp"

"$SRS" gen --base bipyramid:5 --levels 5 -o "$T/g.srm" 2>/dev/null || fail "gen"
D=$(data_dir)
set -- "$T/g.srm"
if [ -n "$D" ]; then
    for m in bunny-octa6.off bunny-disk3.obj torusknot4.off; do
        "$SRS" import -q "$D/$m" -o "$T/$m.srm" 2>/dev/null || fail "import $m"
        set -- "$@" "$T/$m.srm"
    done
else
    skip "shared meshes: ../shared/data absent"
fi

shape() { sed -n 's/.*"levels": \([0-9]*\).*"base_vertices": \([0-9]*\).*"base_faces": \([0-9]*\).*/\1 \2 \3/p' "$1"; }
for src in "$@"; do
    n=$(basename "$src" .srm); name=$n # (check uses $n)
    # file order: the input's own for an import, canonical for gen's
    "$SRS" export -f --order original --f64 "$src" -o "$T/in.ply" 2>/dev/null ||
        "$SRS" export -f --f64 "$src" -o "$T/in.ply" 2>/dev/null
    "$SRS" import -f --json "$T/in.ply" -o "$T/in.srm" >"$T/in.json" 2>/dev/null || fail "$n: import in file order"
    for seed in 1 2; do
        for f in obj off ply; do
            extra=; [ $f = ply ] && extra="--binary --f64"
            "$SRS" export -f --order shuffled --seed $seed $extra "$src" -o "$T/s.$f" 2>/dev/null || fail "$n: export shuffled $f"
            "$SRS" import -f --json "$T/s.$f" -o "$T/s.$f.srm" >"$T/s.$f.json" 2>/dev/null || fail "$n seed $seed: import shuffled $f"
        done
        [ "$(shape "$T/s.obj.json")" = "$(shape "$T/in.json")" ] && [ -n "$(shape "$T/in.json")" ] &&
            ok "$name seed $seed: same levels and base shuffled ($(shape "$T/in.json"))" ||
            fail "$name seed $seed: shuffled '$(shape "$T/s.obj.json")' vs file order '$(shape "$T/in.json")'"
        check "$name seed $seed: OFF and binary PLY give the same .srm" cmp "$T/s.off.srm" "$T/s.ply.srm"
        [ "$(shape "$T/s.off.json")" = "$(shape "$T/s.obj.json")" ] && ok "$name seed $seed: OBJ the same hierarchy" ||
            fail "$name seed $seed: OBJ '$(shape "$T/s.obj.json")' vs OFF '$(shape "$T/s.off.json")'"
        "$SRS" export -f --order original "$T/s.obj.srm" -o "$T/back.obj" 2>/dev/null
        grep '^v ' "$T/s.obj" >"$T/v1"; grep '^v ' "$T/back.obj" >"$T/v2"
        check "$name seed $seed: --order original gives the shuffled vertices back" cmp "$T/v1" "$T/v2"
    done
done

# bad shuffled inputs
one_line_failure() {  # NAME FILE
    rm -f "$T/bad.srm"
    "$SRS" import "$2" -o "$T/bad.srm" >/dev/null 2>"$T/err"; rc=$?
    if [ $rc -eq 1 ] && [ "$(wc -l <"$T/err")" -eq 1 ] && [ ! -e "$T/bad.srm" ]; then ok "$1: $(cat "$T/err")"
    else fail "$1: exit $rc, $(wc -l <"$T/err") lines, output $(ls "$T/bad.srm" 2>&1)"; fi
}
"$SRS" export -f --order shuffled --seed 3 "$T/g.srm" -o "$T/s.obj" 2>/dev/null
"$SRS" export -f --order shuffled --seed 3 --binary "$T/g.srm" -o "$T/s.ply" 2>/dev/null
"$SRS" export -f --order shuffled --seed 3 "$T/g.srm" -o "$T/s.off" 2>/dev/null
nl=$(wc -l <"$T/s.obj")
{ head -n $((nl - 1)) "$T/s.obj"; echo "f 1 2 999999"; } >"$T/late.obj"
one_line_failure "shuffled OBJ, face index out of range on the last line" "$T/late.obj"
nl=$(wc -l <"$T/s.off")
{ head -n $((nl - 1)) "$T/s.off"; echo "3 0 1 999999"; } >"$T/late.off"
one_line_failure "shuffled OFF, face index out of range on the last line" "$T/late.off"
sz=$(wc -c <"$T/s.ply")
head -c $((sz - 7)) "$T/s.ply" >"$T/cut.ply"
one_line_failure "binary PLY cut inside the last face record" "$T/cut.ply"
head -c $((sz / 3 + 5)) "$T/s.ply" >"$T/cut2.ply"
one_line_failure "binary PLY cut inside a vertex record" "$T/cut2.ply"
head -c 20000 "$T/s.obj" | head -c -3 >"$T/cut.obj"
one_line_failure "OBJ cut inside a vertex line" "$T/cut.obj"

left=$(ls -A "$T/tmp" | wc -l)
[ "$left" -eq 0 ] && ok "no temporary file left" || fail "$left temporary files left in \$TMPDIR"
summary
