# cli_transform.sh -- `srstream forward / inverse / dump` from the command line:
# determinism over threads, inputs (compressed, stdin, pipe), outputs (stdout),
# wrong kinds, damaged files. Run by tools/run-tests.sh with $SRS = the binary.
. "$(dirname "$0")/clitest.sh"

for c in forward inverse dump; do
    check "${c}_help" "$SRS" $c --help
    "$SRS" --help | grep -q "^  $c " && ok "${c}_listed" || fail "${c}_listed: not in srstream --help"
done

"$SRS" gen --base disk --levels 5 -o "$T/a.srm" 2>/dev/null || fail "gen"
"$SRS" gen --base disk --levels 5 --zstd -o "$T/az.srm" 2>/dev/null || fail "gen zstd"
cmp -s "$T/a.srm" "$T/az.srm" && fail "zstd input is not compressed"

check forward "$SRS" forward "$T/a.srm" -o "$T/a.srw"
check inverse "$SRS" inverse "$T/a.srw" -o "$T/b.srm"
check inverse_verify "$SRS" info "$T/b.srm" --verify
check forward_again "$SRS" forward "$T/b.srm" -o "$T/b.srw"

# the same bytes whatever the threads, the input's compression, the input path
check forward_T2 "$SRS" forward "$T/a.srm" -T 2 -o "$T/t2.srw"
check "-T 1 == -T 2" cmp "$T/a.srw" "$T/t2.srw"
check forward_T3_mem "$SRS" forward "$T/a.srm" -T 3 --mem 1K -o "$T/t3.srw"
check "spilled == in RAM" cmp "$T/a.srw" "$T/t3.srw"
check forward_zstd_input "$SRS" forward "$T/az.srm" -o "$T/z.srw"
check "compressed input == uncompressed" cmp "$T/a.srw" "$T/z.srw"
check forward_stdin sh -c "'$SRS' forward - -o '$T/s.srw' < '$T/a.srm'"
check "stdin == file" cmp "$T/a.srw" "$T/s.srw"
check forward_pipe sh -c "cat '$T/a.srm' | '$SRS' forward - -o - > '$T/p.srw'"
check "pipe to stdout == file" cmp "$T/a.srw" "$T/p.srw"
check inverse_T2 "$SRS" inverse "$T/a.srw" -T 2 -o "$T/b2.srm"
check "inverse -T 1 == -T 2" cmp "$T/b.srm" "$T/b2.srm"
check inverse_pipe sh -c "cat '$T/a.srw' | '$SRS' inverse - -o - > '$T/bp.srm'"
check "inverse pipe == file" cmp "$T/b.srm" "$T/bp.srm"
check forward_zstd_output "$SRS" forward "$T/a.srm" --zstd=5 -o "$T/az.srw"
check inverse_of_zstd "$SRS" inverse "$T/az.srw" -o "$T/bz.srm"
check "compressed .srw == uncompressed" cmp "$T/b.srm" "$T/bz.srm"
check inverse_f32 "$SRS" inverse "$T/a.srw" --f32 -o "$T/f.srm"
[ "$(wc -c < "$T/f.srm")" -lt "$(wc -c < "$T/b.srm")" ] && ok inverse_f32_smaller || fail inverse_f32_smaller

# dump: header, one row per coefficient, then the base mesh
check dump "$SRS" dump "$T/a.srw" -o "$T/a.csv"
head -1 "$T/a.csv" | grep -q '^level,vertex,dx,dy,dz,c1,c2,c3$' && ok dump_header || fail dump_header
# disk: V0 = 16, F0 = 20, E0 = 35 -> V5 = 16 + 35*31 + 20*465 = 10401
rows=$(grep -c '^[1-5],' "$T/a.csv"); base=$(grep -c '^0,' "$T/a.csv"); faces=$(grep -c '^f,' "$T/a.csv")
[ "$rows" -eq $((10401 - 16)) ] && [ "$base" -eq 16 ] && [ "$faces" -eq 20 ] && ok dump_rows \
    || fail "dump_rows: $rows coefficient rows, $base base rows, $faces faces"
check dump_stdin sh -c "'$SRS' dump - < '$T/a.srw' > '$T/b.csv'"
check "dump stdin == file" cmp "$T/a.csv" "$T/b.csv"

# wrong kinds, damaged files, usage errors: clear message, no output left
check_fails inverse_of_srm "wavelet" "$SRS" inverse "$T/a.srm" -o "$T/x.srm"
[ -e "$T/x.srm" ] && fail "inverse_of_srm left an output" || ok inverse_of_srm_no_output
check_fails forward_of_srw "geometry" "$SRS" forward "$T/a.srw" -o "$T/x.srw"
check_fails dump_of_srm "wavelet" "$SRS" dump "$T/a.srm"
size=$(wc -c < "$T/a.srw")
head -c $((size / 2)) "$T/a.srw" > "$T/trunc.srw"
check_fails inverse_truncated "truncat\|announces" "$SRS" inverse "$T/trunc.srw" -o "$T/x.srm"
head -c $((size - 3)) "$T/a.srw" > "$T/trunc2.srw"
check_fails inverse_truncated_end "truncat\|footer\|format" "$SRS" inverse "$T/trunc2.srw" -o "$T/x.srm"
# flip one byte in the middle of the coefficients
cp "$T/a.srw" "$T/bad.srw"
printf '\377' | dd of="$T/bad.srw" bs=1 seek=$((size / 2)) conv=notrunc 2>/dev/null
check_fails inverse_corrupt "checksum" "$SRS" inverse "$T/bad.srw" -o "$T/x.srm"
[ -e "$T/x.srm" ] && fail "a failed inverse left an output" || ok inverse_corrupt_no_output
check_fails inverse_empty "truncat\|empty\|format" sh -c "'$SRS' inverse - -o '$T/x.srm' < /dev/null"
check_fails no_overwrite "exists" "$SRS" forward "$T/a.srm" -o "$T/a.srw"
check overwrite_f "$SRS" -f forward "$T/a.srm" -o "$T/a.srw"
check_fails no_output "output" "$SRS" forward "$T/a.srm"
"$SRS" forward "$T/a.srm" >/dev/null 2>&1; [ $? -eq 2 ] && ok usage_exit_2 || fail usage_exit_2
check_fails bad_threads "thread" "$SRS" forward "$T/a.srm" -T 0 -o "$T/y.srw"
check_fails bad_mem "size" "$SRS" forward "$T/a.srm" --mem lots -o "$T/y.srw"
check_fails missing_input "cannot open\|no such" "$SRS" forward "$T/none.srm" -o "$T/y.srw"

summary
