# cli_dist.sh -- `srstream dist` from the command line. Run by tools/run-tests.sh
# with $SRS = the srstream binary.
. "$(dirname "$0")/clitest.sh"

check dist_help "$SRS" dist --help
grep -q -- '--samples N' "$T/out" && grep -q 'diagonal of A' "$T/out" && ok dist_help_text || fail dist_help_text
"$SRS" --help | grep -q '^  dist ' && ok dist_listed || fail "dist_listed: not in srstream --help"

# inputs: two generated meshes, A also exported to every text format
check dist_gen_a "$SRS" gen --levels 3 -o "$T/a.srm"
check dist_gen_b "$SRS" gen --levels 3 --seed 2 -o "$T/b.srm"
check dist_export_obj "$SRS" export "$T/a.srm" -o "$T/a.obj"
check dist_export_off "$SRS" export "$T/a.srm" -o "$T/a.off"
check dist_export_ply "$SRS" export "$T/a.srm" --binary -o "$T/a.ply"

# json NAME FILE KEY: the value of KEY in a one-object JSON file
json() { python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])' "$1" "$2"; }

# the same surface: zero distance, infinite PSNR, in the formats that keep
# every bit (OBJ, OFF); PLY has float32 coordinates: within their rounding
for f in obj off; do
    check "dist_same_$f" "$SRS" dist "$T/a.srm" "$T/a.$f"
    grep -q '^RMS  *0  *0  *0 ' "$T/out" && grep -q '^PSNR  *inf dB' "$T/out" && ok "dist_same_${f}_zero" \
        || fail "dist_same_${f}_zero: $(cat "$T/out")"
done
check dist_same_ply "$SRS" dist "$T/a.srm" "$T/a.ply" --json
python3 -c 'import json,sys; r = json.load(open(sys.argv[1])); assert r["psnr"] > 130 and r["hausdorff"] < 1e-6 * r["diagonal"], r' "$T/out" \
    >"$T/py" 2>&1 && ok dist_same_ply_float32 || fail "dist_same_ply_float32: $(cat "$T/py")"
check dist_same_json "$SRS" dist "$T/a.obj" "$T/a.srm" --json
cp "$T/out" "$T/same.json"
[ "$(json "$T/same.json" psnr)" = None ] && [ "$(json "$T/same.json" hausdorff)" = 0 ] && [ "$(json "$T/same.json" rms)" = 0 ] && ok dist_same_json_values \
    || fail "dist_same_json_values: $(cat "$T/same.json")"

# two different surfaces: the symmetric values are the larger one-sided ones,
# PSNR follows from A's diagonal
check dist_ab_json "$SRS" dist "$T/a.srm" "$T/b.srm" --json
cp "$T/out" "$T/ab.json"
python3 - "$T/ab.json" <<'EOF' >"$T/py" 2>&1 && ok dist_ab_consistent || fail "dist_ab_consistent: $(cat "$T/py")"
import json, math, sys
r = json.load(open(sys.argv[1]))
assert r["rms"] > 0 and r["rms"] == max(r["rms_ab"], r["rms_ba"]), r
assert r["mean"] == max(r["mean_ab"], r["mean_ba"]) and r["hausdorff"] == max(r["hausdorff_ab"], r["hausdorff_ba"])
assert r["mean"] <= r["rms"] <= r["hausdorff"]
assert r["diagonal_of"] == "A" and abs(r["psnr"] - 20 * math.log10(r["diagonal"] / r["rms"])) < 1e-9
assert r["samples_ab"] >= 5000 and r["faces_a"] == 512 and r["vertices_a"] == 258
EOF
check dist_ba_json "$SRS" dist "$T/b.srm" "$T/a.srm" --json
cp "$T/out" "$T/ba.json"
[ "$(json "$T/ab.json" rms)" = "$(json "$T/ba.json" rms)" ] && [ "$(json "$T/ab.json" rms_ab)" = "$(json "$T/ba.json" rms_ba)" ] \
    && ok dist_symmetric || fail dist_symmetric

# the thread count changes nothing; --samples is honoured
"$SRS" dist "$T/a.srm" "$T/b.srm" -T 1 > "$T/t1" && "$SRS" dist "$T/a.srm" "$T/b.srm" --threads 3 > "$T/t3" \
    && cmp -s "$T/t1" "$T/t3" && ok dist_threads_same || fail dist_threads_same
check dist_samples "$SRS" dist "$T/a.srm" "$T/b.srm" --samples 2k --json
n=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["samples_ab"])' "$T/out")
[ "$n" -ge 1000 ] && [ "$n" -le 4000 ] && ok dist_samples_count || fail "dist_samples_count: $n"

# stdin, for a text mesh and for a container
"$SRS" dist - "$T/b.srm" --json < "$T/a.obj" > "$T/stdin_obj.json" && [ "$(json "$T/stdin_obj.json" rms)" = "$(json "$T/ab.json" rms)" ] \
    && ok dist_stdin_obj || fail dist_stdin_obj
cat "$T/a.srm" | "$SRS" dist - "$T/b.srm" --json > "$T/stdin_srm.json" && [ "$(json "$T/stdin_srm.json" rms)" = "$(json "$T/ab.json" rms)" ] \
    && ok dist_stdin_srm || fail dist_stdin_srm

# bad inputs fail clearly (exit 1, the file and the problem named)
printf 'v 0 0 0\nv 1 0 0\nf 1 2 7\n' > "$T/bad.obj"
check_fails dist_bad_obj "bad.obj: OBJ line 3" "$SRS" dist "$T/a.srm" "$T/bad.obj"
head -c 3000 "$T/a.srm" > "$T/cut.srm"
check_fails dist_truncated_srm "cut.srm" "$SRS" dist "$T/cut.srm" "$T/a.srm"
check_fails dist_stdin_bad_obj "<stdin>: OBJ line 3" sh -c "'$SRS' dist '$T/a.srm' - < '$T/bad.obj'"
check_fails dist_missing "cannot open" "$SRS" dist "$T/a.srm" "$T/none.obj"
printf 'v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n' > "$T/flat.obj"
check_fails dist_zero_area "zero total area" "$SRS" dist "$T/flat.obj" "$T/a.srm"

# usage errors exit 2
"$SRS" dist "$T/a.srm" >/dev/null 2>&1; [ $? -eq 2 ] && ok dist_one_input || fail dist_one_input
"$SRS" dist - - >/dev/null 2>&1 </dev/null; [ $? -eq 2 ] && ok dist_two_stdin || fail dist_two_stdin
"$SRS" dist "$T/a.srm" "$T/b.srm" --samples 0 >/dev/null 2>&1; [ $? -eq 2 ] && ok dist_bad_samples || fail dist_bad_samples
"$SRS" dist "$T/a.srm" "$T/b.srm" --bogus >/dev/null 2>&1; [ $? -eq 2 ] && ok dist_bad_option || fail dist_bad_option

summary
