# bench_export_order.sh -- export in the original and the shuffled vertex
# order within --mem (issue 14, item 2) beside the default budget, where the
# reordering of a 4.2 M-vertex mesh fits in RAM, on the same input in the
# same run; also the in-memory import of the shuffled mesh that makes the
# original-order input. Wall time is I/O-bound and noisy on a shared
# machine: CPU time (user + system) is printed too.
. bench/common.sh
echo "== export: original and shuffled orders within --mem"
machine
# octahedron, 10 levels: 4,194,306 vertices, 8,388,608 triangles
"$SRS" -f gen --base octahedron --levels 10 -o "$W/m.srm" 2>/dev/null || { echo "  gen failed"; exit 0; }
V=4194306
cpu() { awk '{printf "%.2f", $3 + $4}' "$W/time2"; }
run() {  # LABEL CMD...: wall, CPU, peak RSS
    label=$1; shift
    /usr/bin/time -f '%e %M %U %S' -o "$W/time2" "$@" >/dev/null 2>"$W/stderr" || {
        echo "  $label: FAILED: $(tail -n 3 "$W/stderr")"; return 1; }
    echo "  $label: $(awk '{print $1}' "$W/time2") s wall, $(cpu) s CPU ($(rate $V "$(cpu)") M vertices/s of CPU), peak RSS $(awk '{printf "%.1f", $2/1024}' "$W/time2") MiB"
}
run "export --order shuffled --binary, default --mem 256M" "$SRS" -f export --order shuffled --seed 1 --binary "$W/m.srm" -o "$W/s.ply"
run "export --order shuffled --binary --mem 64M           " "$SRS" -f export --order shuffled --seed 1 --binary --mem 64M "$W/m.srm" -o "$W/s64.ply"
cmp -s "$W/s.ply" "$W/s64.ply" && echo "  same bytes" || echo "  BYTES DIFFER"
run "import of the shuffled binary PLY (in memory)        " "$SRS" -f import "$W/s.ply" -o "$W/i.srm"
rm -f "$W/s64.ply" "$W/m.srm"
run "export --order canonical --binary --mem 64M          " "$SRS" -f export --binary --mem 64M "$W/i.srm" -o "$W/c.ply"
run "export --order original --binary, default --mem 256M " "$SRS" -f export --order original --binary "$W/i.srm" -o "$W/o.ply"
run "export --order original --binary --mem 64M           " "$SRS" -f export --order original --binary --mem 64M "$W/i.srm" -o "$W/o64.ply"
run "export --order original --binary --mem 16M           " "$SRS" -f export --order original --binary --mem 16M "$W/i.srm" -o "$W/o16.ply"
cmp -s "$W/o.ply" "$W/o64.ply" && cmp -s "$W/o.ply" "$W/o16.ply" && echo "  same bytes" || echo "  BYTES DIFFER"
echo "  temporary disk beyond the budget: 28 bytes per vertex (rank + position) = $(awk -v n=$V 'BEGIN{printf "%.0f", 28*n/1048576}') MiB, 16 per face when shuffled"
