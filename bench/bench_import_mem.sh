# bench_import_mem.sh -- import within --mem (issue 14, item 1): a shuffled
# 4.2 M-vertex mesh as binary PLY and as OBJ, imported in memory (--mem 2G)
# and out of core (--mem 64M) on the same input in the same run (import is single-threaded). Wall
# time is I/O-bound and noisy on a shared machine: CPU time (user + system)
# is printed too, and the rates are of CPU time.
. bench/common.sh
echo "== import: in memory and out of core (--mem 64M), shuffled input"
machine
# octahedron, 10 levels: 4,194,306 vertices, 8,388,608 triangles
"$SRS" -f gen --base octahedron --levels 10 -o "$W/m.srm" 2>/dev/null || { echo "  gen failed"; exit 0; }
V=4194306
"$SRS" -f export --order shuffled --seed 1 --binary "$W/m.srm" -o "$W/s.ply" 2>/dev/null || { echo "  export failed"; exit 0; }
"$SRS" -f export --order shuffled --seed 1 "$W/m.srm" -o "$W/s.obj" 2>/dev/null || { echo "  export failed"; exit 0; }
rm -f "$W/m.srm"
# targets (issue 14): out of core within 1.5x the in-memory CPU time, and
# at least 2 M (PLY) / 1 M (OBJ) vertices per CPU second out of core
for f in ply obj; do
    run_cpu "import $f, in memory (--mem 2G)" "$SRS" -f import --mem 2G "$W/s.$f" -o "$W/ram.srm" && ram=$(cpu) || ram=0
    run_cpu "import $f, out of core (--mem 64M)" "$SRS" -f import --mem 64M "$W/s.$f" -o "$W/ooc.srm" && ooc=$(cpu) || ooc=0
    cmp -s "$W/ram.srm" "$W/ooc.srm" && echo "  same bytes" || echo "  BYTES DIFFER"
    want=2; [ $f = obj ] && want=1
    awk -v r="$ram" -v o="$ooc" -v v=$V -v w=$want -v f=$f 'BEGIN {
        if (r <= 0 || o <= 0) exit
        printf "  %s: out of core / in memory = %.2fx CPU (target <= 1.5x: %s); out of core %.2f M vertices/s (target >= %d: %s)\n",
            f, o / r, (o <= 1.5 * r) ? "met" : "NOT met", v / o / 1e6, w, (v / o / 1e6 >= w) ? "met" : "NOT met" }'
    rm -f "$W/ram.srm" "$W/ooc.srm"
done
echo "  input: binary PLY $(wc -c <"$W/s.ply") bytes, OBJ $(wc -c <"$W/s.obj") bytes"
rm -f "$W/s.ply" "$W/s.obj"
