# cli_analyze.sh -- `srstream analyze` and `forward --scheme optimized` from
# the command line: the tables and the JSON carry gamma (raw, significance,
# reason, used) and the fits; -T 1 == -T 2; stdin; the optimized .srw inverts.
# Run by tools/run-tests.sh with $SRS = the binary.
. "$(dirname "$0")/clitest.sh"

check analyze_help "$SRS" analyze --help
"$SRS" --help | grep -q "^  analyze " && ok analyze_listed || fail "analyze_listed: not in srstream --help"

"$SRS" gen --base octahedron --levels 5 --amplitude 0.05 -o "$T/a.srm" 2>/dev/null || fail gen
"$SRS" gen --base disk --levels 4 --amplitude 0.05 -o "$T/d.srm" 2>/dev/null || fail "gen disk"

check analyze_text "$SRS" analyze "$T/a.srm"
cp "$T/out" "$T/text"
for pat in "res" "classical" "optimized" "total bits" "bpv" "reduction" "raw" "significance" \
           "reason" "used" "pre-update evens E" "cert" "L1 norms" "side information"; do
    grep -q -- "$pat" "$T/text" && ok "text has '$pat'" || fail "text lacks '$pat'"
done
# one gamma line per level: res, raw, significance, a reason name, the gamma used
# the run's figures (time, RSS, threads) are on stderr, never among the results
grep -q "peak RSS" "$T/text" && fail "text holds the run line" || ok "text without the run line"
grep -q "^srstream analyze: .* s, peak RSS .*, [0-9]* threads*; working arrays" "$T/err" && ok "run line on stderr" \
    || fail "run line on stderr: $(head -c 200 "$T/err")"
check analyze_text_q "$SRS" -q analyze "$T/a.srm"
cmp -s "$T/out" "$T/text" && [ ! -s "$T/err" ] && ok "analyze -q: same stdout, nothing on stderr" || fail "analyze -q"
n=$(grep -cE '^ +[1-5] +[-0-9.e+]+ +[0-9.e+-]+ +(fitted|zero|rounding|noise|range) +[0-9.]+$' "$T/text")
[ "$n" -eq 5 ] && ok "five gamma lines" || fail "five gamma lines: found $n"

check analyze_json "$SRS" analyze "$T/a.srm" --json
cp "$T/out" "$T/j1"
python3 - "$T/j1" <<'PY' && ok "json parses, gamma fields present" || fail "json parses, gamma fields present"
import json, sys
d = json.load(open(sys.argv[1]))
assert d["levels"] == 5 and len(d["per_level"]) == 5
for L in d["per_level"]:
    g = L["gamma"]
    assert set(["raw", "significance", "reason", "used"]) <= set(g)
    assert g["reason"] in ("fitted", "zero", "rounding", "noise", "range")
    assert g["used"] == 0.75 or g["reason"] == "fitted"
    for f in ("alpha_n", "alpha_t"):
        assert L[f]["certified"] is True
        assert L[f]["objective"] <= L[f]["objective_classical"]
    assert len(L["classical"]["entropy"]) == 3
tb = d["total_bits"]
assert abs(d["reduction"] - (tb["classical"] - tb["optimized"]) / tb["classical"]) < 1e-12
PY

# -T 1 == -T 2 (the run line holds time, RSS and threads)
check analyze_T2 "$SRS" analyze "$T/a.srm" --json -T 2
grep -v '"run"' "$T/j1" > "$T/j1s"; grep -v '"run"' "$T/out" > "$T/j2s"
check "analyze -T 1 == -T 2" cmp "$T/j1s" "$T/j2s"
check analyze_mem "$SRS" analyze "$T/a.srm" --json -T 3 --mem 1K
grep -v '"run"' "$T/out" > "$T/j3s"
check "analyze spilled == in RAM" cmp "$T/j1s" "$T/j3s"
check analyze_stdin sh -c "cat '$T/a.srm' | '$SRS' analyze - --json > '$T/js'"
grep -v '"run"\|"input"' "$T/js" > "$T/jss"; grep -v '"input"' "$T/j1s" > "$T/j1i"
check "analyze stdin == file" cmp "$T/j1i" "$T/jss"

# quantization options
check analyze_step "$SRS" analyze "$T/a.srm" --step 0.01
grep -q "q = 0.01 (given" "$T/out" && ok "step given" || fail "step given"
check analyze_bits "$SRS" analyze "$T/d.srm" --bits 8
grep -q "/ 2^8)" "$T/out" && ok "bits 8" || fail "bits 8"
check_fails analyze_bad_step "step" "$SRS" analyze "$T/a.srm" --step -1
check_fails analyze_no_input "no input" "$SRS" analyze
check_fails analyze_wrong_kind "geometry" sh -c "'$SRS' forward '$T/a.srm' -o '$T/a.srw' && '$SRS' analyze '$T/a.srw'"

# forward --scheme optimized: byte-identical over threads, and it inverts
check fwd_opt "$SRS" forward --scheme optimized "$T/d.srm" -o "$T/o1.srw"
check fwd_opt_T2 "$SRS" forward --scheme optimized -T 2 "$T/d.srm" -o "$T/o2.srw"
check "optimized -T 1 == -T 2" cmp "$T/o1.srw" "$T/o2.srw"
check "optimized differs from classical" sh -c "'$SRS' forward '$T/d.srm' -o '$T/c.srw' && ! cmp -s '$T/c.srw' '$T/o1.srw'"
check inverse_opt "$SRS" inverse "$T/o1.srw" -o "$T/o1.srm"
check inverse_opt_verify "$SRS" info "$T/o1.srm" --verify
check_fails fwd_bad_scheme "scheme" "$SRS" forward --scheme fancy "$T/d.srm" -o "$T/x.srw"

D=$(data_dir)
if [ -n "$D" ]; then
    check import_bunny "$SRS" import "$D/bunny-octa6.off" -o "$T/b.srm"
    check analyze_bunny "$SRS" analyze "$T/b.srm"
    grep -q "total bits" "$T/out" && ok "bunny table" || fail "bunny table"
else
    skip "bunny: no ../shared/data"
fi
summary
