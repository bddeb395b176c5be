# cli_conventions.sh -- the conventions every srstream command follows
# (docs/guide/CLI.md): --help, exit codes 0/1/2, "srstream CMD: message" errors,
# '-' for stdin/stdout, no binary data to a terminal, -f to overwrite, no
# partial output after a failure or SIGINT, --progress/--no-progress, -q/-v,
# --json that parses. $SRS is the binary under test.
. "$(dirname "$0")/clitest.sh"

json_ok() { python3 -c 'import json,sys; json.load(sys.stdin)' 2>/dev/null; }
no_leftovers() { # NAME PATH: passes when neither PATH nor PATH.tmp-* exists
    if [ -e "$2" ]; then fail "$1: $2 exists"
    elif ls "$2".tmp-* >/dev/null 2>&1; then fail "$1: temporary file left: $(ls "$2".tmp-*)"
    else ok "$1"; fi
}
# rc_is NAME WANT CMD...: passes when CMD exits with WANT; stderr in $T/err
rc_is() {
    n=$1; want=$2; shift 2
    "$@" >"$T/out" 2>"$T/err"; rc=$?
    if [ "$rc" = "$want" ]; then ok "$n"; else fail "$n: exit $rc, want $want: $(head -c 300 "$T/err")"; fi
}

# ---- fixtures ---------------------------------------------------------------
$SRS gen --levels 4 -o "$T/a.srm" 2>"$T/err" || { fail "fixture gen: $(cat "$T/err")"; summary; exit 1; }
$SRS forward "$T/a.srm" -o "$T/a.srw" 2>"$T/err" || fail "fixture forward: $(cat "$T/err")"
$SRS encode "$T/a.srm" -o "$T/a.srz" 2>"$T/err" || fail "fixture encode: $(cat "$T/err")"
$SRS export "$T/a.srm" -o "$T/a.obj" 2>"$T/err" || fail "fixture export: $(cat "$T/err")"
head -c 3000 "$T/a.srm" >"$T/trunc.srm"
head -c 3000 "$T/a.srw" >"$T/trunc.srw"
printf 'this is not a container\n' >"$T/junk.srz"

COMMANDS="import export info gen forward analyze inverse dump encode decode dist rd"

# ---- --help, unknown options, missing inputs ---------------------------------
for c in $COMMANDS; do
    rc_is "$c --help exits 0" 0 $SRS $c --help
    grep -q "usage: srstream $c" "$T/out" || fail "$c --help: no usage line on stdout"
    rc_is "$c unknown option exits 2" 2 $SRS $c --no-such-option "$T/a.srm" -o "$T/x"
    grep -q "srstream $c: " "$T/err" || fail "$c unknown option: message lacks 'srstream $c: '"
done
rc_is "srstream --help exits 0" 0 $SRS --help
grep -q "exit status" "$T/out" && ok "--help documents the exit status" || fail "--help: no exit status"
rc_is "no command exits 2" 2 $SRS
rc_is "unknown command exits 2" 2 $SRS frobnicate
rc_is "unknown global option exits 2" 2 $SRS --frobnicate info "$T/a.srm"

missing() { # NAME ARGS...: exits 1 with "srstream CMD: ..." naming the file
    n=$1; shift
    rc_is "$n: missing input exits 1" 1 $SRS "$@"
    grep -q "^srstream [a-z]*: .*nope" "$T/err" || fail "$n: message '$(head -c 200 "$T/err")' does not name the file"
}
missing import import "$T/nope.obj" -o "$T/x.srm"
missing export export "$T/nope.srm" -o "$T/x.obj"
missing info info "$T/nope.srm"
missing gen gen --base "$T/nope.off" -o "$T/x.srm"
missing forward forward "$T/nope.srm" -o "$T/x.srw"
missing analyze analyze "$T/nope.srm"
missing inverse inverse "$T/nope.srw" -o "$T/x.srm"
missing dump dump "$T/nope.srw" -o "$T/x.csv"
missing encode encode "$T/nope.srm" -o "$T/x.srz"
missing decode decode "$T/nope.srz" -o "$T/x.srm"
missing dist dist "$T/nope.srm" "$T/a.srm"
missing rd rd "$T/nope.srm"
[ -e "$T/x.srm" ] || [ -e "$T/x.srw" ] || [ -e "$T/x.srz" ] && fail "a failed command left an output" || ok "failed commands left no output"

# ---- binary output to a terminal is refused ------------------------------------
# each line: command writing binary data to stdout
cat >"$T/binary_cmds" <<EOF
gen --levels 2 -o -
import $T/a.obj -o -
export $T/a.srm --format ply --binary -o -
forward $T/a.srm -o -
inverse $T/a.srw -o -
encode $T/a.srm -o -
decode $T/a.srz -o -
EOF
if script -qec true /dev/null >/dev/null 2>&1; then
    while read -r line; do
        c=${line%% *}
        script -qec "$SRS $line" /dev/null </dev/null >"$T/tty" 2>&1; rc=$?
        if [ $rc = 2 ] && grep -q "terminal" "$T/tty"; then ok "$c refuses a terminal"
        else fail "$c to a terminal: exit $rc: $(head -c 200 "$T/tty")"; fi
    done <"$T/binary_cmds"
    # and the same commands work into a pipe
    while read -r line; do
        c=${line%% *}
        if $SRS $line 2>"$T/err" </dev/null | cat >"$T/piped" && [ -s "$T/piped" ]; then ok "$c into a pipe"
        else fail "$c into a pipe: $(head -c 200 "$T/err")"; fi
    done <"$T/binary_cmds"
    # progress on by default when stderr is a terminal (stdout to a file)
    script -qec "$SRS gen --levels 5 -o $T/tty.srm" /dev/null </dev/null >"$T/tty" 2>&1
    grep -q "gen: vertices 4092/4092" "$T/tty" && ok "progress shown on a terminal" || fail "no progress on a terminal: $(head -c 200 "$T/tty")"
    rm -f "$T/tty.srm"
    script -qec "$SRS -q gen --levels 5 -o $T/tty.srm" /dev/null </dev/null >"$T/tty" 2>&1
    grep -q "gen: vertices" "$T/tty" && fail "-q still shows progress on a terminal" || ok "-q hides progress on a terminal"
else
    skip "terminal checks: script(1) cannot allocate a pty"
fi

# ---- -f is needed to overwrite, and the file is kept without it ------------------
cat >"$T/file_cmds" <<EOF
import $T/a.obj -o
export $T/a.srm -o
gen --levels 2 -o
forward $T/a.srm -o
inverse $T/a.srw -o
dump $T/a.srw -o
encode $T/a.srm -o
decode $T/a.srz -o
EOF
while read -r line; do
    c=${line%% *}
    out="$T/ow.$c"; [ $c = export ] && out="$T/ow.obj"; [ $c = decode ] && out="$T/ow.srm"
    rm -f "$out"; echo keep >"$out"
    rc_is "$c: existing output without -f exits 1" 1 $SRS $line "$out"
    grep -q "exists" "$T/err" || fail "$c: message '$(head -c 200 "$T/err")' lacks 'exists'"
    [ "$(cat "$out")" = keep ] && ok "$c: existing file untouched" || fail "$c: existing file changed"
    rc_is "$c: -f before the command overwrites" 0 $SRS -f $line "$out"
    [ "$(cat "$out")" != keep ] && ok "$c: overwritten" || fail "$c: not overwritten"
    rc_is "$c: -f after the command overwrites" 0 $SRS $line "$out" -f
    ls "$out".tmp-* >/dev/null 2>&1 && fail "$c: temporary file left"
done <"$T/file_cmds"

# ---- no partial output after a failure ---------------------------------------------
head -c 2000 "$T/a.obj" >"$T/trunc.obj"
# COMMAND INPUT OUTPUT WHAT-THE-INPUT-IS
while read -r c in out what; do
    rc_is "$c of $what fails" 1 $SRS $c "$T/$in" -o "$T/$out" </dev/null
    no_leftovers "$c: no partial output" "$T/$out"
done <<'CASES'
forward trunc.srm p.srw a truncated .srm
inverse trunc.srw p.srm a truncated .srw
encode trunc.srm p.srz a truncated .srm
export trunc.srm p.obj a truncated .srm
dump trunc.srw p.csv a truncated .srw
decode junk.srz p2.srm junk
import trunc.obj p3.srm a truncated .obj
CASES
rc_is "truncated input from a pipe fails" 1 sh -c "cat '$T/trunc.srm' | $SRS forward - -o '$T/p4.srw'"
no_leftovers "forward from a pipe: no partial output" "$T/p4.srw"

# ---- SIGINT during a long run --------------------------------------------------------
$SRS gen --levels 10 -o "$T/big.srm" 2>"$T/err" &
pid=$!
k=0
while [ $k -lt 100 ] && ! ls "$T"/big.srm.tmp-* >/dev/null 2>&1; do sleep 0.05; k=$((k + 1)); done
if kill -0 $pid 2>/dev/null && ls "$T"/big.srm.tmp-* >/dev/null 2>&1; then
    sleep 0.2
    kill -INT $pid
    wait $pid; rc=$?
    [ $rc = 130 ] && ok "SIGINT: exit 130" || fail "SIGINT: exit $rc, want 130"
    no_leftovers "SIGINT: no output and no temporary file" "$T/big.srm"
else
    wait $pid
    skip "SIGINT: gen --levels 10 ended before it could be interrupted"
fi
rm -f "$T"/big.srm*

# ---- progress --------------------------------------------------------------------
rc_is "--progress gen" 0 $SRS --progress gen --levels 4 -o "$T/pg.srm"
grep -q "gen: vertices 1020/1020 \[=*\] 100%" "$T/err" && ok "--progress prints a bar on stderr" || fail "--progress: '$(head -c 200 "$T/err")'"
[ -s "$T/out" ] && fail "--progress wrote to stdout"
rc_is "--no-progress gen" 0 $SRS --progress --no-progress gen --levels 4 -o "$T/pg2.srm"
[ -s "$T/err" ] && fail "--no-progress: stderr '$(head -c 200 "$T/err")'" || ok "--no-progress prints nothing"
rc_is "default gen (stderr not a terminal)" 0 $SRS gen --levels 4 -o "$T/pg3.srm"
[ -s "$T/err" ] && fail "progress on a non-terminal by default: '$(head -c 200 "$T/err")'" || ok "no progress when stderr is not a terminal"
cmp -s "$T/pg.srm" "$T/pg3.srm" && ok "progress does not change the output" || fail "progress changed the output"
rc_is "--progress after the command" 0 $SRS forward "$T/a.srm" -o "$T/pf.srw" --progress
grep -q "forward: vertices 1020/1020" "$T/err" && ok "forward progress" || fail "forward progress: '$(head -c 200 "$T/err")'"
rc_is "inverse --progress" 0 $SRS --progress inverse "$T/a.srw" -o "$T/pi.srm"
grep -q "inverse: vertices 1020/1020" "$T/err" && ok "inverse progress" || fail "inverse progress: '$(head -c 200 "$T/err")'"
rc_is "encode --progress" 0 $SRS --progress -q encode "$T/a.srm" -o "$T/pe.srz"
grep -q "encode: block 1/1" "$T/err" && ok "encode progress (coefficient blocks; --progress beats -q)" || fail "encode progress: '$(head -c 200 "$T/err")'"
rc_is "analyze --progress" 0 $SRS --progress analyze "$T/a.srm"
grep -q "analyze: optimized vertices 1020/1020" "$T/err" && ok "analyze progress" || fail "analyze progress: '$(head -c 200 "$T/err")'"
rc_is "import --progress" 0 $SRS --progress -q import "$T/a.obj" -o "$T/pim.srm"
grep -q "import: vertices 1020/1020" "$T/err" && ok "import progress" || fail "import progress: '$(head -c 200 "$T/err")'"

# ---- -q and -v ---------------------------------------------------------------------
rc_is "import (chatter)" 0 $SRS import "$T/a.obj" -o "$T/q1.srm"
[ -s "$T/err" ] && ok "import reports on stderr by default" || fail "import: no report"
rc_is "-q import" 0 $SRS -q import "$T/a.obj" -o "$T/q2.srm"
[ -s "$T/err" ] && fail "-q import: stderr '$(head -c 200 "$T/err")'" || ok "-q import is silent"
rc_is "-q encode" 0 $SRS encode -q "$T/a.srm" -o "$T/q.srz"
[ -s "$T/err" ] && fail "-q encode: stderr '$(head -c 200 "$T/err")'" || ok "-q encode is silent"
rc_is "-q decode of a prefix" 0 sh -c "head -c 600 '$T/a.srz' | $SRS -q decode - -o '$T/q3.srm'"
[ -s "$T/err" ] && fail "-q decode: stderr '$(head -c 200 "$T/err")'" || ok "-q decode is silent"
rc_is "forward without -v" 0 $SRS forward "$T/a.srm" -o "$T/v1.srw"
[ -s "$T/err" ] && fail "forward chatter without -v" || ok "forward is silent without -v"
rc_is "-v forward" 0 $SRS -v forward "$T/a.srm" -o "$T/v2.srw"
grep -q "srstream forward: 4 levels" "$T/err" && ok "-v forward reports" || fail "-v forward: '$(head -c 200 "$T/err")'"
rc_is "-v gen" 0 $SRS gen -v --levels 2 -o "$T/v3.srm"
grep -q "srstream gen: 2 levels" "$T/err" && ok "-v gen reports" || fail "-v gen: '$(head -c 200 "$T/err")'"
rc_is "-q info" 0 $SRS -q info "$T/a.srm"
[ -s "$T/out" ] && ok "-q keeps results on stdout" || fail "-q info printed nothing"

# ---- --json ------------------------------------------------------------------------
jcheck() { # NAME CMD...: exits 0 and stdout parses as JSON
    n=$1; shift
    if "$@" >"$T/j" 2>"$T/err" && json_ok <"$T/j"; then ok "$n --json parses"
    else fail "$n --json: $(head -c 200 "$T/j") $(head -c 200 "$T/err")"; fi
}
jcheck info $SRS info "$T/a.srm" --json
jcheck analyze $SRS analyze "$T/a.srm" --json
jcheck dist $SRS dist "$T/a.srm" "$T/a.obj" --json
jcheck import $SRS import "$T/a.obj" -o "$T/j1.srm" --json
jcheck gen $SRS gen --levels 2 -o "$T/j2.srm" --json
jcheck forward $SRS forward "$T/a.srm" -o "$T/j3.srw" --json
jcheck inverse $SRS inverse "$T/a.srw" -o "$T/j4.srm" --json
jcheck encode $SRS encode "$T/a.srm" -o "$T/j5.srz" --json
jcheck decode $SRS decode "$T/a.srz" -o "$T/j6.obj" --json
jcheck export $SRS export "$T/a.srm" -o "$T/j7.ply" --json
$SRS encode "$T/a.srm" -o "$T/j8.srz" --json >"$T/j" 2>/dev/null
python3 -c 'import json,sys,os; d=json.load(open(sys.argv[1])); assert d["command"]=="encode" and d["bytes"]==os.path.getsize(sys.argv[2]), d' \
    "$T/j" "$T/j8.srz" && ok "--json bytes = size of the output" || fail "--json bytes differ from the output size"
rc_is "--json with -o - is a usage error" 2 $SRS gen --levels 2 -o - --json
python3 - "$T/weird\"name.srm" <<'EOF' >/dev/null 2>&1 && ok "JSON escapes file names" || fail "JSON escaping of file names"
import json, subprocess, sys, os
p = sys.argv[1]
subprocess.run([os.environ["SRS"], "gen", "--levels", "1", "-o", p], check=True)
out = subprocess.run([os.environ["SRS"], "analyze", p, "--json"], check=True, capture_output=True).stdout
assert json.loads(out)["input"] == p
EOF

# ---- stdin/stdout pipelines ---------------------------------------------------------
check "pipeline gen | analyze -" sh -c "$SRS gen --levels 3 -o - | $SRS analyze - >/dev/null"
check "pipeline gen | forward | inverse | info" sh -c "$SRS gen --levels 3 -o - | $SRS forward - -o - | $SRS inverse - -o - | $SRS info - >/dev/null"
check "pipeline encode | decode" sh -c "$SRS -q encode '$T/a.srm' -o - | $SRS decode - -o - | $SRS info - >/dev/null"
check "dist with stdin" sh -c "$SRS dist - '$T/a.obj' < '$T/a.srm' >/dev/null"

# ---- --max-input: what a pipe may bring in (spooled containers, text in memory) -----
sz=$(wc -c < "$T/a.srm"); osz=$(wc -c < "$T/a.obj")
check "--max-input = the container's size" sh -c "cat '$T/a.srm' | $SRS --max-input $sz info - >/dev/null"
check_fails "--max-input one byte short (container)" "max_input_bytes" sh -c "cat '$T/a.srm' | $SRS info - --max-input $((sz - 1))"
check_fails "--max-input one byte short (text)" "max_input_bytes" sh -c "cat '$T/a.obj' | $SRS import - -o '$T/mi.srm' --max-input=$((osz - 1))"
[ ! -e "$T/mi.srm" ] && ok "no output after a refused input" || fail "output written after a refused input"
check "--max-input 0 is no limit" sh -c "cat '$T/a.obj' | $SRS import - -o '$T/mi.srm' --max-input 0"
check "--max-input does not bound mapped files" $SRS --max-input 1 info "$T/a.srm"
rc_is "--max-input needs a size" 2 $SRS info "$T/a.srm" --max-input 12Q

summary
