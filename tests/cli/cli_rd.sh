# cli_rd.sh -- `srstream rd` from the command line: the table, --csv,
# --json, and an SVG plot that parses as XML and carries its labels, legend
# and the extra curves of --extra. Run by tools/run-tests.sh with $SRS = the
# srstream binary.
. "$(dirname "$0")/clitest.sh"

check rd_help "$SRS" rd --help
grep -q -- '--rates' "$T/out" && grep -q -- '--extra' "$T/out" && grep -q 'bounding-box diagonal' "$T/out" &&
    ok rd_help_text || fail rd_help_text
"$SRS" --help | grep -q '^  rd ' && ok rd_listed || fail "rd_listed: not in srstream --help"

check rd_gen "$SRS" gen --levels 4 -o "$T/m.srm"
# m.srm: 1026 vertices; 2 bpv = 256 bytes, 8 bpv = 1026 bytes, 1000 bpv = the whole stream
check rd_table "$SRS" rd "$T/m.srm" --rates 2,8,1000
cp "$T/out" "$T/table"
grep -q '^classical ' "$T/table" && grep -q '^optimized ' "$T/table" && ok rd_table_schemes || fail rd_table_schemes
grep -q 'diagonal of the input' "$T/table" && ok rd_table_reference || fail rd_table_reference
awk '$1 == "classical" && $3 == 1026 { f = 1 } END { exit !f }' "$T/table" && ok rd_table_bytes ||
    fail "rd_table_bytes: $(grep classical "$T/table")"
grep -q ' \*$' "$T/table" && ok rd_table_full_marked || fail rd_table_full_marked

# CSV: one row per scheme and rate, PSNR non-decreasing within a scheme
check rd_csv "$SRS" rd "$T/m.srm" --rates 2,8,1000 --scheme classical --csv -
[ "$(head -n 1 "$T/out")" = "scheme,target_bpv,bpv,bytes,psnr,rms_rel,hausdorff_rel,full" ] &&
    [ "$(grep -c '^classical,' "$T/out")" = 3 ] && ! grep -q '^optimized' "$T/out" && ok rd_csv_rows ||
    fail "rd_csv_rows: $(cat "$T/out")"
awk -F, 'NR > 1 && $5 != "" { if (p != "" && $5 + 0.05 < p) bad = 1; p = $5 } END { exit bad }' "$T/out" &&
    ok rd_csv_monotone || fail "rd_csv_monotone: $(cat "$T/out")"
tail -n 1 "$T/out" | awk -F, '{ exit !($8 == 1 && $5 > 90) }' && ok rd_csv_full || fail "rd_csv_full: $(tail -n 1 "$T/out")"

# extra curves + SVG (to a file, with the table on stdout)
printf 'label,bpv,psnr\n# a comment\nDraco <qp>,4,60\nDraco <qp>,8,75\nother & co,2,50\n' > "$T/extra.csv"
check rd_svg "$SRS" rd "$T/m.srm" --rates 1,4 --svg "$T/p.svg" --extra "$T/extra.csv" --title 'RD of m'
grep -q '^Draco <qp> ' "$T/out" && ok rd_extra_in_table || fail rd_extra_in_table
if python3 -c 'import xml.etree.ElementTree' 2>/dev/null; then
    if python3 - "$T/p.svg" > "$T/xml" 2>&1 <<'EOF'
import sys, xml.etree.ElementTree as ET
root = ET.parse(sys.argv[1]).getroot()
assert root.tag == '{http://www.w3.org/2000/svg}svg', root.tag
texts = [t.text for t in root.iter('{http://www.w3.org/2000/svg}text')]
for want in ['RD of m', 'srstream classical', 'srstream optimized', 'Draco <qp>', 'other & co']:
    assert want in texts, (want, texts)
assert any(t and t.startswith('rate (bits per vertex') for t in texts), texts
assert any(t and t.startswith('PSNR (dB)') for t in texts), texts
series = [g for g in root.iter('{http://www.w3.org/2000/svg}g') if g.get('class') == 'series']
assert [g.get('data-label') for g in series] == ['srstream classical', 'srstream optimized', 'Draco <qp>', 'other & co'], series
EOF
    then ok rd_svg_xml; else fail "rd_svg_xml: $(tail -n 3 "$T/xml")"; fi
else
    skip "rd_svg_xml: python3 xml.etree not available"
fi

# the plot alone on stdout
check rd_svg_stdout "$SRS" rd "$T/m.srm" --rates 4 --scheme optimized --svg -
head -c 5 "$T/out" | grep -q '<?xml' && grep -q '</svg>' "$T/out" && ok rd_svg_stdout_doc || fail rd_svg_stdout_doc

# JSON
check rd_json "$SRS" rd "$T/m.srm" --rates 4,1000 --json
if python3 -c 'import json' 2>/dev/null; then
    python3 -c '
import json, sys
d = json.load(open(sys.argv[1]))
assert d["vertices"] == 1026 and d["diagonal_of"] == "input" and d["diagonal"] > 0, d
s = d["series"]
assert [x["scheme"] for x in s] == ["classical", "optimized"], s
for x in s:
    p = x["points"]
    assert p[0]["bytes"] == 513 and p[1]["full"] and p[1]["bytes"] == x["bytes"] and x["step"] > 0, p
    assert p[1]["psnr"] is None or p[1]["psnr"] >= p[0]["psnr"], p
' "$T/out" 2> "$T/err" && ok rd_json_fields || fail "rd_json_fields: $(tail -n 2 "$T/err")"
else
    skip "rd_json_fields: python3 json not available"
fi

# auto: at each rate the stream of `encode --rate R` (one encode per rate),
# its bytes and what it kept; a comma list of schemes gives curves in a
# fixed order
check rd_auto "$SRS" rd "$T/m.srm" --rates 0.1,3,1000 --scheme auto,classical --csv -
[ "$(cut -d, -f1 "$T/out" | sed 1d | uniq | tr '\n' ' ')" = "classical auto " ] && ok rd_auto_order ||
    fail "rd_auto_order: $(cat "$T/out")"
grep -q '^auto,0.10000000000000001,[^,]*,[0-9]*,,,,0$' "$T/out" && ok rd_auto_below_base ||
    fail "rd_auto_below_base: $(grep '^auto,0.1' "$T/out")"
cp "$T/out" "$T/auto.csv"
for r in 3 1000; do
    check "rd_auto_encode_$r" "$SRS" -f encode "$T/m.srm" --rate $r -o "$T/a$r.srz"
    awk -F, -v r=$r -v b="$(wc -c < "$T/a$r.srz")" '$1 == "auto" && $2 == r { f = $4 == b } END { exit !f }' "$T/auto.csv" &&
        ok "rd_auto_bytes_$r" || fail "rd_auto_bytes_$r: $(wc -c < "$T/a$r.srz") bytes vs $(grep "^auto,$r," "$T/auto.csv")"
done
check rd_auto_table "$SRS" rd "$T/m.srm" --rates 3 --scheme all
grep -c '^classical \|^optimized \|^auto ' "$T/out" | grep -qx 3 &&
    grep -q '^auto .*  \(classical\|optimized\|per-level [0-9,]*\)$' "$T/out" && ok rd_auto_table_kept ||
    fail "rd_auto_table_kept: $(cat "$T/out")"
check_fails rd_bad_scheme_list 'scheme' "$SRS" rd "$T/m.srm" --scheme classical,fancy

# errors
check_fails rd_no_input 'no input' "$SRS" rd
check_fails rd_bad_rates 'rates' "$SRS" rd "$T/m.srm" --rates 1,-2
check_fails rd_bad_rates2 'rates' "$SRS" rd "$T/m.srm" --rates 1,,2
check_fails rd_bad_scheme 'scheme' "$SRS" rd "$T/m.srm" --scheme fancy
check_fails rd_two_stdout 'stdout' "$SRS" rd "$T/m.srm" --json --svg -
check_fails rd_missing 'cannot open' "$SRS" rd "$T/nope.srm"
printf 'label,bpv,psnr\nDraco,4,60\nDraco,four,61\n' > "$T/bad.csv"
check_fails rd_bad_extra 'bad.csv:3' "$SRS" rd "$T/m.srm" --extra "$T/bad.csv"
check rd_forward "$SRS" forward "$T/m.srm" -o "$T/m.srw"
check_fails rd_wavelet_input 'geometry\|wavelet\|kind' "$SRS" rd "$T/m.srw"
check_fails rd_existing_svg 'exists\|-f' "$SRS" rd "$T/m.srm" --rates 4 --svg "$T/p.svg"

check_fails rd_missing_extra "cannot open 'none.csv'" sh -c "cd '$T' && '$SRS' rd m.srm --extra none.csv"
check_fails rd_stdin_damaged "<stdin>" sh -c "head -c 300 '$T/m.srm' | '$SRS' rd - --rates 1"
# the extra curves can come from stdin too
printf 'x,1,40\nx,2,50\n' | "$SRS" rd "$T/m.srm" --rates 1 --samples 10000 --extra - > "$T/out" 2>"$T/err" \
    && grep -q '^x ' "$T/out" && ok rd_extra_stdin || fail "rd_extra_stdin: $(head -c 300 "$T/err")"
summary
