# fuzz.mk -- included by the Makefile. See docs/guide/ROBUSTNESS.md.
#
#   make fuzz [FUZZ_SECONDS=60] [FUZZ_TARGETS="srm obj"]
#       builds every fuzz/fuzz_<t>.c as a libFuzzer binary (clang,
#       -fsanitize=fuzzer,address,undefined) in $(FUZZ_B)/ and runs each for
#       FUZZ_SECONDS on its corpus; crash, leak, timeout and OOM inputs are
#       copied to fuzz/regress/<t>/ (fuzz/run-fuzz.sh).
#   make fuzz-build     only the libFuzzer binaries.
#   make tests          also builds $(B)/tests/test_fuzzreplay_<t>: the same
#       targets linked with fuzz/replay.c (plain main, the normal compiler and
#       flags, so build-san replays under ASan/UBSan), which replay
#       fuzz/corpus/<t>/ and fuzz/regress/<t>/; tools/run-tests.sh runs them.

FUZZ_ALL     := $(sort $(patsubst fuzz/fuzz_%.c,%,$(wildcard fuzz/fuzz_*.c)))
FUZZ_TARGETS ?= $(FUZZ_ALL)
FUZZ_SECONDS ?= 60
FUZZ_B       ?= build-fuzz
FUZZ_CC      ?= clang
FUZZ_SAN     := address,undefined
# -Werror is left out: clang warns about other things than gcc, and a new
# clang warning in library code must not stop a fuzzing run.
FUZZ_CFLAGS  := -std=c11 -Wall -Wextra -g -O1 -fno-omit-frame-pointer -pthread \
                -fno-sanitize-recover=all

# ---- replay binaries, part of `make tests` -------------------------------
FUZZ_REPLAY_BIN := $(FUZZ_ALL:%=$(B)/tests/test_fuzzreplay_%)
TEST_BIN += $(FUZZ_REPLAY_BIN)
tests: $(FUZZ_REPLAY_BIN)

$(B)/obj/fuzz/replay_%.o: fuzz/replay.c fuzz/fuzz.h
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS_ALL) -Itests/support -Ifuzz $(CFLAGS_ALL) -DFUZZ_TARGET='"$*"' \
	    -DFUZZ_DIR='"$(CURDIR)/fuzz"' -c $< -o $@

$(B)/obj/fuzz/fuzz_%.o: fuzz/fuzz_%.c fuzz/fuzz.h $(LIB_HDR) $(TEST_HDR) include/srstream.h
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS_ALL) -Itests/support -Ifuzz $(CFLAGS_ALL) -c $< -o $@

$(FUZZ_REPLAY_BIN): $(B)/tests/test_fuzzreplay_%: $(B)/obj/fuzz/replay_%.o $(B)/obj/fuzz/fuzz_%.o \
                    $(TESTLIB_OBJ) $(B)/libsrstream.a
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_ALL) -o $@ $(filter %.o,$^) $(B)/libsrstream.a $(LDLIBS_ALL)

# ---- libFuzzer binaries ----------------------------------------------------
FUZZ_LIB_OBJ := $(LIB_SRC:src/%.c=$(FUZZ_B)/obj/%.o)
FUZZ_UTIL_OBJ := $(TESTLIB_SRC:tests/%.c=$(FUZZ_B)/obj/tests/%.o)
FUZZ_BIN := $(FUZZ_ALL:%=$(FUZZ_B)/fuzz_%)

$(FUZZ_B)/obj/%.o: src/%.c $(LIB_HDR) include/srstream.h
	@mkdir -p $(dir $@)
	$(FUZZ_CC) $(CPPFLAGS_ALL) $(FUZZ_CFLAGS) -fsanitize=fuzzer-no-link,$(FUZZ_SAN) -c $< -o $@

$(FUZZ_B)/obj/tests/%.o: tests/%.c $(TEST_HDR) $(LIB_HDR)
	@mkdir -p $(dir $@)
	$(FUZZ_CC) $(CPPFLAGS_ALL) -Itests/support $(FUZZ_CFLAGS) -fsanitize=fuzzer-no-link,$(FUZZ_SAN) -c $< -o $@

$(FUZZ_B)/libsrstream.a: $(FUZZ_LIB_OBJ)
	@rm -f $@
	ar rcs $@ $^

$(FUZZ_BIN): $(FUZZ_B)/fuzz_%: fuzz/fuzz_%.c fuzz/fuzz.h $(FUZZ_UTIL_OBJ) $(FUZZ_B)/libsrstream.a
	$(FUZZ_CC) $(CPPFLAGS_ALL) -Itests/support -Ifuzz $(FUZZ_CFLAGS) -fsanitize=fuzzer,$(FUZZ_SAN) \
	    -o $@ $< $(FUZZ_UTIL_OBJ) $(FUZZ_B)/libsrstream.a $(LDLIBS_ALL)

.PHONY: fuzz fuzz-build
# clang and its libFuzzer runtime come from Debian, installed like the rest.
fuzz-deps:
	@tools/install-deps.sh /usr/bin/clang:clang /usr/lib/llvm-14/lib/clang/14.0.6/lib/linux/libclang_rt.fuzzer-x86_64.a:libclang-rt-14-dev

fuzz-build: fuzz-deps $(FUZZ_BIN)

fuzz: fuzz-build
	@fuzz/run-fuzz.sh $(FUZZ_B) $(FUZZ_SECONDS) $(FUZZ_TARGETS)
