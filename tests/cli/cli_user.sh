# cli_user.sh -- what a user meets across commands: results on stdout only
# (run figures on stderr), a closed stdout ends a command quietly, one
# spelling of the quantisation and thread options, one set of JSON keys,
# level limits stated alike; decode --level against export --level; PLY
# precision and OBJ text. Run by tools/run-tests.sh with $SRS = the binary.
. "$(dirname "$0")/clitest.sh"

"$SRS" gen --base octahedron --levels 5 --amplitude 0.05 -o "$T/o.srm" 2>/dev/null || fail "gen octahedron"
"$SRS" gen --base disk --levels 4 --amplitude 0.05 -o "$T/d.srm" 2>/dev/null || fail "gen disk"
"$SRS" forward "$T/o.srm" -o "$T/o.srw" 2>/dev/null || fail forward
"$SRS" encode "$T/o.srm" -o "$T/o.srz" 2>/dev/null || fail encode

# ---- results on stdout only: two runs print the same bytes -------------------
for args in "analyze $T/o.srm" "analyze $T/o.srm --json" "info $T/o.srm" "info $T/o.srw --json" \
            "dist $T/o.srm $T/d.srm" "rd $T/d.srm --rates 1,4"; do
    # shellcheck disable=SC2086
    T2="-T 2"; [ "${args#info}" != "$args" ] && T2=
    # shellcheck disable=SC2086
    "$SRS" -q $args > "$T/r1" 2>/dev/null && "$SRS" -q $args $T2 > "$T/r2" 2>/dev/null
    if [ "${args#*--json}" != "$args" ]; then
        grep -v '"run"\|"seconds"' "$T/r1" > "$T/r1s"; grep -v '"run"\|"seconds"' "$T/r2" > "$T/r2s"
    else cp "$T/r1" "$T/r1s"; cp "$T/r2" "$T/r2s"; fi
    cmp -s "$T/r1s" "$T/r2s" && ok "same stdout twice: $(echo "$args" | sed "s|$T/||g")" \
        || fail "same stdout twice: $(echo "$args" | sed "s|$T/||g"): $(diff "$T/r1s" "$T/r2s" | head -c 300)"
done
"$SRS" analyze "$T/o.srm" > "$T/out" 2> "$T/err"
grep -q 'peak RSS' "$T/out" && fail "analyze: run line on stdout" || ok "analyze: no run line on stdout"
grep -q '^srstream analyze: [0-9.]* s, peak RSS' "$T/err" && ok "analyze: run line on stderr" \
    || fail "analyze: run line on stderr: $(head -c 200 "$T/err")"
"$SRS" -q analyze "$T/o.srm" > /dev/null 2> "$T/err"
[ ! -s "$T/err" ] && ok "analyze -q: nothing on stderr" || fail "analyze -q: $(head -c 200 "$T/err")"
"$SRS" analyze "$T/o.srm" --json 2>/dev/null | python3 -c '
import json, sys
d = json.load(sys.stdin)
r = d["run"]
assert set(r) >= {"threads", "seconds", "peak_rss_kib"} and r["threads"] >= 1, r
assert [L["level"] for L in d["per_level"]] == list(range(1, d["levels"] + 1)), d["per_level"]
' && ok "analyze --json: run figures kept, per_level[].level" || fail "analyze --json: run figures, per_level"

# ---- a closed stdout: quiet, 141 (128 + SIGPIPE) -------------------------------
# $1 name, $2 "big" (more than a pipe holds: must die of SIGPIPE) or "small"
# (may be written before head exits: 0 or 141), then the command
pipe_check() {
    n=$1; size=$2; shift 2
    { "$SRS" -q "$@" 2> "$T/perr"; echo $? > "$T/prc"; } | head -1 > /dev/null
    rc=$(cat "$T/prc")
    if [ -s "$T/perr" ]; then fail "$n | head -1: stderr '$(head -c 200 "$T/perr")'"
    elif [ "$rc" = 141 ] || { [ "$size" = small ] && [ "$rc" = 0 ]; }; then ok "$n | head -1 (exit $rc)"
    else fail "$n | head -1: exit $rc"; fi
}
pipe_check "dump" big dump "$T/o.srw"
pipe_check "export -o -" big export "$T/o.srm" --format obj -o -
pipe_check "decode -o -" big decode "$T/o.srz" --format obj -o -
pipe_check "gen -o -" big gen --base octahedron --levels 6 -o -
pipe_check "inverse -o -" big inverse "$T/o.srw" -o -
pipe_check "forward -o -" big forward "$T/o.srm" -o -
pipe_check "encode -o -" small encode "$T/o.srm" -o -
pipe_check "analyze" small analyze "$T/o.srm"
pipe_check "info" small info "$T/o.srm"
pipe_check "info --json" small info "$T/o.srm" --json
pipe_check "dist" small dist "$T/o.srm" "$T/d.srm"
pipe_check "rd" small rd "$T/d.srm" --rates 1

# ---- one spelling of --step / --bits, old ones as aliases ------------------------
for c in analyze encode rd; do
    "$SRS" "$c" --help > "$T/h"
    grep -q -- '--step Q' "$T/h" && grep -q -- '--bits B' "$T/h" && grep -q -- 'alias --q' "$T/h" \
        && grep -q -- 'alias --quant-bits' "$T/h" && ok "$c --help: --step, --bits and their aliases" \
        || fail "$c --help: --step/--bits: $(grep -- '--step\|--bits\|--q' "$T/h")"
done
grep -q 'default 12' "$T/h" 2>/dev/null; "$SRS" analyze --help | grep -q '(default 12' && ok "analyze --help: default 12" || fail "analyze --help: default 12"
"$SRS" encode --help | grep -q '(default 16' && ok "encode --help: default 16" || fail "encode --help: default 16"
"$SRS" rd --help | grep -q '\[16\]' && ok "rd --help: default 16" || fail "rd --help: default 16"
"$SRS" encode "$T/d.srm" --bits 10 -o "$T/b1.srz" 2>/dev/null && "$SRS" encode "$T/d.srm" --quant-bits 10 -o "$T/b2.srz" 2>/dev/null \
    && cmp -s "$T/b1.srz" "$T/b2.srz" && ok "encode --bits == --quant-bits" || fail "encode --bits == --quant-bits"
"$SRS" encode "$T/d.srm" --step 0.001 -o "$T/s1.srz" 2>/dev/null && "$SRS" encode "$T/d.srm" --q 0.001 -o "$T/s2.srz" 2>/dev/null \
    && cmp -s "$T/s1.srz" "$T/s2.srz" && ok "encode --step == --q" || fail "encode --step == --q"
"$SRS" analyze "$T/d.srm" --quant-bits 8 > "$T/a1" 2>/dev/null && "$SRS" analyze "$T/d.srm" --bits 8 > "$T/a2" 2>/dev/null \
    && cmp -s "$T/a1" "$T/a2" && ok "analyze --quant-bits == --bits" || fail "analyze --quant-bits == --bits"
"$SRS" analyze "$T/d.srm" --q 0.01 > "$T/a1" 2>/dev/null && "$SRS" analyze "$T/d.srm" --step 0.01 > "$T/a2" 2>/dev/null \
    && cmp -s "$T/a1" "$T/a2" && ok "analyze --q == --step" || fail "analyze --q == --step"
"$SRS" rd "$T/d.srm" --rates 2 --step 0.001 --json > "$T/r1" 2>/dev/null && "$SRS" rd "$T/d.srm" --rates 2 --q 0.001 --json > "$T/r2" 2>/dev/null \
    && cmp -s "$T/r1" "$T/r2" && ok "rd --step == --q" || fail "rd --step == --q"
"$SRS" rd "$T/d.srm" --rates 2 --bits 12 --json > "$T/r1" 2>/dev/null && "$SRS" rd "$T/d.srm" --rates 2 --quant-bits 12 --json > "$T/r2" 2>/dev/null \
    && cmp -s "$T/r1" "$T/r2" && ok "rd --bits == --quant-bits" || fail "rd --bits == --quant-bits"
for c in analyze encode rd; do
    check_fails "$c --bits 0" "--bits needs an integer 1..52" "$SRS" "$c" "$T/d.srm" --bits 0 -o "$T/never.srz"
    check_fails "$c --step -1" "--step needs a positive number" "$SRS" "$c" "$T/d.srm" --step -1 -o "$T/never.srz"
done

# ---- -T N / --threads N: everywhere alike, all online CPUs by default -------------
for c in forward inverse analyze dump dist rd gen encode decode; do
    "$SRS" "$c" --help > "$T/h"
    grep -q -- '-T N, --threads N' "$T/h" && grep -q 'all online' "$T/h" && ok "$c --help: -T N, --threads N, all online CPUs" \
        || fail "$c --help: -T: $(grep -i thread "$T/h")"
    check_fails "$c -T 0" "-T needs a number of threads 1..1024" "$SRS" "$c" -T 0 "$T/o.srm"
done
"$SRS" gen --base octahedron --levels 3 -T 1 -o "$T/g1.srm" 2>/dev/null && "$SRS" gen --base octahedron --levels 3 --threads=2 -o "$T/g2.srm" 2>/dev/null \
    && cmp -s "$T/g1.srm" "$T/g2.srm" && ok "gen -T 1 == --threads=2" || fail "gen -T 1 == --threads=2"
"$SRS" -q analyze "$T/o.srm" --json | python3 -c '
import json, os, sys
r = json.load(sys.stdin)["run"]
assert r["threads"] == min(os.cpu_count(), 1024) or r["threads"] == len(os.sched_getaffinity(0)), r
' && ok "analyze: all CPUs by default" || fail "analyze: all CPUs by default"

# ---- JSON keys ---------------------------------------------------------------------
"$SRS" -q gen --base octahedron --levels 2 -f -o "$T/g.srm" --json > "$T/j" &&
python3 -c 'import json,sys; r=json.load(open(sys.argv[1])); assert r["faces"] == 128 and "triangles" not in r, r' "$T/j" \
    && ok "gen --json: faces" || fail "gen --json: faces: $(cat "$T/j")"
for c in "gen --base octahedron --levels 2" "forward $T/o.srm" "inverse $T/o.srw"; do
    # shellcheck disable=SC2086
    "$SRS" -q $c -f -o "$T/s.out" --json > "$T/j" &&
    python3 -c 'import json,sys; r=json.load(open(sys.argv[1])); assert "seconds" not in r and r["run"]["seconds"] >= 0, r' "$T/j" \
        && ok "${c%% *} --json: the time under run" || fail "${c%% *} --json: $(cat "$T/j")"
done
"$SRS" -q encode "$T/d.srm" -f -o "$T/e.srz" --json > "$T/j" &&
python3 -c 'import json,sys; r=json.load(open(sys.argv[1])); assert r["step"] > 0 and "q" not in r, r' "$T/j" \
    && ok "encode --json: step" || fail "encode --json: step: $(cat "$T/j")"
"$SRS" -q dist "$T/o.srm" "$T/o.srm" --json > "$T/j" &&
python3 -c 'import json,sys; r=json.load(open(sys.argv[1])); assert r["psnr"] is None and r["diagonal"] > 0 and "diag" not in r, r' "$T/j" \
    && ok "dist --json: psnr null at RMS 0, diagonal" || fail "dist --json: $(cat "$T/j")"
"$SRS" -q rd "$T/d.srm" --rates 1,1000 --json > "$T/j" &&
python3 -c '
import json, sys
r = json.load(open(sys.argv[1]))
assert r["diagonal"] > 0 and "diag" not in r, r
for s in r["series"]:
    assert s["bytes"] > 0 and s["step"] > 0 and "stream_bytes" not in s and "q" not in s, s
    for p in s["points"]: assert p["psnr"] is None or isinstance(p["psnr"], float), p
' "$T/j" && ok "rd --json: diagonal, bytes, step, numeric psnr" || fail "rd --json: $(head -c 300 "$T/j")"
for f in o.srm o.srw; do
    "$SRS" -q info "$T/$f" --json > "$T/j" &&
    python3 -c '
import json, math, sys
r = json.load(open(sys.argv[1]))
lo, hi = r["bbox"]["min"], r["bbox"]["max"]
assert r["input"] == sys.argv[2], r["input"]
assert abs(r["diagonal"] - math.dist(lo, hi)) <= 1e-12 * r["diagonal"], r
assert r["bbox_of"] == ("M^N" if r["kind"] == "geometry" else "M^0"), r
assert [L["level"] for L in r["per_level"]] == list(range(r["levels"] + 1)), r
' "$T/j" "$T/$f" && ok "info --json $f: input, diagonal, bbox_of" || fail "info --json $f: $(head -c 300 "$T/j")"
done

# ---- one level limit, the library's -----------------------------------------------
max=16 # the default of srs_limits.max_levels
check_fails "import --levels 17" "--levels needs a number 1..$max" "$SRS" import "$T/x.obj" --levels 17 -o "$T/never.srm"
check_fails "export --level 17" "--level needs a number 0..$max" "$SRS" export "$T/o.srm" --level 17 -o "$T/never.obj"
check_fails "decode --level 17" "--level needs a number 0..$max" "$SRS" decode "$T/o.srz" --level 17 -o "$T/never.obj"
check_fails "gen --levels 17" "from 0 to $max" "$SRS" gen --levels 17 -o "$T/never.srm"

# ---- messages: no repeated command name, right plurals ----------------------------
# the library's message starts "gen: ", the CLI's "srstream gen: "
check_fails "gen: vertex limit" "srstream gen: 16 levels give" "$SRS" gen --levels 16 -o "$T/never.srm"
grep -q 'gen: gen:' "$T/err" && fail "gen: 'gen: gen:' in '$(cat "$T/err")'" || ok "gen: the command named once"
"$SRS" -v gen --base octahedron --levels 1 -f -o "$T/g1.srm" 2> "$T/err"
grep -q ' 1 level,' "$T/err" && ok "gen -v: '1 level'" || fail "gen -v: '$(cat "$T/err")'"
"$SRS" -q analyze "$T/g1.srm" > "$T/out" 2>/dev/null
grep -q ': 1 level,' "$T/out" && ok "analyze: '1 level'" || fail "analyze: '$(head -1 "$T/out")'"
"$SRS" analyze "$T/g1.srm" -T 1 2>&1 >/dev/null | grep -q ' 1 thread;' && ok "analyze: '1 thread'" || fail "analyze: '1 thread'"

# ---- decode --level J of a whole stream: the bounding box of export --level J -----
bbox_close() { # A.obj B.obj: the bounding boxes agree within 2 % of A's diagonal
    python3 - "$1" "$2" <<'PY'
import math, sys
def box(p):
    v = [list(map(float, l.split()[1:4])) for l in open(p) if l.startswith("v ")]
    return [min(x[k] for x in v) for k in range(3)], [max(x[k] for x in v) for k in range(3)]
(la, ha), (lb, hb) = box(sys.argv[1]), box(sys.argv[2])
d = math.dist(la, ha)
err = max(abs(a - b) for a, b in zip(la + ha, lb + hb))
assert err <= 0.02 * d, (la, ha, lb, hb, d)
PY
}
level_check() { # NAME M.srm LEVELS
    "$SRS" -q encode "$2" -f -o "$T/l.srz" || { fail "$1: encode"; return; }
    j=2
    while [ "$j" -le "$3" ]; do
        "$SRS" -q export "$2" --level "$j" -f -o "$T/le.obj" && "$SRS" -q decode "$T/l.srz" --level "$j" -f -o "$T/ld.obj" \
            && bbox_close "$T/le.obj" "$T/ld.obj" > "$T/py" 2>&1 && ok "$1: decode --level $j bbox == export --level $j" \
            || fail "$1: decode --level $j: $(tail -c 300 "$T/py")"
        j=$((j + 1))
    done
    check_fails "$1: decode --level $(($3 + 1)) beyond the stream" "level" "$SRS" decode "$T/l.srz" --level $(($3 + 1)) -f -o "$T/never.obj"
    [ "$rc" = 1 ] && ok "$1: exit 1 beyond the stream" || fail "$1: exit $rc beyond the stream"
}
level_check "closed octahedron" "$T/o.srm" 5
level_check "open disk" "$T/d.srm" 4
D=$(data_dir)
if [ -n "$D" ] && [ -f "$D/bunny-disk3.obj" ]; then
    if "$SRS" -q import "$D/bunny-disk3.obj" -f -o "$T/bunny.srm"; then
        L=$("$SRS" info "$T/bunny.srm" --json | python3 -c 'import json,sys; print(json.load(sys.stdin)["levels"])')
        level_check "open bunny-disk3" "$T/bunny.srm" "$L"
    else fail "import bunny-disk3"; fi
else
    skip "bunny-disk3: the shared meshes (../shared/data or \$SRS_DATA) are not here"
fi

# ---- PLY precision, OBJ text -------------------------------------------------------
for c in export decode; do
    if [ "$c" = export ]; then src="$T/d.srm"; else src="$T/l.srz"; fi
    "$SRS" -q "$c" "$src" -f -o "$T/p.ply" && grep -q '^property float x$' "$T/p.ply" && ! grep -q 'property double' "$T/p.ply" \
        && ok "$c PLY: property float by default" || fail "$c PLY: $(grep property "$T/p.ply" | head -3)"
    "$SRS" -q "$c" "$src" --f64 -f -o "$T/p64.ply" && grep -q '^property double x$' "$T/p64.ply" \
        && ok "$c PLY --f64: property double" || fail "$c PLY --f64: $(grep property "$T/p64.ply" | head -3)"
    "$SRS" -q "$c" "$src" --binary -f -o "$T/pb.ply" || fail "$c binary PLY"
    if command -v draco_encoder > /dev/null 2>&1; then
        for p in p pb; do
            draco_encoder -i "$T/$p.ply" -o "$T/$p.drc" > "$T/py" 2>&1 && [ -s "$T/$p.drc" ] \
                && ok "draco_encoder accepts $c's $p.ply" || fail "draco_encoder on $c's $p.ply: $(tail -c 200 "$T/py")"
        done
    else
        skip "draco_encoder not installed (Debian package draco): PLY not checked against it"
    fi
done
printf 'v 0.125791 0 0\nv 1 0.3 0\nv 0 1 0.7\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 1 4 3\n' > "$T/tet.obj"
"$SRS" -q gen --base "$T/tet.obj" --levels 0 --amplitude 0 -f -o "$T/tet.srm" && "$SRS" -q export "$T/tet.srm" -f -o "$T/tet2.obj" \
    && grep -q '^v 0.125791 0 0$' "$T/tet2.obj" && ok "OBJ text: 0.125791 printed as 0.125791" \
    || fail "OBJ text: $(grep '^v' "$T/tet2.obj" | head -2)"

summary
