# cli_remesh.sh -- `srstream remesh` from the command line. Run by
# tools/run-tests.sh with $SRS = the srstream binary.
. "$(dirname "$0")/clitest.sh"

check remesh_help "$SRS" remesh --help
grep -q -- '--base-faces F' "$T/out" && grep -q -- '--weld EPS' "$T/out" && ok remesh_help_text || fail remesh_help_text
"$SRS" --help | grep -q '^  remesh ' && ok remesh_listed || fail "remesh_listed: not in srstream --help"

json() { python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])' "$1" "$2"; }

# an input: a displaced icosahedron, exported and treated as any triangle mesh
check remesh_gen "$SRS" gen --base icosahedron --levels 3 --amplitude 0.02 -o "$T/g.srm"
check remesh_export "$SRS" export "$T/g.srm" -o "$T/g.obj"
check remesh_run "$SRS" remesh "$T/g.obj" -o "$T/r.srm" --levels 2 --base-faces 40
grep -q '^distance RMS' "$T/err" && grep -q '^base ' "$T/err" && ok remesh_report || fail "remesh_report: $(cat "$T/err")"
check remesh_info "$SRS" info "$T/r.srm" --verify
grep -q 'genus 0' "$T/out" && ok remesh_info_genus || fail "remesh_info_genus: $(head -3 "$T/out")"
check remesh_json "$SRS" remesh "$T/g.obj" -o "$T/r2.srm" --levels 2 --base-faces 40 --json
cp "$T/out" "$T/r.json"
python3 - "$T/r.json" <<'EOF' >"$T/py" 2>&1 && ok remesh_json_values || fail "remesh_json_values: $(cat "$T/py")"
import json, sys
r = json.load(open(sys.argv[1]))
assert r["command"] == "remesh" and r["levels"] == 2 and r["genus"] == 0, r
assert r["faces"] == 16 * r["base_faces"] and r["psnr"] > 40 and r["hausdorff_per_diagonal"] < 0.05, r
# the variant nearest the input where none is within 0.45 % of the diagonal (this one)
assert r["flipped_faces"] == 0 and r["predict"] in ("midpoint", "butterfly") and r["relax"] in (0, 2, 4), r
assert r["gap_per_diagonal"] == 0, r  # adaptive base only
EOF
cmp -s "$T/r.srm" "$T/r2.srm" && ok remesh_deterministic || fail remesh_deterministic

# --predict butterfly starts the new vertices elsewhere: another valid remesh
check remesh_butterfly "$SRS" remesh "$T/g.obj" -o "$T/r3.srm" --levels 2 --base-faces 40 --predict butterfly --json
cp "$T/out" "$T/r3.json"
python3 -c 'import json,sys; r=json.load(open(sys.argv[1])); assert r["faces"] == 16 * r["base_faces"] and r["psnr"] > 40, r' \
    "$T/r3.json" >"$T/py" 2>&1 && ok remesh_butterfly_values || fail "remesh_butterfly_values: $(cat "$T/py")"
# unmeasured, the requested prediction is kept when it leaves no fold
"$SRS" remesh "$T/g.obj" -o "$T/m4.srm" --levels 2 --base-faces 40 --no-measure 2>/dev/null
"$SRS" remesh "$T/g.obj" -o "$T/m5.srm" --levels 2 --base-faces 40 --no-measure --predict butterfly 2>/dev/null
cmp -s "$T/m4.srm" "$T/m5.srm" && fail "remesh_butterfly_differs: same bytes as midpoint" || ok remesh_butterfly_differs
grep -aq "butterfly prediction" "$T/m5.srm" && grep -aq "midpoint prediction" "$T/m4.srm" && ok remesh_prediction_meta || fail remesh_prediction_meta

# pipes: stdin in, stdout out
"$SRS" remesh - -o - --levels 1 --base-faces 40 --no-measure <"$T/g.obj" >"$T/p.srm" 2>"$T/err" \
    && "$SRS" info "$T/p.srm" >/dev/null 2>&1 && ok remesh_pipes || fail "remesh_pipes: $(cat "$T/err")"

# an existing output needs -f
check_fails remesh_exists "exists" "$SRS" remesh "$T/g.obj" -o "$T/r.srm" --levels 1

# usage errors exit 2
k=0
for args in "--levels 2" "$T/g.obj --levels 2" "$T/g.obj -o $T/u.srm" "$T/g.obj -o $T/u.srm --levels 11" \
            "$T/g.obj -o $T/u.srm --levels 2 --base-faces 10 --base-error 0.01" "$T/g.obj -o $T/u.srm --levels 2 --bogus" \
            "$T/g.obj -o $T/u.srm --levels 2 --predict spline"; do
    k=$((k + 1))
    "$SRS" remesh $args >/dev/null 2>&1; rc=$?
    [ $rc -eq 2 ] && ok "remesh_usage_$k" || fail "remesh_usage_$k: remesh $args: exit $rc"
done

# bad input: one line, exit 1, no crash
cat >"$T/nm.off" <<'EOF'
OFF
5 3 0
0 0 0
1 0 0
0 1 0
0 -1 0
0 0 1
3 0 1 2
3 1 0 3
3 0 1 4
EOF
check_fails remesh_nonmanifold "manifold" "$SRS" remesh "$T/nm.off" -o "$T/nm.srm" --levels 1
[ "$(wc -l <"$T/err")" -eq 1 ] && ok remesh_nonmanifold_one_line || fail "remesh_nonmanifold_one_line: $(cat "$T/err")"
printf 'OFF\n3 1 0\n0 0 0\n0 0 0\n1 1 1\n3 0 1 2\n' >"$T/deg.off"
check_fails remesh_degenerate "degenerate" "$SRS" remesh "$T/deg.off" -o "$T/deg.srm" --levels 1
printf 'garbage\n' >"$T/bad.obj"
"$SRS" remesh "$T/bad.obj" -o "$T/bad.srm" --levels 1 >/dev/null 2>&1; rc=$?
[ $rc -eq 1 ] && ok remesh_garbage || fail "remesh_garbage: exit $rc"
# a soup: every face with its own corners, welded back
python3 - "$T/g.obj" "$T/soup.obj" <<'EOF'
import sys
v, f = [], []
for line in open(sys.argv[1]):
    p = line.split()
    if p and p[0] == 'v': v.append(line)
    elif p and p[0] == 'f': f.append([int(x.split('/')[0]) for x in p[1:]])
with open(sys.argv[2], 'w') as o:
    n = 0
    for t in f:
        for i in t: o.write(v[i - 1])
        o.write('f %d %d %d\n' % (n + 1, n + 2, n + 3)); n += 3
EOF
check remesh_soup "$SRS" remesh "$T/soup.obj" -o "$T/soup.srm" --levels 1 --base-faces 40 --json
[ "$(json "$T/out" welded_vertices)" -gt 0 ] && [ "$(json "$T/out" genus)" = 0 ] && [ "$(json "$T/out" boundary_loops)" = 0 ] \
    && ok remesh_soup_welded || fail "remesh_soup_welded: $(cat "$T/out")"

# a shared irregular mesh, when present
D=$(data_dir)
if [ -n "$D" ] && [ -f "$D/irregular/rocker-arm-10k.obj" ]; then
    check remesh_rocker "$SRS" remesh "$D/irregular/rocker-arm-10k.obj" -o "$T/rk.srm" --levels 3 --json
    python3 -c 'import json,sys; r=json.load(open(sys.argv[1])); assert r["genus"]==1 and r["psnr"]>70 and r["hausdorff_per_diagonal"]<0.005, r' "$T/out" \
        && ok remesh_rocker_quality || fail "remesh_rocker_quality: $(cat "$T/out")"
else
    skip "remesh_rocker: shared data folder absent (../shared/data)"
fi
summary
