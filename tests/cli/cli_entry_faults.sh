# cli_entry_faults.sh -- faults at the entry, out of core: Ctrl-C (SIGINT)
# in the middle of an out-of-core import and of an out-of-core export
# --order original ends the process by the signal and leaves no output, no
# output commit's temporary file and no temporary file; a full temporary
# directory (a small tmpfs mounted as $TMPDIR, when this user may mount one)
# fails the import with one line, exit 1, no output and no temporary file.
. "$(dirname "$0")/clitest.sh"

mkdir -p "$T/tmp" "$T/out"
export TMPDIR="$T/tmp"
levels=8
if [ -n "$san" ]; then levels=7; fi

"$SRS" gen --base octahedron --levels $levels -o "$T/m.srm" 2>/dev/null || fail "gen"
"$SRS" export --order shuffled --seed 2 --binary "$T/m.srm" -o "$T/s.ply" 2>/dev/null || fail "export shuffled"
"$SRS" import "$T/s.ply" -o "$T/i.srm" 2>/dev/null || fail "import shuffled"

# the pid's open temporary files in $TMPDIR (unlinked at creation: they show
# as deleted links under /proc)
temps() { ls -l "/proc/$1/fd" 2>/dev/null | grep -c "$T/tmp/.*(deleted)"; }

# interrupt WHEN CMD...: starts CMD with SIGINT at its default (a
# background job of sh ignores it), waits until it holds a temporary file
# (WHEN=temp) or also has its output commit's temporary file beside the
# output (WHEN=commit), sends SIGINT; sets rc and seen (0: the moment never
# came)
interrupt() {
    when=$1; shift
    env --default-signal=INT "$@" >/dev/null 2>"$T/err" &
    pid=$!
    seen=0 i=0
    while [ $i -lt 5000 ] && kill -0 $pid 2>/dev/null; do
        if [ "$(temps $pid)" -gt 0 ] && { [ $when = temp ] || ls "$T/out" | grep -q '\.tmp-'; }; then
            seen=1
            break
        fi
        i=$((i + 1))
    done
    [ $seen -eq 1 ] && kill -INT $pid
    wait $pid; rc=$?
}

# interrupted WHEN NAME OUT CMD...: interrupt, then the exit status and what
# is left. A run that committed OUT between the check and the signal came
# too late: it is tried again (three times at most).
interrupted() {
    when=$1 n=$2 o=$3; shift 3
    for try in 1 2 3; do
        interrupt $when "$@"
        [ -e "$o" ] || break
        rm -f "$o"
    done
    if [ $seen -eq 0 ]; then fail "$n: the moment was not seen before the end (exit $rc)"; return; fi
    left=$(ls -A "$T/tmp" "$T/out" | grep -vc ':$\|^$')
    if [ $rc -eq 130 ] && [ "$left" -eq 0 ]; then ok "$n: ended by SIGINT (exit 130), nothing left"
    else fail "$n: exit $rc, left: $(ls -A "$T/tmp" "$T/out" | tr '\n' ' ')"; fi
    rm -f "$T/out/"* "$T/tmp/"*
}

[ -d /proc/self/fd ] || { skip "no /proc: cannot see the temporary files"; summary; exit; }
env --default-signal=INT true 2>/dev/null || { skip "env lacks --default-signal (coreutils < 8.31)"; summary; exit; }
interrupted temp "Ctrl-C in import --mem 1M, reading" "$T/out/x.srm" "$SRS" import --mem 1M "$T/s.ply" -o "$T/out/x.srm"
interrupted commit "Ctrl-C in import --mem 1M, writing" "$T/out/x.srm" "$SRS" import --mem 1M "$T/s.ply" -o "$T/out/x.srm"
# stdin from a pipe is spooled to a temporary file first
# (the writer starts with each run, and ends on EPIPE once it is interrupted)
mkfifo "$T/fifo" || fail "mkfifo"
interrupted temp "Ctrl-C in import --mem 1M from a pipe" "$T/out/x.srm" sh -c \
    'cat "$1" >"$2" 2>/dev/null & exec "$3" import --mem 1M --format ply - -o "$4" <"$2"' sh \
    "$T/s.ply" "$T/fifo" "$SRS" "$T/out/x.srm"
interrupted commit "Ctrl-C in export --order original --mem 1M" "$T/out/x.ply" \
    "$SRS" export --mem 1M --order original --binary "$T/i.srm" -o "$T/out/x.ply"

# ENOSPC: the temporary files need several MiB, the tmpfs holds 1 MiB; the
# output goes elsewhere and would fit
mkdir -p "$T/full"
if mount -t tmpfs -o size=1m tmpfs "$T/full" 2>/dev/null; then
    trap 'umount "$T/full" 2>/dev/null; rm -rf "$T"' EXIT
    TMPDIR="$T/full" "$SRS" import --mem 1M "$T/s.ply" -o "$T/out/x.srm" >/dev/null 2>"$T/err"; rc=$?
    left=$(ls -A "$T/full" | wc -l)
    if [ $rc -eq 1 ] && [ "$(wc -l <"$T/err")" -eq 1 ] && [ ! -e "$T/out/x.srm" ] && [ "$(ls -A "$T/out" | wc -l)" -eq 0 ] && [ "$left" -eq 0 ]; then
        ok "full \$TMPDIR (tmpfs of 1 MiB): $(cat "$T/err")"
    else
        fail "full \$TMPDIR: exit $rc, $(wc -l <"$T/err") lines ($(head -c 200 "$T/err")), output dir: $(ls -A "$T/out"), tmpfs: $(ls -A "$T/full")"
    fi
    grep -qi "no space" "$T/err" || fail "the message says the disk is full: $(cat "$T/err")"
    TMPDIR="$T/full" "$SRS" export --mem 1M --order original --binary "$T/i.srm" -o "$T/out/x.ply" >/dev/null 2>"$T/err"; rc=$?
    if [ $rc -eq 1 ] && [ "$(wc -l <"$T/err")" -eq 1 ] && [ "$(ls -A "$T/out" | wc -l)" -eq 0 ] && [ "$(ls -A "$T/full" | wc -l)" -eq 0 ]; then
        ok "full \$TMPDIR, export --order original: $(cat "$T/err")"
    else
        fail "full \$TMPDIR, export: exit $rc, $(head -c 200 "$T/err"), output dir: $(ls -A "$T/out")"
    fi
    umount "$T/full" || fail "umount $T/full"
else
    skip "full \$TMPDIR: cannot mount a tmpfs here (not root?)"
fi
summary
