# cli_guidance.sh -- messages that say what to run next: an input of the
# wrong kind, an output name that promises another format, a forgotten -o,
# and what import leaves out of a mesh.
. "$(dirname "$0")/clitest.sh"

# check_rc NAME CODE PATTERN CMD...: CMD exits with CODE and says PATTERN on stderr
check_rc() {
    n=$1; code=$2; pat=$3; shift 3
    "$@" >"$T/out" 2>"$T/err"; rc=$?
    if [ $rc -ne "$code" ]; then fail "$n: exit $rc, not $code ($(head -c 200 "$T/err"))"
    elif ! grep -q -- "$pat" "$T/err"; then fail "$n: message '$(head -c 300 "$T/err")' lacks '$pat'"
    else ok "$n"; fi
}

$SRS gen --base octahedron --levels 2 -o "$T/a.srm" 2>/dev/null || fail "gen"
$SRS export "$T/a.srm" -o "$T/a.obj" 2>/dev/null || fail "export obj"
$SRS export "$T/a.srm" -o "$T/a.off" 2>/dev/null || fail "export off"
$SRS forward "$T/a.srm" -o "$T/a.srw" 2>/dev/null || fail "forward"
$SRS encode "$T/a.srm" -o "$T/a.srz" 2>/dev/null || fail "encode"

# inputs of the wrong kind, told by their first bytes whatever their names
cp "$T/a.srz" "$T/z.bin"; cp "$T/a.srw" "$T/w.bin"; cp "$T/a.off" "$T/m.bin"
check_rc "srz to info" 1 "z.bin is a .srz stream: run \`srstream decode\` first" $SRS info "$T/z.bin"
check_rc "srz to export" 1 "is a .srz stream: run \`srstream decode\` first" $SRS export "$T/a.srz" -o "$T/x.obj"
check_rc "srw to export" 1 "w.bin is a .srw wavelet file .*: run \`srstream inverse\` first" $SRS export "$T/w.bin" -o "$T/x.obj"
check_rc "srw to analyze" 1 "is a .srw wavelet file .*: run \`srstream inverse\` first" $SRS analyze "$T/a.srw"
check_rc "srw to rd" 1 "is a .srw wavelet file .*: run \`srstream inverse\` first" $SRS rd "$T/a.srw"
check_rc "srm to inverse" 1 "is a .srm geometry file .*: run \`srstream forward\` first" $SRS inverse "$T/a.srm" -o "$T/x.srm"
check_rc "srm to decode" 1 "not a .srz stream: run \`srstream encode\` first" $SRS decode "$T/a.srm" -o "$T/x.srm"
check_rc "off to info" 1 "m.bin is an OFF mesh, not a container: run \`srstream import\` first" $SRS info "$T/m.bin"
check_rc "obj to forward" 1 "is an OBJ mesh, not a container: run \`srstream import\` first" $SRS forward "$T/a.obj" -o "$T/x.srw"
check_rc "obj to analyze" 1 "is an OBJ mesh, not a container: run \`srstream import\`" $SRS analyze "$T/a.obj"
check_rc "obj to encode" 1 "is an OBJ mesh, not a container: run \`srstream import\`" $SRS encode "$T/a.obj" -o "$T/x.srz"
check_rc "srm to import" 1 "is a .srm geometry file, imported already" $SRS import "$T/a.srm" -o "$T/x.srm"
check_rc "srz to dist" 1 "is a .srz stream: run \`srstream decode\` first" $SRS dist "$T/a.obj" "$T/a.srz"
check_rc "srw to export by stdin" 1 "wavelet" sh -c "$SRS export - -o '$T/x.obj' < '$T/a.srw'"
for f in x.obj x.srm x.srw x.srz; do [ -e "$T/$f" ] && fail "output $f left behind"; done

# output names that promise another format: usage errors unless --format says so
check_rc "import -o .obj" 2 "'$T/x.obj' is named .obj but this writes a .srm" $SRS import "$T/a.obj" -o "$T/x.obj"
check_rc "forward -o .obj" 2 "is named .obj but this writes a .srw" $SRS forward "$T/a.srm" -o "$T/y.obj"
check_rc "encode -o .srm" 2 "is named .srm but this writes a .srz" $SRS encode "$T/a.srm" -o "$T/z.srm"
check_rc "export -o .srm" 2 "is named .srm but this writes an OBJ, PLY or OFF mesh" $SRS export "$T/a.srm" -o "$T/w.srm"
check_rc "inverse -o .srw" 2 "is named .srw but this writes a .srm" $SRS inverse "$T/a.srw" -o "$T/v.srw"
for f in x.obj y.obj z.srm w.srm v.srw; do [ -e "$T/$f" ] && fail "output $f written"; done
check "import --format srm keeps the name" $SRS import "$T/a.obj" -o "$T/x.obj" --format srm
check "... and it is a .srm" $SRS info "$T/x.obj"
check "forward --format srw" $SRS forward "$T/a.srm" -o "$T/y.obj" --format srw
check "encode --format srz" $SRS encode "$T/a.srm" -o "$T/z.srm" --format srz
check "export --format obj" $SRS export "$T/a.srm" -o "$T/w.srm" --format obj
check "inverse --format srm" $SRS inverse "$T/a.srw" -o "$T/v.srw" --format srm
check_rc "encode --format obj" 2 "--format takes srz" $SRS encode "$T/a.srm" -o "$T/q.srz" --format obj
check "an unrelated name is fine" $SRS import "$T/a.obj" -o "$T/plain.dat"

# a forgotten -o
check_rc "import two inputs" 2 "two inputs given: did you mean -o $T/n.srm?" $SRS import "$T/a.obj" "$T/n.srm"
check_rc "encode two inputs" 2 "two inputs given: did you mean -o $T/n.srz?" $SRS encode "$T/a.srm" "$T/n.srz"
check_rc "export two inputs" 2 "two inputs given: did you mean -o" $SRS export "$T/a.srm" "$T/n.obj"
check_rc "forward two inputs" 2 "two inputs given: did you mean -o" $SRS forward "$T/a.srm" "$T/n.srw"
check_rc "decode two inputs" 2 "two inputs given: did you mean -o" $SRS decode "$T/a.srz" "$T/n.srm"

# what import drops, said once
{ echo "vn 0 0 1"; echo "vt 0.5 0.5"; cat "$T/a.obj"; } > "$T/n.obj"
check_rc "obj normals and uvs" 0 "dropped vertex normals and texture coordinates (srstream keeps positions only)" $SRS import "$T/n.obj" -o "$T/n1.srm"
check "said once" test "$(grep -c dropped "$T/err")" -eq 1
awk '/^v /{print $0" 1 0 0"; next} {print}' "$T/a.obj" > "$T/c.obj"
check_rc "obj vertex colours" 0 "dropped colours" $SRS import "$T/c.obj" -o "$T/c1.srm"
sed '1s/^OFF/NOFF/' "$T/a.off" | awk 'NR>2 && NF==3 {print $0" 0 0 1"; next} {print}' > "$T/n.off"
check_rc "NOFF normals" 0 "dropped vertex normals" $SRS import "$T/n.off" -o "$T/n2.srm"
sed '1s/^OFF/COFF/' "$T/a.off" > "$T/c.off"
check_rc "COFF colours" 0 "dropped colours" $SRS import "$T/c.off" -o "$T/c2.srm"
$SRS export "$T/a.srm" -o "$T/a.ply" 2>/dev/null
awk '/^property float z/{print; print "property float nx"; print "property float ny"; print "property float nz"; print "property uchar red"; next}
     /^end_header/{print; body=1; next} body && NF==3 {print $0" 0 0 1 255"; next} {print}' "$T/a.ply" > "$T/n.ply"
check_rc "PLY normals and colours" 0 "dropped vertex normals and colours" $SRS import "$T/n.ply" -o "$T/n3.srm"
check "same geometry as without them" sh -c "$SRS export '$T/n3.srm' -o - --format obj | grep -c '^v ' | grep -qx \"\$(grep -c '^v ' '$T/a.obj')\""
$SRS import "$T/a.obj" -o "$T/plain.srm" 2>"$T/err"
check "nothing dropped, nothing said" sh -c "! grep -q dropped '$T/err'"
$SRS -q import "$T/n.obj" -o "$T/q.srm" 2>"$T/err"
check "-q: nothing said" test ! -s "$T/err"

# a budget below the header and base mesh says the least rate, and --json has it
check_rc "rate below the minimum" 1 "rate 0.001 is below the header and base mesh: at least [0-9.]* bits per vertex ([0-9]* bytes" $SRS encode "$T/a.srm" -o "$T/b.srz" --rate 0.001
check_rc "bytes below the minimum" 1 "bytes 10 is below the header and base mesh: at least [0-9]* bytes" $SRS encode "$T/a.srm" -o "$T/b.srz" --bytes 10
check_rc "by stdin too" 1 "at least [0-9.]* bits per vertex" sh -c "$SRS encode - -o '$T/b.srz' --rate 0.001 < '$T/a.srm'"
$SRS encode "$T/a.srm" -o "$T/b.srz" --rate 0.001 --json > "$T/j" 2>/dev/null
minbpv=$(sed -n 's/.*"min_bpv": \([0-9.]*\).*/\1/p' "$T/j")
check "json has min_bpv" test -n "$minbpv"
check "the minimum rate encodes" $SRS encode "$T/a.srm" -o "$T/b.srz" --rate "$minbpv"
[ -e "$T/x.srz" ] && fail "no output on a budget failure"

summary
