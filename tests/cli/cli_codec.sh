# cli_codec.sh -- `srstream encode / decode` from the command line: quality of
# the full stream, monotone quality over prefixes (--bytes and head -c), rate
# budgets, stdin/stdout, output formats, levels, damaged and wrong inputs.
# Run by tools/run-tests.sh with $SRS = the binary.
. "$(dirname "$0")/clitest.sh"

for c in encode decode; do
    check "${c}_help" "$SRS" $c --help
    "$SRS" --help | grep -q "^  $c " && ok "${c}_listed" || fail "${c}_listed: not in srstream --help"
done

# psnr A B: PSNR of B against A (surface distance, bbox diagonal of A)
psnr() { "$SRS" dist "$1" "$2" --samples 20000 --json 2>/dev/null | sed -n 's/.*"psnr": \([-0-9.e+]*\).*/\1/p'; }
# ge X Y: X >= Y (floats)
ge() { awk -v x="$1" -v y="$2" 'BEGIN { exit !(x + 0 >= y + 0) }'; }

"$SRS" gen --levels 5 -o "$T/c.srm" 2>/dev/null || fail "gen closed"
"$SRS" gen --base disk --levels 5 -o "$T/o.srm" 2>/dev/null || fail "gen open"

for m in c o; do
    check "encode_$m" "$SRS" -f -q encode "$T/$m.srm" -o "$T/$m.srz"
    check "decode_$m" "$SRS" -f decode "$T/$m.srz" -o "$T/$m.dec.srm"
    check "decoded_$m verifies" "$SRS" info "$T/$m.dec.srm" --verify
    p=$(psnr "$T/$m.srm" "$T/$m.dec.srm")
    ge "$p" 100 && ok "full_stream_psnr_$m ($p dB)" || fail "full_stream_psnr_$m: $p dB < 100"
    # quality never drops as more bytes are decoded
    len=$(wc -c < "$T/$m.srz"); prev=0; mono=1; sizes=""
    for k in 1 2 3 4 6 8 11 16 23 32 45 64; do
        b=$((len * k / 64))
        if ! "$SRS" -f -q decode "$T/$m.srz" --bytes "$b" -o "$T/$m.p.srm" 2>"$T/err"; then
            grep -q "ends inside" "$T/err" && continue # before the end of the base mesh
            mono=0; sizes="$sizes $b:error"; break
        fi
        p=$(psnr "$T/$m.srm" "$T/$m.p.srm")
        ge "$p" "$prev" || { mono=0; sizes="$sizes $b:$p<$prev"; }
        sizes="$sizes $b:$p"; prev=$p
    done
    [ $mono = 1 ] && ok "psnr_monotone_$m" || fail "psnr_monotone_$m:$sizes"
done

# head -c N | decode - equals decode --bytes N
len=$(wc -c < "$T/c.srz"); h=$((len / 3))
check decode_bytes "$SRS" -f -q decode "$T/c.srz" --bytes $h -o "$T/b.srm"
check decode_head_stdin sh -c "head -c $h '$T/c.srz' | '$SRS' -f -q decode - -o - > '$T/h.srm'"
check "head -c == --bytes" cmp "$T/b.srm" "$T/h.srm"

# stdin and stdout give the same stream as files
check encode_pipe sh -c "cat '$T/c.srm' | '$SRS' -f -q encode - -o - > '$T/p.srz'"
check "pipe == file" cmp "$T/c.srz" "$T/p.srz"
check "encode deterministic" sh -c "'$SRS' -f -q encode '$T/c.srm' -o - | cmp - '$T/c.srz'"

# budgets: the whole stream fits, and it is a prefix-quality stream
check encode_bytes "$SRS" -f -q encode "$T/c.srm" --bytes 3000 -o "$T/b3.srz"
[ "$(wc -c < "$T/b3.srz")" -le 3000 ] && ok encode_bytes_size || fail "encode_bytes_size: $(wc -c < "$T/b3.srz")"
check decode_budgeted "$SRS" -f -q decode "$T/b3.srz" -o "$T/b3.srm"
check "budget: threads" sh -c "'$SRS' -f -q encode '$T/c.srm' --bytes 3000 -T 2 -o - | cmp - '$T/b3.srz'"
check "encode -T 1 == -T 2" sh -c "'$SRS' -f -q encode '$T/c.srm' -T 1 -o - | cmp - '$T/c.srz'"
for lag in 0 1; do
    check "encode_lag$lag" "$SRS" -f -q encode "$T/c.srm" --tangent-lag $lag -o "$T/lag$lag.srz"
    check "decode_lag$lag" "$SRS" -f -q decode "$T/lag$lag.srz" -o "$T/lag$lag.srm"
    cmp -s "$T/lag$lag.srz" "$T/c.srz" && fail "lag $lag: the same stream as lag 2" || ok "lag $lag: its own stream"
done
check_fails encode_lag3 "--tangent-lag takes 0, 1 or 2" "$SRS" -f encode "$T/c.srm" --tangent-lag 3 -o "$T/x.srz"
# a .srz 3.0, 4.0 or 4.1 stream is refused, naming its version (the version precedes the checksum)
cp "$T/c.srz" "$T/v3.srz"; printf '\003\000\000' | dd of="$T/v3.srz" bs=1 seek=8 conv=notrunc 2>/dev/null
check_fails decode_v3 "srz version 3.0" "$SRS" -f decode "$T/v3.srz" -o "$T/x.srm"
cp "$T/c.srz" "$T/v40.srz"; printf '\000' | dd of="$T/v40.srz" bs=1 seek=10 conv=notrunc 2>/dev/null
check_fails decode_v40 "srz version 4.0 stream: this reader reads version 4.2" "$SRS" -f decode "$T/v40.srz" -o "$T/x.srm"
cp "$T/c.srz" "$T/v41.srz"; printf '\001' | dd of="$T/v41.srz" bs=1 seek=10 conv=notrunc 2>/dev/null
check_fails decode_v41 "srz version 4.1 stream: this reader reads version 4.2" "$SRS" -f decode "$T/v41.srz" -o "$T/x.srm"
# small code-blocks: their own stream, decoded to the same mesh at the full rate
check encode_blocks64 "$SRS" -f -q encode "$T/c.srm" --block-coefs 64 -o "$T/b64.srz"
cmp -s "$T/b64.srz" "$T/c.srz" && fail "--block-coefs 64: the same stream as the default" || ok "block_coefs_own_stream"
check decode_blocks64 "$SRS" -f -q decode "$T/b64.srz" -o "$T/b64.obj"
check decode_default "$SRS" -f -q decode "$T/c.srz" -o "$T/c1.obj"
cmp -s "$T/b64.obj" "$T/c1.obj" && ok block_coefs_same_mesh || fail "--block-coefs 64 decodes to another mesh"
check_fails encode_blocks15 "--block-coefs takes 16..1073741824" "$SRS" -f encode "$T/c.srm" --block-coefs 15 -o "$T/x.srz"
check encode_rate "$SRS" -f -q encode "$T/c.srm" --rate 1.5 -o "$T/r.srz"
v=4098 # vertices of M^5 of the octahedron
[ "$(wc -c < "$T/r.srz")" -le $((v * 3 / 2 / 8)) ] && ok encode_rate_size || fail "encode_rate_size: $(wc -c < "$T/r.srz") bytes for $v vertices at 1.5 bpv"
check_fails encode_budget_too_small "below the header" "$SRS" -f -q encode "$T/c.srm" --bytes 10 -o "$T/x.srz"
check_fails encode_rate_and_bytes "not both" "$SRS" -f encode "$T/c.srm" --rate 1 --bytes 100 -o "$T/x.srz"

# output formats and levels
check decode_obj "$SRS" -f decode "$T/c.srz" -o "$T/c.obj"
grep -q '^f ' "$T/c.obj" && ok decode_obj_faces || fail decode_obj_faces
check decode_ply_binary "$SRS" -f decode "$T/c.srz" --binary -o "$T/c.ply"
head -c 200 "$T/c.ply" | grep -q binary_little_endian && ok decode_ply_header || fail decode_ply_header
check decode_off_stdout sh -c "'$SRS' -f decode '$T/c.srz' --format off -o - > '$T/c.off'"
head -n 1 "$T/c.off" | grep -q OFF && ok decode_off_header || fail decode_off_header
check decode_level2 "$SRS" -f decode "$T/c.srz" --level 2 -o "$T/l2.srm"
"$SRS" info "$T/l2.srm" --json | grep -q '"levels":2' && ok decode_level2_levels || fail "decode_level2_levels: $("$SRS" info "$T/l2.srm" --json | head -c 100)"
check decode_f32 "$SRS" -f decode "$T/c.srz" --f32 -o "$T/f.srm"
[ "$(wc -c < "$T/f.srm")" -lt "$(wc -c < "$T/c.dec.srm")" ] && ok decode_f32_smaller || fail decode_f32_smaller

# a .srw is coded as it is
if "$SRS" forward "$T/c.srm" -o "$T/c.srw" 2>/dev/null; then
    check encode_srw "$SRS" -f -q encode "$T/c.srw" -o "$T/w.srz"
    check decode_srw "$SRS" -f decode "$T/w.srz" -o "$T/w.srm"
    p=$(psnr "$T/c.srm" "$T/w.srm")
    ge "$p" 100 && ok "srw_psnr ($p dB)" || fail "srw_psnr: $p"
else
    skip "encode_srw: no forward command"
fi

# wrong and damaged inputs: clear messages, no crash
# the optimized scheme of the forward transform
check encode_optimized "$SRS" -f -q encode "$T/o.srm" --scheme optimized -o "$T/opt.srz"
check decode_optimized "$SRS" -f decode "$T/opt.srz" -o "$T/opt.srm"
p=$(psnr "$T/o.srm" "$T/opt.srm")
ge "$p" 100 && ok "optimized_psnr ($p dB)" || fail "optimized_psnr: $p"
check_fails scheme_unknown "classical or optimized" "$SRS" -f encode "$T/c.srm" --scheme nope -o "$T/x.srz"
check_fails decode_a_srm "not a .srz" "$SRS" -f decode "$T/c.srm" -o "$T/x.srm"
check_fails encode_a_srz "srz stream: run .srstream decode." "$SRS" -f encode "$T/c.srz" -o "$T/x.srz"
check_fails decode_empty "empty" sh -c "'$SRS' -f decode - -o '$T/x.srm' < /dev/null"
check_fails decode_in_header "ends inside" sh -c "head -c 50 '$T/c.srz' | '$SRS' -f decode - -o '$T/x.srm'"
check_fails decode_in_base "ends inside the base" sh -c "head -c 60 '$T/c.srz' | '$SRS' -f decode - -o '$T/x.srm'"
cp "$T/c.srz" "$T/d.srz"; printf 'X' | dd of="$T/d.srz" bs=1 seek=20 conv=notrunc 2>/dev/null
check_fails decode_damaged_header "checksum" "$SRS" -f decode "$T/d.srz" -o "$T/x.srm"
cp "$T/c.srz" "$T/d.srz"; printf 'XYZ' | dd of="$T/d.srz" bs=1 seek=$((len - 100)) conv=notrunc 2>/dev/null
check_fails decode_damaged_stream "damaged" "$SRS" -f decode "$T/d.srz" -o "$T/x.srm"
check decode_damaged_prefix "$SRS" -f -q decode "$T/d.srz" --bytes $((len - 1)) -o "$T/x.srm"
sed 's/\r$//' "$T/c.srz" > "$T/t.srz"
check_fails decode_text_mode "text-mode" "$SRS" -f decode "$T/t.srz" -o "$T/x.srm"
head -c 5000 /dev/urandom > "$T/g.srz"
check_fails decode_garbage "srz" "$SRS" -f decode "$T/g.srz" -o "$T/x.srm"
check_fails decode_no_format "format" "$SRS" -f decode "$T/c.srz" -o "$T/x.xyz"
check_fails decode_binary_obj "PLY only" "$SRS" -f decode "$T/c.srz" --binary -o "$T/x.obj"

# an unreadable input is named before an existing output is refused
: > "$T/exists.srz"; : > "$T/exists.srm"
check_fails encode_missing_input_first "cannot open" "$SRS" encode "$T/none.srm" -o "$T/exists.srz"
check_fails decode_missing_input_first "cannot open" "$SRS" decode "$T/none.srz" -o "$T/exists.srm"
check_fails encode_stdin_damaged "<stdin>" sh -c "head -c 500 '$T/c.srm' | '$SRS' -f encode - -o '$T/x.srz'"
# decoding to a text mesh from stdin, the format from the output name
"$SRS" -f -q decode - -o "$T/x.off" < "$T/c.srz" 2>"$T/err" && head -c 3 "$T/x.off" | grep -q OFF \
    && ok decode_stdin_off || fail "decode_stdin_off: $(head -c 300 "$T/err")"

# real meshes made elsewhere (open and closed)
D=$(data_dir)
if [ -n "$D" ]; then
    for f in bunny-disk3.obj bunny-octa6.off; do
        "$SRS" -f -q import "$D/$f" -o "$T/r.srm" 2>/dev/null || { fail "import $f"; continue; }
        check "encode_$f" "$SRS" -f -q encode "$T/r.srm" -o "$T/r.srz"
        check "decode_$f" "$SRS" -f -q decode "$T/r.srz" -o "$T/r.dec.srm"
        p=$(psnr "$T/r.srm" "$T/r.dec.srm")
        ge "$p" 100 && ok "psnr_$f ($p dB)" || fail "psnr_$f: $p"
        check "decode_half_$f" "$SRS" -f -q decode "$T/r.srz" --bytes $(( $(wc -c < "$T/r.srz") / 3 )) -o "$T/r.h.srm"
        q=$(psnr "$T/r.srm" "$T/r.h.srm")
        ge "$p" "$q" && ge "$q" 40 && ok "psnr_prefix_$f ($q dB)" || fail "psnr_prefix_$f: $q vs $p"
    done
else
    skip "real meshes: no ../shared/data"
fi

# --scheme auto judges by the coded result only up to 262,144 vertices
# (BASECODE.md §4.2, size limit): at 262,146 it is the classical stream,
# byte for byte, within a budget; at 65,538 it measures candidates
"$SRS" gen --levels 8 -o "$T/big.srm" 2>/dev/null || fail "gen levels 8"
"$SRS" -f -q encode "$T/big.srm" --rate 2 -o "$T/big-auto.srz" --json > "$T/big.json" 2>/dev/null || fail "encode auto 262146"
"$SRS" -f -q encode "$T/big.srm" --rate 2 --scheme classical -o "$T/big-cl.srz" 2>/dev/null || fail "encode classical 262146"
cmp -s "$T/big-auto.srz" "$T/big-cl.srz" && grep -q '"scheme": "classical"' "$T/big.json" &&
    ok "auto_above_limit_is_classical" || fail "auto_above_limit_is_classical: $(cat "$T/big.json")"
"$SRS" gen --levels 7 -o "$T/mid.srm" 2>/dev/null || fail "gen levels 7"
"$SRS" -f -q --progress encode "$T/mid.srm" --rate 2 -o "$T/mid.srz" 2>"$T/mid.err" || fail "encode auto 65538"
grep -q 'candidates' "$T/mid.err" && ok "auto_below_limit_measures_candidates" ||
    fail "auto_below_limit_measures_candidates: $(tail -c 300 "$T/mid.err")"
rm -f "$T/big.srm" "$T/big-auto.srz" "$T/big-cl.srz" "$T/mid.srm" "$T/mid.srz"

summary
