# cli_import.sh -- import/export/info from the command line: round trips,
# pipes, and bad inputs (clear message, non-zero exit, no partial output).
. "$(dirname "$0")/clitest.sh"

$SRS gen --base icosahedron --levels 3 -o "$T/ico.srm" 2>/dev/null || fail "gen"
check "export obj" $SRS export "$T/ico.srm" -o "$T/ico.obj"
check "import obj" $SRS import "$T/ico.obj" -o "$T/ico2.srm"
check "export ply from stdin to stdout" sh -c "cat '$T/ico2.srm' | $SRS export - --format ply --binary -o - > '$T/ico.ply'"
check "import ply from stdin" sh -c "$SRS import - --format ply -o '$T/ico3.srm' < '$T/ico.ply'"
check "import to stdout" sh -c "$SRS import '$T/ico.obj' -o - > '$T/ico4.srm'"
check "stdout import == file import" cmp "$T/ico2.srm" "$T/ico4.srm"
$SRS export "$T/ico2.srm" --order original -o "$T/back.obj" 2>/dev/null
check "original order export == input (OBJ text)" sh -c "grep '^v ' '$T/ico.obj' > '$T/a'; grep '^v ' '$T/back.obj' > '$T/b'; cmp '$T/a' '$T/b'"
check "info --verify" $SRS info "$T/ico2.srm" --verify
check "info --json" sh -c "$SRS info '$T/ico2.srm' --json | grep -q '\"levels\":3'"
check "export --level 1" sh -c "$SRS export '$T/ico2.srm' --level 1 -o '$T/l1.off' && head -2 '$T/l1.off' | grep -q '^42 80 0'"

# refusing to overwrite, then -f
check_fails "no overwrite without -f" "exists" $SRS import "$T/ico.obj" -o "$T/ico2.srm"
check "overwrite with -f" $SRS -f import "$T/ico.obj" -o "$T/ico2.srm"

# bad inputs: message, exit 1, no output file left behind
bad() {  # name pattern content [ext]
    printf "$3" > "$T/bad.${4:-obj}"
    rm -f "$T/out.srm"
    check_fails "$1" "$2" $SRS import "$T/bad.${4:-obj}" -o "$T/out.srm"
    if [ -e "$T/out.srm" ] || ls "$T"/out.srm.tmp-* >/dev/null 2>&1; then fail "$1: left a partial output"; fi
}
bad "empty input" "empty\|no faces\|no vertices" ""
bad "obj garbage line" "line 2" "v 0 0 0\nfoo bar\n"
bad "obj index out of range" "out of range" "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n"
bad "obj polygon" "polygon\|triangle" "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3 4\n"
bad "obj missing coordinate" "line 1" "v 0 0\n"
bad "off counts lie" "OFF\|count\|vertices" "OFF\n10 10 0\n0 0 0\n" off
bad "ply huge count" "PLY\|count\|truncated\|limit" "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n" ply
bad "not semi-regular" "subdivision" "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 3 1 4\n"
bad "non-manifold edge" "edge" "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nv 1 1 1\nf 1 2 3\nf 2 1 4\nf 1 2 5\n"
bad "flipped face" "orientation\|direction" "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 1 3 4\n"

# truncated and damaged containers
size=$(wc -c < "$T/ico2.srm")
for cut in 0 8 40 200 1000 $((size / 2)) $((size - 40)) $((size - 1)); do
    head -c "$cut" "$T/ico2.srm" > "$T/cut.srm"
    check_fails "truncated at $cut of $size" "truncat\|short\|magic\|empty\|format\|announces" $SRS info "$T/cut.srm"
done
cp "$T/ico2.srm" "$T/flip.srm"
printf '\377' | dd of="$T/flip.srm" bs=1 seek=$((size / 2)) conv=notrunc 2>/dev/null
check_fails "flipped byte found by --verify" "checksum\|format" $SRS info --verify "$T/flip.srm"
sed 's/$/\r/' "$T/ico2.srm" > "$T/crlf.srm" 2>/dev/null
check_fails "text-mode damage" "text\|magic" $SRS info "$T/crlf.srm"
check_fails "mesh text given to info" "OBJ mesh, not a container: run .srstream import." $SRS info "$T/ico.obj"
check_fails "missing file" "No such file\|cannot open" $SRS info "$T/nope.srm"
check_fails "unknown option" "unknown option" $SRS import --frobnicate "$T/ico.obj"
summary
