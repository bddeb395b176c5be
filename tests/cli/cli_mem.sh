# cli_mem.sh -- the memory budget holds by construction (docs/notes/PERF.md, "Memory
# model"): `forward` and `inverse --mem 8M` on a mesh whose working arrays
# are 7 times the budget peak at about the budget while two busy loops keep both
# cores loaded, and leave no temporary file behind. Peak RSS is the
# kernel's count for the child (ru_maxrss = VmHWM), mapped file pages
# included (GNU time's %M). Run by tools/run-tests.sh with $SRS = the binary.
. "$(dirname "$0")/clitest.sh"

need_gnu_time

mkdir -p "$T/tmp"
# Under AddressSanitizer the peak is mostly shadow memory and the allocator's
# quarantine, not the library's: there the spilled paths run on a smaller
# mesh for their own checks, and the peaks are not compared.
levels=10
if [ -n "$san" ]; then levels=8; fi
# octahedron, 10 levels: M^N 1 M vertices; forward holds M^N (25 MB), M^{N-1}
# and the coefficients of every level (25 MB) at once, float64
"$SRS" gen --base octahedron --levels $levels --f32 -o "$T/m.srm" 2>/dev/null || fail "gen"
"$SRS" gen --base octahedron --levels 2 --f32 -o "$T/s.srm" 2>/dev/null || fail "gen small"
"$SRS" forward "$T/m.srm" -o "$T/ram.srw" 2>/dev/null || fail "forward in RAM"

# The process's own floor (text, libraries): a run on a tiny mesh. The
# bound: floor + budget + 20 MiB. The overshoot is not deterministic: peaks
# of 10.4-24.9 MiB were seen (24.9 once, in a full `make test`), the
# guard of commit ef436ac alone gave 39.9 and 47.6 MiB here (the 24.9 came before
# the fix of an unreported pass over the top level, which the sampling
# thread alone had to catch: docs/notes/PERF.md, "The spikes above the bound";
# tests/pass/test_membound.c now checks the passes' own checks without that
# thread). At this budget the fixed costs dominate:
# with two threads, each step of a pass may map a 2 MiB page-cache folio at
# both ends of its input and its output beyond what it reports, plus the
# 1 MiB quanta between checks and the heap outside the pool (docs/notes/PERF.md).
set -- $(peak "$SRS" forward "$T/s.srm" -o "$T/s.srw")
floor=$1

# both cores busy: the checks run in the passes, so a late thread cannot
# let the resident set run ahead
busy() { sh -c 'while :; do :; done' & }
busy; b1=$!; busy; b2=$!
check_peak "forward --mem 8M, cores busy" 8 20 "$SRS" forward -T 2 --mem 8M "$T/m.srm" -o "$T/b.srw"
check_peak "inverse --mem 8M, cores busy" 8 20 "$SRS" inverse --mem 8M "$T/b.srw" -o "$T/b.srm"
kill $b1 $b2 2>/dev/null; wait $b1 $b2 2>/dev/null
check "-T 2 spilled == -T 1 in RAM" cmp "$T/ram.srw" "$T/b.srw"

left=$(ls -A "$T/tmp" | wc -l)
[ "$left" -eq 0 ] && ok "no temporary file left" || fail "$left temporary files left in \$TMPDIR"
summary
