# cli_examples.sh -- the embedding examples compile against the installed
# header and the static library, and run: examples/embed_minimal.c (the
# README's minimal example), examples/analyze_api.c (its totals against
# `srstream analyze --json`) and examples/convert_server.c (a thread pool of
# conversion jobs, each with its own context, checked against a sequential
# run), the latter also built with ThreadSanitizer from the library sources.
# $SRS_BUILD is the build directory under test.
. "$(dirname "$0")/clitest.sh"
top=$(cd "$(dirname "$0")/../.." && pwd)
lib="$SRS_BUILD/libsrstream.a"
CC=${CC:-cc}
LIBS="-lzstd -lxxhash -lm -pthread"

if [ ! -f "$lib" ]; then
    fail "no $lib"
    summary
    exit 1
fi
# A sanitizer build of the library needs the same runtime in the program.
SAN=
if nm "$lib" 2>/dev/null | grep -q '__asan_'; then SAN="-fsanitize=address,undefined"; fi
build() {  # name source -> $T/name
    $CC -std=c11 -Wall -Wextra -Werror -Wshadow -Wstrict-prototypes -O1 -g $SAN \
        -I"$top/include" "$top/examples/$2" "$lib" $LIBS -o "$T/$1"
}

check "embed_minimal compiles" build embed_minimal embed_minimal.c
check "embed_minimal runs" sh -c "'$T/embed_minimal' > '$T/embed.out'"
check "embed_minimal prints the counts" grep -q "1 level(s), base 4 vertices / 4 faces, 10 vertices" "$T/embed.out"

check "analyze_api compiles" build analyze_api analyze_api.c
"$SRS" -q -f gen --levels 4 --refine butterfly --detail -o "$T/an.srm" 2>/dev/null
check "analyze_api runs" sh -c "'$T/analyze_api' '$T/an.srm' 10 > '$T/an.out'"
"$SRS" analyze "$T/an.srm" --bits 10 --json > "$T/an.json" 2>/dev/null
# the totals of the API equal those of the CLI (rounded to whole bits in both)
want=$(python3 -c 'import json,sys; t=json.load(open(sys.argv[1]))["total_bits"]; print("total_bits classical %.0f optimized %.0f" % (t["classical"], t["optimized"]))' "$T/an.json" 2>/dev/null)
if [ -n "$want" ] && grep -q "^$want " "$T/an.out"; then ok "analyze_api totals equal srstream analyze --json"
else fail "analyze_api totals equal srstream analyze --json: want '$want', got '$(tail -n 1 "$T/an.out")'"; fi
check "analyze_api reads a pipe once" sh -c "'$SRS' gen --levels 3 -o - | '$T/analyze_api' - > '$T/an2.out' && grep -q '^levels 3 ' '$T/an2.out'"
check_fails "analyze_api rejects a .srw" "SRS_E_KIND" sh -c "'$SRS' forward '$T/an.srm' -o - | '$T/analyze_api' -"

check "convert_server compiles" build convert_server convert_server.c
check "convert_server: 4 threads, 20 jobs identical to sequential" "$T/convert_server" -t 4 -n 20 -q
check_fails "convert_server rejects bad usage" "usage" "$T/convert_server" -t 0

# ThreadSanitizer: the library sources and the server built together with
# -fsanitize=thread (once, in the plain build: it cannot be mixed with ASan).
if [ -n "$SAN" ]; then
    skip "convert_server under ThreadSanitizer (runs in the non-sanitizer build)"
elif ! echo 'int main(void){return 0;}' | $CC -fsanitize=thread -x c - -o "$T/tsan_probe" 2>/dev/null; then
    skip "convert_server under ThreadSanitizer: $CC has no -fsanitize=thread"
else
    mkdir -p "$T/tsan"
    TSAN_FLAGS="-std=c11 -O1 -g -fsanitize=thread -pthread -D_GNU_SOURCE -I$top/include -I$top/src"
    if ls "$top"/src/*/*.c | xargs -P "$(nproc 2>/dev/null || echo 2)" -I{} sh -c \
           "$CC $TSAN_FLAGS -c {} -o $T/tsan/\$(basename {} .c).o" 2>"$T/tsan.err" &&
       $CC $TSAN_FLAGS "$top/examples/convert_server.c" "$T"/tsan/*.o $LIBS -o "$T/convert_server_tsan" 2>>"$T/tsan.err"; then
        ok "convert_server builds with ThreadSanitizer"
        TSAN_OPTIONS="halt_on_error=1 exitcode=66" "$T/convert_server_tsan" -t 4 -n 20 -l 3 -q >"$T/out" 2>"$T/err"
        rc=$?
        if [ $rc -eq 0 ] && ! grep -q "ThreadSanitizer" "$T/err"; then
            ok "convert_server under ThreadSanitizer: no race, outputs identical"
        else
            fail "convert_server under ThreadSanitizer (exit $rc): $(grep -m1 -A12 'WARNING: ThreadSanitizer' "$T/err" | head -c 1500)$(tail -n 3 "$T/err")"
        fi
    else
        fail "convert_server builds with ThreadSanitizer: $(head -c 600 "$T/tsan.err")"
    fi
fi
summary
