# cli_gen.sh -- `srstream gen` from the command line. Run by tools/run-tests.sh
# with $SRS = the srstream binary.
. "$(dirname "$0")/clitest.sh"

check gen_help "$SRS" gen --help
grep -q -- '--refine linear|butterfly' "$T/out" && ok gen_help_text || fail gen_help_text
"$SRS" --help | grep -q '^  gen ' && ok gen_listed || fail "gen_listed: not in srstream --help"

# default mesh; same options -> same bytes; another seed -> other bytes
check gen_default "$SRS" gen -o "$T/a.srm"
check gen_again "$SRS" gen -o "$T/b.srm"
cmp -s "$T/a.srm" "$T/b.srm" && ok gen_deterministic || fail gen_deterministic
check gen_threads "$SRS" gen --threads 3 -o "$T/t.srm"
cmp -s "$T/a.srm" "$T/t.srm" && ok gen_threads_same || fail gen_threads_same
check gen_seed "$SRS" gen --seed 2 -o "$T/c.srm"
cmp -s "$T/a.srm" "$T/c.srm" && fail "gen_seed_differs: same bytes" || ok gen_seed_differs
head -c 8 "$T/a.srm" | grep -q 'SRS' && ok gen_magic || fail "gen_magic: $(head -c 8 "$T/a.srm" | od -c | head -1)"

# stdout: same bytes as a file (through a pipe)
"$SRS" gen -o - | cat > "$T/p.srm" && cmp -s "$T/a.srm" "$T/p.srm" && ok gen_stdout || fail gen_stdout

# sizes: level 6 octahedron f64 holds at least its 16386 vertices x 24 bytes;
# f32 is smaller; zstd is smaller than raw
sz() { wc -c < "$1" | tr -d ' '; }
[ "$(sz "$T/a.srm")" -ge 393264 ] && ok gen_size || fail "gen_size: $(sz "$T/a.srm")"
check gen_f32 "$SRS" gen --f32 -o "$T/f.srm"
[ "$(sz "$T/f.srm")" -lt "$(sz "$T/a.srm")" ] && ok gen_f32_smaller || fail gen_f32_smaller
check gen_zstd "$SRS" gen --zstd=5 --amplitude 0 -o "$T/z.srm"
check gen_flat "$SRS" gen --amplitude 0 -o "$T/n.srm"
[ "$(sz "$T/z.srm")" -lt "$(sz "$T/n.srm")" ] && ok gen_zstd_smaller || fail gen_zstd_smaller

# every base and both refinements
for b in tetrahedron octahedron icosahedron torus disk bipyramid:10 bipyramid10; do
    check "gen_base_$b" "$SRS" gen --base "$b" --levels 3 -o "$T/base.srm"
    rm -f "$T/base.srm"
done
check gen_butterfly "$SRS" gen --refine butterfly --levels 4 -o "$T/bf.srm"
check gen_butterfly_detail "$SRS" gen --refine butterfly --detail --levels 4 -o "$T/bfd.srm"
cmp -s "$T/bf.srm" "$T/bfd.srm" && fail "gen_detail_differs: same bytes" || ok gen_detail_differs

# a base mesh file (an open square pyramid, OFF and OBJ)
printf 'OFF\n5 4 0\n0 0 1\n1 0 0\n0 1 0\n-1 0 0\n0 -1 0\n3 0 1 2\n3 0 2 3\n3 0 3 4\n3 0 4 1\n' > "$T/pyr.off"
printf 'v 0 0 1\nv 1 0 0\nv 0 1 0\nv -1 0 0\nv 0 -1 0\nf 1 2 3\nf 1 3 4\nf 1 4 5\nf 1 5 2\n' > "$T/pyr.obj"
check gen_base_off "$SRS" gen --base "$T/pyr.off" --levels 4 -o "$T/off.srm"
check gen_base_obj "$SRS" gen --base "$T/pyr.obj" --levels 4 -o "$T/obj.srm"
cmp -s "$T/off.srm" "$T/obj.srm" && ok gen_base_formats_agree || fail gen_base_formats_agree
check gen_base_butterfly "$SRS" gen --base "$T/pyr.off" --refine butterfly --levels 3 -o "$T/offb.srm"

# a bad base file is rejected with the element named, nothing left behind
printf 'OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n3 0 1 2\n3 1 2 3\n' > "$T/flip.off"
check_fails gen_base_flipped "edge" "$SRS" gen --base "$T/flip.off" -o "$T/x.srm"
[ ! -e "$T/x.srm" ] && ok gen_no_partial_file || fail gen_no_partial_file
check_fails gen_base_missing "cannot open" "$SRS" gen --base "$T/none.off" -o "$T/x.srm"

# refusals and usage errors (exit 2 for usage)
check_fails gen_exists "exists" "$SRS" gen -o "$T/a.srm"
check gen_force "$SRS" -f gen --seed 9 -o "$T/a.srm"
cmp -s "$T/a.srm" "$T/b.srm" && fail "gen_force_overwrote: unchanged" || ok gen_force_overwrote
check_fails gen_unknown_base "unknown base" "$SRS" gen --base dodecahedron -o "$T/x.srm"
check_fails gen_no_output "no output" "$SRS" gen
check_fails gen_bad_levels "levels" "$SRS" gen --levels many -o "$T/x.srm"
check_fails gen_too_many_levels "from 0 to 16" "$SRS" gen --levels 20 -o "$T/x.srm"
check_fails gen_bad_refine "refine" "$SRS" gen --refine cubic -o "$T/x.srm"
check_fails gen_bad_amplitude "amplitude" "$SRS" gen --amplitude 2 -o "$T/x.srm"
check_fails gen_detail_linear "butterfly" "$SRS" gen --detail -o "$T/x.srm"
check_fails gen_unknown_option "unknown option" "$SRS" gen --colour -o "$T/x.srm"
"$SRS" gen --levels x -o "$T/x.srm" 2>/dev/null; [ $? -eq 2 ] && ok gen_usage_exit_2 || fail gen_usage_exit_2

# binary output to a terminal is refused (needs script(1) to fake a tty)
if command -v script >/dev/null 2>&1; then
    script -qec "$SRS gen -o -" /dev/null > "$T/tty.txt" 2>&1
    grep -q "terminal" "$T/tty.txt" && ok gen_refuses_tty || fail "gen_refuses_tty: $(head -c 200 "$T/tty.txt")"
else
    skip "gen_refuses_tty: script(1) not installed"
fi

summary
