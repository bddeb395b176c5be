# cli_mpi.sh -- the MPI build (`make mpi`, docs/guide/MPI.md): analyze, forward and
# inverse under `mpirun -n 1|2|3` on localhost give the bytes of the
# single-process run ($SRS), on closed and open meshes, both schemes, with a
# mesh of fewer faces than processes; the halo rule is checked by poisoning
# (SRS_RANKS_POISON=1: NaN in every entry a process neither owns nor receives).
# Run by tools/run-tests.sh; skips when build-mpi/srstream or mpirun is absent.
. "$(dirname "$0")/clitest.sh"
top=$(cd "$(dirname "$0")/../.." && pwd)
MPISRS=${SRS_MPI:-$top/build-mpi/srstream}

if [ ! -x "$MPISRS" ] || ! command -v mpirun >/dev/null 2>&1; then
    skip "mpi: no build-mpi/srstream or no mpirun (make mpi)"
    summary; exit $?
fi
case "${SRS_BUILD:-}" in
    *-san) skip "mpi: run once, with the plain build"; summary; exit $? ;;
esac

# OpenMPI refuses root without these; shared memory only, no network
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
export OMPI_MCA_btl=self,vader OMPI_MCA_pml=ob1 OMPI_MCA_rmaps_base_oversubscribe=1
# run P ARGS...: the MPI binary on P processes (poisoned halos), 60 s at most
run() {
    p=$1; shift
    timeout 60 mpirun --oversubscribe -n "$p" -x SRS_RANKS_POISON=${POISON:-1} "$MPISRS" "$@"
}
# the JSON without its "run" line (time, RSS, process count)
strip_run() { grep -v '"run":' "$1"; }

"$SRS" gen --base icosahedron --levels 4 -o "$T/ico.srm" 2>/dev/null || fail "gen icosahedron"
"$SRS" gen --base disk --levels 4 -o "$T/disk.srm" 2>/dev/null || fail "gen disk"
"$SRS" gen --base tetrahedron --levels 4 --f32 -o "$T/tet.srm" 2>/dev/null || fail "gen tetrahedron"

for m in ico disk tet; do
    "$SRS" analyze --json "$T/$m.srm" > "$T/$m.an.json" 2>/dev/null || fail "analyze $m (one process)"
    for s in classical optimized; do
        "$SRS" -f forward --scheme $s "$T/$m.srm" -o "$T/$m.$s.srw" 2>/dev/null || fail "forward $m $s"
        "$SRS" -f inverse "$T/$m.$s.srw" -o "$T/$m.$s.srm" 2>/dev/null || fail "inverse $m $s"
    done
    plist="1 2 3"
    [ $m = tet ] && plist="3 5" # 4 faces: tiny and empty ranges
    for p in $plist; do
        if run $p analyze --json "$T/$m.srm" > "$T/o.json" 2>"$T/err" &&
            strip_run "$T/$m.an.json" > "$T/a" && strip_run "$T/o.json" > "$T/b" && cmp -s "$T/a" "$T/b"; then
            ok "analyze_${m}_P$p"
        else
            fail "analyze_${m}_P$p: $(diff "$T/a" "$T/b" | head -4) $(head -c 300 "$T/err")"
        fi
        for s in classical optimized; do
            if run $p -f forward --scheme $s "$T/$m.srm" -o "$T/o.srw" 2>"$T/err" && cmp -s "$T/$m.$s.srw" "$T/o.srw"; then
                ok "forward_${m}_${s}_P$p"
            else
                fail "forward_${m}_${s}_P$p: $(head -c 300 "$T/err")"
            fi
            if run $p -f inverse "$T/$m.$s.srw" -o "$T/o.srm" 2>"$T/err" && cmp -s "$T/$m.$s.srm" "$T/o.srm"; then
                ok "inverse_${m}_${s}_P$p"
            else
                fail "inverse_${m}_${s}_P$p: $(head -c 300 "$T/err")"
            fi
        done
    done
done

# the smallest hierarchies: M^0 alone, one level (faces owning no vertex)
for l in 0 1; do
    "$SRS" gen --levels $l -o "$T/l$l.srm" 2>/dev/null || fail "gen levels $l"
    "$SRS" analyze --json "$T/l$l.srm" > "$T/a.json" 2>/dev/null && strip_run "$T/a.json" > "$T/a" || fail "analyze levels $l"
    run 3 analyze --json "$T/l$l.srm" > "$T/o.json" 2>"$T/err" && strip_run "$T/o.json" > "$T/b" &&
        cmp -s "$T/a" "$T/b" && ok "analyze_levels${l}_P3" || fail "analyze_levels${l}_P3: $(head -c 300 "$T/err")"
    "$SRS" -f forward --scheme optimized "$T/l$l.srm" -o "$T/a.srw" 2>/dev/null || fail "forward levels $l"
    run 3 -f forward --scheme optimized "$T/l$l.srm" -o "$T/o.srw" 2>"$T/err" && cmp -s "$T/a.srw" "$T/o.srw" &&
        ok "forward_levels${l}_P3" || fail "forward_levels${l}_P3: $(head -c 300 "$T/err")"
    "$SRS" -f inverse "$T/a.srw" -o "$T/a.srm" 2>/dev/null || fail "inverse levels $l"
    run 3 -f inverse "$T/a.srw" -o "$T/o.srm" 2>"$T/err" && cmp -s "$T/a.srm" "$T/o.srm" &&
        ok "inverse_levels${l}_P3" || fail "inverse_levels${l}_P3: $(head -c 300 "$T/err")"
done

# without poisoning, with two threads per process; stdout refused
POISON=0 run 2 -f forward -T 2 --scheme optimized "$T/disk.srm" -o "$T/o.srw" 2>"$T/err" &&
    cmp -s "$T/disk.optimized.srw" "$T/o.srw" && ok "forward_threads_P2" ||
    fail "forward_threads_P2: $(head -c 300 "$T/err")"
# compressed blocks; rank 0 writing alone (the fallback for sequential sinks)
"$SRS" -f forward --zstd --scheme optimized "$T/ico.srm" -o "$T/z.srw" 2>/dev/null || fail "forward zstd"
run 3 -f forward --zstd --scheme optimized "$T/ico.srm" -o "$T/o.srw" 2>"$T/err" && cmp -s "$T/z.srw" "$T/o.srw" &&
    ok "forward_zstd_P3" || fail "forward_zstd_P3: $(head -c 300 "$T/err")"
"$SRS" -f inverse --zstd "$T/z.srw" -o "$T/z.srm" 2>/dev/null || fail "inverse zstd"
run 2 -f inverse --zstd "$T/z.srw" -o "$T/o.srm" 2>"$T/err" && cmp -s "$T/z.srm" "$T/o.srm" &&
    ok "inverse_zstd_P2" || fail "inverse_zstd_P2: $(head -c 300 "$T/err")"
for c in forward inverse; do
    src="$T/disk.srm"; ref="$T/disk.optimized.srw"; opt="--scheme optimized"
    [ $c = inverse ] && src="$T/disk.optimized.srw" && ref="$T/disk.optimized.srm" && opt=""
    timeout 60 mpirun --oversubscribe -n 3 -x SRS_RANKS_FUNNEL=1 "$MPISRS" -f $c $opt "$src" -o "$T/o.out" 2>"$T/err" &&
        cmp -s "$ref" "$T/o.out" && ok "${c}_funnel_P3" || fail "${c}_funnel_P3: $(head -c 300 "$T/err")"
done
check_fails "stdout_refused" "must be a file" run 2 forward "$T/disk.srm" -o -
POISON=0 run 3 analyze -T 2 --json "$T/disk.srm" > "$T/o.json" 2>"$T/err" &&
    strip_run "$T/disk.an.json" > "$T/a" && strip_run "$T/o.json" > "$T/b" && cmp -s "$T/a" "$T/b" &&
    ok "analyze_threads_P3" || fail "analyze_threads_P3: $(head -c 300 "$T/err")"

# per-process peak RSS under -v
run 2 -v analyze "$T/ico.srm" > /dev/null 2>"$T/err" && grep -q "process 1 of 2: peak RSS" "$T/err" &&
    ok "rss_per_process" || fail "rss_per_process: $(head -c 300 "$T/err")"

# failures: agreed by every process (no hang), clear messages
check_fails "missing_input" "nope.srm" run 2 forward "$T/nope.srm" -o "$T/x.srw"
check_fails "stdin_refused" "not stdin" sh -c "run() { :; }; cat '$T/ico.srm' | timeout 60 mpirun --oversubscribe -n 2 '$MPISRS' forward - -o '$T/x.srw'"
check_fails "other_command_refused" "only analyze" run 2 info "$T/ico.srm"
check_fails "wrong_kind" "" run 3 inverse "$T/ico.srm" -o "$T/x.srm"
# a damaged block that only the last process reads: every process stops, rank 0 names it
"$SRS" gen --base icosahedron --levels 4 --faces-per-block 1 -o "$T/fb.srm" 2>/dev/null || fail "gen blocks"
sz=$(wc -c < "$T/fb.srm")
printf '\377\377\377\377' | dd of="$T/fb.srm" bs=1 seek=$((sz * 85 / 100)) conv=notrunc 2>/dev/null
check_fails "lone_failure_agreed" "checksum mismatch (process 2)" run 3 forward "$T/fb.srm" -o "$T/x.srw"
[ ! -e "$T/x.srw" ] && [ ! -e "$T/x.srm" ] && ok "no_output_on_failure" || fail "no_output_on_failure"

summary
