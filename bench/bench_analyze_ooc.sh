# bench_analyze_ooc.sh -- analyze out of core against in memory (issue 18,
# item 4): the same mesh analysed with a budget that holds everything
# (--mem 16G) and at --mem 256M and 64M, in the same run, and
# the ratios of their CPU and wall times. LEVELS (default 11: 33,554,432
# triangles, f32) sets the size; 12 is the 134 M-triangle case (about 8 GB
# in memory). The JSON results of every run are compared.
. bench/common.sh
L=${LEVELS:-11}
echo "== analyze: out of core (--mem 256M, 64M) against in memory (--mem 16G), octahedron $L levels f32"
machine
"$SRS" -f gen --base octahedron --levels "$L" --f32 -o "$W/m.srm" 2>/dev/null || { echo "  gen failed"; exit 0; }
V=$(( (1 << (2 * L)) * 4 + 2 ))
# the JSON without its timing and peak-RSS keys
run_ana() {
    /usr/bin/time -f '%e %M %U %S' -o "$W/t.$1" "$SRS" analyze --json --mem "$1" "$W/m.srm" >"$W/raw" 2>"$W/stderr" &&
        sed -E 's/"(seconds|peak_rss_kib)": [0-9.]+//g' "$W/raw" >"$W/j.$1"
}
for m in 16G 256M 64M; do
    run_ana $m || { echo "  analyze --mem $m: FAILED: $(tail -n 3 "$W/stderr")"; exit 0; }
    awk -v m=$m -v v=$V '{printf "  analyze --mem %s: %.2f s wall, %.2f s CPU (%.2f M vertices/s of CPU), peak RSS %.1f MiB\n", m, $1, $3 + $4, v / ($3 + $4) / 1e6, $2 / 1024}' "$W/t.$m"
done
for m in 256M 64M; do
    cmp -s "$W/j.16G" "$W/j.$m" && s="same results" || s="RESULTS DIFFER"
    paste "$W/t.$m" "$W/t.16G" | awk -v m=$m -v s="$s" '{printf "  --mem %s / in memory: %.2fx wall, %.2fx CPU; %s\n", m, $1 / $5, ($3 + $4) / ($7 + $8), s}'
done
