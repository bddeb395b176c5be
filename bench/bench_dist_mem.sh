# bench_dist_mem.sh -- dist within --mem (issue 14, item 3): two 2.1 M-triangle
# .srm measured with everything in RAM and at budgets of a third and a
# twelfth of that, same input, same run; the JSON must not change. CPU time
# (user + system) beside wall time: the machine is shared.
. bench/common.sh
echo "== dist: within --mem"
machine
"$SRS" -f gen --base octahedron --levels 9 --f32 -o "$W/a.srm" 2>/dev/null || { echo "  gen failed"; exit 0; }
"$SRS" -f gen --base octahedron --levels 9 --seed 2 --f32 -o "$W/b.srm" 2>/dev/null || { echo "  gen failed"; exit 0; }
for mem in 256M 64M 16M; do
    /usr/bin/time -f '%e %M %U %S' -o "$W/time2" "$SRS" dist -T 1 --samples 2M --json --mem $mem "$W/a.srm" "$W/b.srm" \
        >"$W/d$mem.json" 2>"$W/stderr" || { echo "  --mem $mem: FAILED: $(tail -n 3 "$W/stderr")"; continue; }
    echo "  dist -T 1 --samples 2M --mem $mem: $(awk '{printf "%s s wall, %.2f s CPU, peak RSS %.1f MiB", $1, $3 + $4, $2 / 1024}' "$W/time2")"
done
cmp -s "$W/d256M.json" "$W/d64M.json" && cmp -s "$W/d256M.json" "$W/d16M.json" && echo "  same JSON" || echo "  JSON DIFFERS"
