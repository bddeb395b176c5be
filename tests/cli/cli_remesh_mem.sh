# cli_remesh_mem.sh -- `srstream remesh --mem`: the remesh holds its input in
# memory, so a budget under its need is refused at the start, naming the
# size needed, with nothing written; at that size it runs, within it, and
# writes the same bytes as with the default budget. Run by
# tools/run-tests.sh with $SRS = the srstream binary.
. "$(dirname "$0")/clitest.sh"

# an input of 20,480 faces: a displaced icosahedron exported as OBJ
check remesh_mem_gen "$SRS" gen --base icosahedron --levels 5 --amplitude 0.02 -o "$T/g.srm"
check remesh_mem_export "$SRS" export "$T/g.srm" -o "$T/g.obj"
check remesh_mem_default "$SRS" remesh "$T/g.obj" -o "$T/d.srm" --levels 2 --base-faces 320 --no-measure

check_fails remesh_mem_refused "needs about [0-9]* MiB" \
    "$SRS" remesh "$T/g.obj" -o "$T/r.srm" --levels 2 --base-faces 320 --no-measure --mem 2M
[ -e "$T/r.srm" ] && fail "remesh_mem_nothing_written: $T/r.srm exists" || ok remesh_mem_nothing_written
ls "$T" | grep -q 'r\.srm\.tmp' && fail "remesh_mem_no_temporary: $(ls "$T")" || ok remesh_mem_no_temporary
grep -q "20480 faces" "$T/err" && grep -q "budget of 2 MiB" "$T/err" && ok remesh_mem_message \
    || fail "remesh_mem_message: $(cat "$T/err")"
need=$(sed -n 's/.*--mem \([0-9]*\)M or more.*/\1/p' "$T/err")
[ -n "$need" ] && [ "$need" -gt 2 ] && ok "remesh_mem_need ($need MiB)" || fail "remesh_mem_need: '$need'"

# one MiB under the stated size is refused too; the size itself is not
check_fails remesh_mem_just_under "needs about $need MiB" \
    "$SRS" remesh "$T/g.obj" -o "$T/r.srm" --levels 2 --base-faces 320 --no-measure --mem $((need - 1))M
# the estimate is an upper bound of the peak (floor 0: the whole process)
floor=0
check_peak "remesh_mem_within --mem ${need}M" "$need" 0 \
    "$SRS" remesh "$T/g.obj" -o "$T/m.srm" --levels 2 --base-faces 320 --no-measure --mem "${need}M"
cmp -s "$T/d.srm" "$T/m.srm" && ok remesh_mem_same_bytes || fail "remesh_mem_same_bytes: --mem changed the output"

# a usage error, not a refusal
check_fails remesh_mem_usage "--mem needs a size" "$SRS" remesh "$T/g.obj" -o "$T/u.srm" --levels 2 --mem lots
summary
