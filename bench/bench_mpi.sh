# bench_mpi.sh -- analyze on 1 and 2 MPI processes (issue 7, docs/guide/MPI.md):
# time and per-process peak RSS on the 134 M-triangle octahedron, and that
# the JSON (minus its run line) is the same for P = 1 and 2. Needs
# build-mpi/srstream (make mpi) and mpirun; skipped otherwise.
. bench/common.sh
echo "== analyze on MPI processes"
MPISRS="$PWD/build-mpi/srstream"
if [ ! -x "$MPISRS" ] || ! command -v mpirun >/dev/null 2>&1; then
    echo "  skipped: no build-mpi/srstream (make mpi) or no mpirun"; exit 0
fi
machine
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
export OMPI_MCA_btl=self,vader OMPI_MCA_pml=ob1
LEVELS=${MPI_BENCH_LEVELS:-12}
"$SRS" -f gen --base octahedron --levels "$LEVELS" --f32 -o "$W/big.srm" 2>/dev/null
tri=$(awk -v l="$LEVELS" 'BEGIN { printf "%.0f", 8 * 4 ^ l }')
for P in 1 2; do
    if measure "analyze P$P" nice -n 5 mpirun --oversubscribe -n $P "$MPISRS" -v analyze --json \
        --mem 256M "$W/big.srm"; then
        grep -v '"run":' "$W/stdout" > "$W/an$P.json"
        echo "  analyze $tri triangles --mem 256M on $P process(es): $SECS s (largest process $RSS_MB MiB)"
        sed -n 's/^srstream analyze: process \([0-9]*\) of \([0-9]*\): peak RSS \(.*\)$/    process \1 of \2: peak RSS \3/p' "$W/stderr"
    fi
done
if [ -f "$W/an1.json" ] && [ -f "$W/an2.json" ]; then
    cmp -s "$W/an1.json" "$W/an2.json" && echo "  results of P = 1 and P = 2: identical" ||
        echo "  results of P = 1 and P = 2: DIFFERENT"
fi
rm -f "$W/big.srm"
