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
run_cpu "export --order shuffled --binary, default --mem 256M" "$SRS" -f export --order shuffled --seed 1 --binary "$W/m.srm" -o "$W/s.ply"
run_cpu "export --order shuffled --binary --mem 64M           " "$SRS" -f export --order shuffled --seed 1 --binary --mem 64M "$W/m.srm" -o "$W/s64.ply"
cmp -s "$W/s.ply" "$W/s64.ply" && echo "  same bytes" || echo "  BYTES DIFFER"
run_cpu "import of the shuffled binary PLY (--mem 2G)         " "$SRS" -f import --mem 2G "$W/s.ply" -o "$W/i.srm"
rm -f "$W/s64.ply" "$W/m.srm"
run_cpu "export --order canonical --binary --mem 64M          " "$SRS" -f export --binary --mem 64M "$W/i.srm" -o "$W/c.ply"
run_cpu "export --order original --binary, default --mem 256M " "$SRS" -f export --order original --binary "$W/i.srm" -o "$W/o.ply"
run_cpu "export --order original --binary --mem 64M           " "$SRS" -f export --order original --binary --mem 64M "$W/i.srm" -o "$W/o64.ply"
run_cpu "export --order original --binary --mem 16M           " "$SRS" -f export --order original --binary --mem 16M "$W/i.srm" -o "$W/o16.ply"
cmp -s "$W/o.ply" "$W/o64.ply" && cmp -s "$W/o.ply" "$W/o16.ply" && echo "  same bytes" || echo "  BYTES DIFFER"
echo "  temporary disk beyond the budget: 28 bytes per vertex (rank + position) = $(awk -v n=$V 'BEGIN{printf "%.0f", 28*n/1048576}') MiB, 16 per face when shuffled"
