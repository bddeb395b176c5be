# srstream -- build, test, install.
#   make            library (static + shared) and the srstream CLI
#   make test       installs missing Debian packages (as root), builds, runs the
#                   whole suite, then again under AddressSanitizer+UBSan
#   make bench      benchmarks (figures printed, not asserted)
#   make install    PREFIX=/usr/local DESTDIR=
#   make demo       build, generate the default mesh, run srstream analyze on it

VERSION_MAJOR := $(shell sed -n 's/^\#define SRS_VERSION_MAJOR \([0-9]*\)/\1/p' include/srstream.h)
VERSION       := $(shell sed -n 's/^\#define SRS_VERSION_STRING "\(.*\)"/\1/p' include/srstream.h)
PREFIX  ?= /usr/local
DESTDIR ?=
B       ?= build

CC      ?= cc
CXX     ?= c++
OPT     ?= -O2
WARN    := -std=c11 -Wall -Wextra -Werror -Wshadow -Wstrict-prototypes
CPPFLAGS_ALL := -Iinclude -Isrc -D_GNU_SOURCE -DSRS_BUILDING
CFLAGS_ALL   := $(WARN) $(OPT) -g -fPIC -fvisibility=hidden -pthread -ffp-contract=off $(CFLAGS)
LDLIBS_ALL   := -lzstd -lxxhash -lm -pthread $(LDLIBS)

# `make mpi` (MPI=1): the same CLI built with mpicc, the MPI transport of
# src/pass/ranks_mpi.c compiled in (docs/guide/MPI.md).
MPI     ?=
ifeq ($(MPI),1)
CC           := mpicc
CPPFLAGS_ALL += -DSRS_WITH_MPI
endif

LIB_SRC  := $(sort $(wildcard src/*/*.c))
LIB_HDR  := $(wildcard src/*/*.h)
LIB_OBJ  := $(LIB_SRC:src/%.c=$(B)/obj/%.o)
CLI_SRC  := $(sort $(wildcard tools/srstream*.c tools/cli_*.c tools/cmd_*.c))
CLI_OBJ  := $(CLI_SRC:tools/%.c=$(B)/obj/tools/%.o)
# Unit tests live in tests/<stage>/ (the folders of src/); their binaries
# all go to $(B)/tests/, beside the oracles they call.
TEST_SRC := $(sort $(wildcard tests/*/test_*.c))
TEST_BIN := $(addprefix $(B)/tests/,$(notdir $(TEST_SRC:.c=)))
TEST_HDR := $(wildcard tests/support/*.h)
TESTLIB_SRC := $(sort $(wildcard tests/support/util_*.c))
TESTLIB_OBJ := $(TESTLIB_SRC:tests/%.c=$(B)/obj/tests/%.o)

SONAME := libsrstream.so.$(VERSION_MAJOR)

# Debian packages the build and the tests need (header file -> package).
DEPS_BUILD := /usr/include/zstd.h:libzstd-dev /usr/include/xxhash.h:libxxhash-dev \
              /usr/bin/pkg-config:pkg-config
DEPS_MPI   := /usr/bin/mpicc:libopenmpi-dev /usr/bin/mpirun:openmpi-bin
# the benchmarks: GNU time, callgrind's instruction counts, Draco for bench-rd,
# Embree 3 for bench/embree_vs_bvh.c (the library does not link it)
DEPS_BENCH := /usr/bin/time:time /usr/bin/valgrind:valgrind /usr/bin/draco_encoder:draco \
              /usr/include/embree3/rtcore.h:libembree-dev
DEPS_TEST  := /usr/include/OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh:libopenmesh-dev \
              /usr/include/glpk.h:libglpk-dev /usr/bin/g++:g++ /usr/lib/python3.11/json/__init__.py:python3 /usr/lib/x86_64-linux-gnu/libtsan.so.2:libtsan2 /usr/lib/x86_64-linux-gnu/libasan.so.8:libasan8 \
              $(DEPS_MPI) /usr/bin/time:time /usr/bin/draco_encoder:draco

.PHONY: all lib cli deps deps-test test check test-fast test-san bench bench-rd install uninstall clean demo tests oracles mpi deps-mpi deps-bench
all: deps lib cli

lib: $(B)/libsrstream.a $(B)/$(SONAME)
cli: $(B)/srstream

# Installs what is missing, once: as root through apt-get, otherwise it
# names the packages and stops.
deps:
	@tools/install-deps.sh $(DEPS_BUILD)
deps-test:
	@tools/install-deps.sh $(DEPS_BUILD) $(DEPS_TEST)
deps-mpi:
	@tools/install-deps.sh $(DEPS_BUILD) $(DEPS_MPI)
deps-bench:
	@tools/install-deps.sh $(DEPS_BUILD) $(DEPS_BENCH)

# build-mpi/srstream: run it as `mpirun -n P build-mpi/srstream analyze ...`
mpi: deps-mpi
	@$(MAKE) --no-print-directory B=build-mpi MPI=1 cli

$(B)/obj/%.o: src/%.c $(LIB_HDR) include/srstream.h
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS_ALL) $(CFLAGS_ALL) -c $< -o $@

$(B)/obj/tools/%.o: tools/%.c $(wildcard tools/*.h) $(LIB_HDR) include/srstream.h
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS_ALL) -Itools $(CFLAGS_ALL) -c $< -o $@

$(B)/obj/tests/%.o: tests/%.c $(TEST_HDR) $(LIB_HDR) include/srstream.h
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS_ALL) -Itests/support $(CFLAGS_ALL) -c $< -o $@

$(B)/libsrstream.a: $(LIB_OBJ)
	@rm -f $@
	ar rcs $@ $^

$(B)/$(SONAME): $(LIB_OBJ)
	$(CC) -shared -Wl,-soname,$(SONAME) $(CFLAGS_ALL) -o $@ $^ $(LDLIBS_ALL)
	ln -sf $(SONAME) $(B)/libsrstream.so

$(B)/srstream: $(CLI_OBJ) $(B)/libsrstream.a
	$(CC) $(CFLAGS_ALL) -o $@ $(CLI_OBJ) $(B)/libsrstream.a $(LDLIBS_ALL)

define test_rule
$(B)/tests/$(notdir $(1:.c=)): $(B)/obj/$(1:.c=.o) $(TESTLIB_OBJ) $(B)/libsrstream.a
	@mkdir -p $$(dir $$@)
	$$(CC) $$(CFLAGS_ALL) -o $$@ $$< $$(TESTLIB_OBJ) $$(B)/libsrstream.a $$(LDLIBS_ALL) $$(TEST_LDLIBS_$(notdir $(1:.c=)))
endef
$(foreach t,$(TEST_SRC),$(eval $(call test_rule,$(t))))

TEST_LDLIBS_test_lad := -lglpk

# Test oracles in C++ (OpenMesh).
$(B)/tests/oracle_openmesh: tests/oracle/oracle_openmesh.cpp
	@mkdir -p $(dir $@)
	$(CXX) -std=c++17 -O2 -o $@ $< -lOpenMeshCore -lOpenMeshTools

oracles: $(if $(wildcard tests/oracle/oracle_openmesh.cpp),$(B)/tests/oracle_openmesh)
tests: lib cli $(TEST_BIN) oracles

# The whole suite: plain build, then the sanitizer build, one summary line.
test: deps-test
	@$(MAKE) --no-print-directory tests
	@if command -v mpicc >/dev/null 2>&1; then $(MAKE) --no-print-directory B=build-mpi MPI=1 cli; fi
	@$(MAKE) --no-print-directory B=build-san OPT="-O1 -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all" tests
	@tools/run-tests.sh build build-san
check: test

test-fast: tests
	@tools/run-tests.sh $(B)

bench: all deps-bench
	@bench/run.sh $(B)

bench-rd: all deps-bench
	@sh bench/bench_rd.sh
	@sh bench/bench_rd_equal.sh
	@sh bench/bench_rd_auto.sh
	@sh bench/bench_remesh_rd.sh

demo: all
	@tools/demo.sh $(B)

install: all
	install -d $(DESTDIR)$(PREFIX)/include $(DESTDIR)$(PREFIX)/lib/pkgconfig $(DESTDIR)$(PREFIX)/bin
	install -m 644 include/srstream.h $(DESTDIR)$(PREFIX)/include/
	install -m 644 $(B)/libsrstream.a $(DESTDIR)$(PREFIX)/lib/
	install -m 755 $(B)/$(SONAME) $(DESTDIR)$(PREFIX)/lib/
	ln -sf $(SONAME) $(DESTDIR)$(PREFIX)/lib/libsrstream.so
	install -m 755 $(B)/srstream $(DESTDIR)$(PREFIX)/bin/
	sed -e 's|@PREFIX@|$(PREFIX)|g' -e 's|@VERSION@|$(VERSION)|g' tools/srstream.pc.in \
	    > $(DESTDIR)$(PREFIX)/lib/pkgconfig/srstream.pc
	if [ -f docs/guide/srstream.1 ]; then install -d $(DESTDIR)$(PREFIX)/share/man/man1; \
	    install -m 644 docs/guide/srstream.1 $(DESTDIR)$(PREFIX)/share/man/man1/; fi

uninstall:
	rm -f $(DESTDIR)$(PREFIX)/include/srstream.h $(DESTDIR)$(PREFIX)/lib/libsrstream.* \
	      $(DESTDIR)$(PREFIX)/lib/pkgconfig/srstream.pc $(DESTDIR)$(PREFIX)/bin/srstream \
	      $(DESTDIR)$(PREFIX)/share/man/man1/srstream.1

clean:
	rm -rf build build-san build-*

include fuzz/fuzz.mk
