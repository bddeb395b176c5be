# cli_progress.sh -- the progress bar of every long command (docs/guide/CLI.md,
# "Progress"): --progress draws "CMD: STAGE d/t [===] p%" lines on stderr and
# ends at 100 %, each stage ends at 100 % before the next one starts (rd,
# remesh and a .srm's encode, whose scheme and base grid are chosen among
# candidate streams, nest stages: only their last line is checked), nothing of it
# reaches stdout, stdout and the output files are byte-identical with and
# without it, and on a terminal the bar is shown by default and not with -q.
# $SRS is the binary under test.
. "$(dirname "$0")/clitest.sh"

$SRS -f gen --levels 6 -o "$T/g.srm" 2>"$T/err" || { fail "fixture gen: $(cat "$T/err")"; summary; exit 1; }
$SRS -f export "$T/g.srm" -o "$T/g.off" 2>"$T/err" || fail "fixture export: $(cat "$T/err")"
$SRS -f encode "$T/g.srm" -o "$T/g.srz" 2>"$T/err" || fail "fixture encode: $(cat "$T/err")"

# the bar lines of a stderr capture, one per drawing
bars() { tr '\r' '\n' <"$1" | grep -E '^[a-z]+: .* [0-9]+/[0-9]+ \[[= ]*\] +[0-9]+%$'; }
# run times and peak memory differ between any two runs
steady() { sed -E 's/"seconds": [0-9.]+/"seconds": S/; s/"peak_rss_kib": [0-9]+/"peak_rss_kib": R/' "$1"; }

# one NAME OUTPUT NESTED ARGS...: the checks above for `srstream ARGS`
# (OUTPUT: the file it writes, or -; NESTED: 1 when its stages nest)
one() {
    n=$1; o=$2; nested=$3; shift 3
    if ! $SRS --progress "$@" >"$T/p.out" 2>"$T/p.err"; then fail "$n --progress: $(head -c 300 "$T/p.err")"; return; fi
    [ "$o" = - ] || cp "$o" "$T/p.file"
    if ! $SRS "$@" >"$T/n.out" 2>"$T/n.err"; then fail "$n: $(head -c 300 "$T/n.err")"; return; fi
    bars "$T/p.err" >"$T/bars"
    if [ ! -s "$T/bars" ]; then fail "$n --progress: no bar on stderr: $(head -c 200 "$T/p.err")"
    elif ! tail -n 1 "$T/bars" | grep -q ' 100%$'; then fail "$n --progress: ends at '$(tail -n 1 "$T/bars")'"
    else ok "$n --progress: a bar on stderr ending at 100%"; fi
    if [ "$nested" = 0 ]; then
        # where the stage changes, the previous one was drawn at its end
        bad=$(sed -E 's/ [0-9]+\/[0-9]+ \[.*\] +([0-9]+)%$/ \1/' "$T/bars" |
              awk '{p=$NF; $NF=""; if (NR > 1 && $0 != st && pp != 100) print st " at " pp "%"; st=$0; pp=p}' | head -n 1)
        [ -z "$bad" ] && ok "$n --progress: every stage ends at 100%" || fail "$n --progress: $bad before the next stage"
    fi
    if grep -q "$(printf '\r')" "$T/p.out" || grep -qE '\[[= ]+\] +[0-9]+%' "$T/p.out"; then
        fail "$n --progress: progress on stdout"
    elif steady "$T/p.out" >"$T/p.s" && steady "$T/n.out" >"$T/n.s" && ! cmp -s "$T/p.s" "$T/n.s"; then
        fail "$n: stdout differs with --progress"
    else ok "$n: stdout identical with and without --progress"; fi
    if [ "$o" != - ]; then
        cmp -s "$o" "$T/p.file" && ok "$n: output identical with and without --progress" ||
            fail "$n: $o differs with --progress"
    fi
    if [ -s "$T/n.err" ] && bars "$T/n.err" | grep -q .; then fail "$n: a bar without --progress off a terminal"; fi
}

one gen "$T/x.srm" 0 -f gen --levels 6 -o "$T/x.srm" --json
one import "$T/x.srm" 0 -f import "$T/g.off" -o "$T/x.srm" --json
one export "$T/x.obj" 0 -f export "$T/g.srm" -o "$T/x.obj"
one forward "$T/x.srw" 0 -f forward "$T/g.srm" -o "$T/x.srw" --json
one "forward optimized" "$T/x.srw" 0 -f forward "$T/g.srm" --scheme optimized -o "$T/x.srw"
one inverse "$T/x.srm" 0 -f inverse "$T/x.srw" -o "$T/x.srm"
one analyze - 0 analyze "$T/g.srm" --json
one encode "$T/x.srz" 1 -f encode "$T/g.srm" -o "$T/x.srz" --json
one "encode --bytes" "$T/x.srz" 1 -f encode "$T/g.srm" --bytes 6000 -o "$T/x.srz" --json
one decode "$T/x.srm" 0 -f decode "$T/g.srz" -o "$T/x.srm" --json
one "decode --bytes" "$T/x.obj" 0 -f decode "$T/g.srz" --bytes 6000 -o "$T/x.obj"
one dist - 0 dist "$T/g.srm" "$T/g.off" --json
one rd - 1 rd "$T/g.srm" --rates 1,4 --samples 20000 --json
one remesh "$T/x.srm" 1 -f remesh "$T/g.off" --levels 2 --base-faces 64 -o "$T/x.srm"

# a prefix decode ends its block stage at 100% although the blocks' bit planes stop early
$SRS --progress -f decode "$T/g.srz" --bytes 6000 -o "$T/x.srm" 2>"$T/p.err" >/dev/null
bars "$T/p.err" | grep -q '^decode: block .* 100%$' && ok "decode --bytes: the block stage reaches 100%" ||
    fail "decode --bytes: block stage ends at '$(bars "$T/p.err" | grep block | tail -n 1)'"

# on a terminal: a bar by default, none with -q (script(1) gives the command a tty)
if command -v script >/dev/null 2>&1; then
    script -qec "$SRS -f forward $T/g.srm -o $T/x.srw" /dev/null >"$T/tty" 2>&1
    bars "$T/tty" | grep -q '^forward: ' && ok "a bar on a terminal by default" || fail "no bar on a terminal: $(head -c 200 "$T/tty")"
    script -qec "$SRS -q -f forward $T/g.srm -o $T/x.srw" /dev/null >"$T/tty" 2>&1
    [ ! -s "$T/tty" ] && ok "-q on a terminal: no bar" || fail "-q on a terminal: '$(head -c 200 "$T/tty")'"
    script -qec "$SRS -q --progress -f forward $T/g.srm -o $T/x.srw" /dev/null >"$T/tty" 2>&1
    bars "$T/tty" | grep -q '^forward: ' && ok "-q --progress: the bar" || fail "-q --progress: no bar"
else
    skip "terminal checks: script(1) not installed"
fi
summary
