# fibflow -- build, test, demo, install.  See README.md.
#
#   make demo        run the embedded default scene -> out/demo.h5 (+ out/demo.vtu.series for ParaView)
#   make check       build and run every suite (unit, physics, CLI, scripts)
#   make check-faults  the fault-injection suite alone (under 3 minutes)
#   make deps        install missing Debian/pip packages (as root) or print the command
#   make all         libfibflow.a, libfibflow.so, fibflow, fibflow-sweep
#   make install     PREFIX=/usr/local DESTDIR=  (library, headers, fibflow.pc, programs,
#                    manual pages, doc/)
#   make valgrind    unit suites under valgrind
#   make clean
# Switches: SANITIZE=1 (ASan+UBSan, build/sanitize), WERROR=1.

VERSION     := 0.1.0
SOMAJOR     := 0
PREFIX      ?= /usr/local
prefix      ?= $(PREFIX)
LIBDIR      ?= $(prefix)/lib
INCDIR      ?= $(prefix)/include
BINDIR      ?= $(prefix)/bin
PKGCONFIGDIR ?= $(LIBDIR)/pkgconfig
MANDIR      ?= $(prefix)/share/man
DOCDIR      ?= $(prefix)/share/doc/fibflow

SANITIZE ?= 0
WERROR   ?= 0
ifeq ($(SANITIZE),1)
CONFIG   := sanitize
OPTFLAGS := -O1 -g -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined
SANLDFLAGS := -fsanitize=address,undefined
else
CONFIG   := release
OPTFLAGS := -O2 -g
SANLDFLAGS :=
endif
BUILD    ?= build/$(CONFIG)
# The one place scripts and tests find the program.
FIBFLOW  := $(BUILD)/fibflow
FIBFLOW_SWEEP := $(BUILD)/fibflow-sweep

CC       ?= cc
PYTHON   ?= python3
WARN     := -Wall -Wextra -Wpedantic
ifeq ($(WERROR),1)
WARN     += -Werror
endif
# The HDF5 flavour is named explicitly: the sweep needs MPI, and serial and
# openmpi libhdf5 must never meet in one process.
# libinih: the scene-file reader (lib/ini.c, fib_ini.h).
PKGS       := gsl lapacke openblas hdf5-openmpi inih
PKGS_TEST  := $(PKGS) check
PKG_CFLAGS  = $(shell pkg-config --cflags $(PKGS) check)
PKG_LIBS    = $(shell pkg-config --libs $(PKGS))
PKG_LIBS_TEST = $(shell pkg-config --libs $(PKGS_TEST))

# OpenMP: the pair passes' threads (fib_mobility_set_threads, run.threads).
ALL_CFLAGS   = -std=c99 -fopenmp $(OPTFLAGS) $(WARN) $(CFLAGS)
ALL_CPPFLAGS = -Iinclude -Ilib -I$(BUILD) -D_POSIX_C_SOURCE=200809L $(PKG_CFLAGS) $(CPPFLAGS)
ALL_LDFLAGS  = -fopenmp $(SANLDFLAGS) $(LDFLAGS)

LIB_SRC  := $(sort $(wildcard lib/*.c))
DRV_COMMON := driver/driver_util.c
TEST_SRC := $(sort $(wildcard tests/check_*.c))
LIB_OBJ  := $(LIB_SRC:%.c=$(BUILD)/%.o)
PIC_OBJ  := $(LIB_SRC:%.c=$(BUILD)/pic/%.o)
# The fused pair passes, compiled once more per vector instruction set
# (lib/pair_kernels.c; lib/isa.c picks one at run time).  The plain object is
# the scalar reference: generic x86-64, no FMA contraction (-std=c99).
ISA_VARIANTS := avx2 avx512
# AVX2 has 16 vector registers and the wall iterations spill: register-pressure
# aware scheduling makes them 14-29 % faster (doc/performance.md); AVX-512 (32
# registers) gains nothing from it.  Unrolling gains 2-10 % on the wall passes
# of both (the loop overhead of short rows).
ISA_FLAGS_avx2   := -mavx2 -mfma -ffp-contract=fast -fschedule-insns -fsched-pressure -funroll-loops \
  -DFIB_ISA_AVX2
ISA_FLAGS_avx512 := -mavx512f -mavx512dq -mavx512vl -mfma -mprefer-vector-width=512 \
  -ffp-contract=fast -funroll-loops -DFIB_ISA_AVX512
LIB_OBJ  += $(ISA_VARIANTS:%=$(BUILD)/lib/pair_kernels_%.o) $(ISA_VARIANTS:%=$(BUILD)/lib/slit_kernels_%.o)
PIC_OBJ  += $(ISA_VARIANTS:%=$(BUILD)/pic/lib/pair_kernels_%.o) $(ISA_VARIANTS:%=$(BUILD)/pic/lib/slit_kernels_%.o)
# Vectorised loops: `omp simd` pragmas, sqrt without errno.
KERNEL_FLAGS := -fopenmp-simd -fno-math-errno
DRV_OBJ  := $(DRV_COMMON:%.c=$(BUILD)/%.o)
TESTS    := $(TEST_SRC:tests/%.c=$(BUILD)/tests/%)
# Test helper programs (not suites; run by the script tests, e.g. tests/test_lub_numpy.py).
UTIL_SRC := $(sort $(wildcard tests/util_*.c))
UTILS    := $(UTIL_SRC:tests/%.c=$(BUILD)/tests/%)
BENCH_SRC := $(sort $(wildcard tests/bench_*.c))
BENCHES  := $(BENCH_SRC:tests/%.c=$(BUILD)/bench/%)
STATIC   := $(BUILD)/libfibflow.a
# Manual pages, and the documentation installed as share/doc/fibflow/{README.md,doc/*.md}
# (the same relative links as in the source tree; doc/README.md is the index).
MANPAGES := doc/fibflow.1 doc/fibflow-sweep.1
DOCS     := $(sort $(wildcard doc/*.md))
SHARED   := $(BUILD)/libfibflow.so.$(VERSION)

.PHONY: all check check-run check-faults demo deps install uninstall valgrind clean bench tests
.DEFAULT_GOAL := all
# No built-in "program from object" rule: with it make tries to remake the
# dependency files pair_kernels_avx2.d from pair_kernels_avx2.d.o.
%: %.o
.SECONDARY:

all: $(STATIC) $(SHARED) $(FIBFLOW) $(FIBFLOW_SWEEP)

# Rebuild everything when the compiler or flags change (one stamp per build dir).
FLAGS_NOW := $(CC) $(OPTFLAGS) $(WARN) $(CFLAGS) $(CPPFLAGS) $(LDFLAGS)
ifneq ($(FLAGS_NOW),$(shell cat $(BUILD)/flags 2>/dev/null))
$(shell mkdir -p $(BUILD) && echo '$(FLAGS_NOW)' > $(BUILD)/flags)
endif
# The git revision, rewritten only when it changes.
GITREV := $(shell git describe --always --dirty 2>/dev/null || echo unknown)
ifneq ($(GITREV),$(shell sed -n 's/^#define FIB_GIT_REV "\(.*\)"/\1/p' $(BUILD)/fib_gitrev.h 2>/dev/null))
$(shell mkdir -p $(BUILD) && echo '#define FIB_GIT_REV "$(GITREV)"' > $(BUILD)/fib_gitrev.h)
endif

$(BUILD)/%.o: %.c $(BUILD)/flags
	@mkdir -p $(dir $@)
	$(CC) $(ALL_CPPFLAGS) $(ALL_CFLAGS) -MMD -MP -c $< -o $@

$(BUILD)/pic/%.o: %.c $(BUILD)/flags
	@mkdir -p $(dir $@)
	$(CC) $(ALL_CPPFLAGS) $(ALL_CFLAGS) -fPIC -MMD -MP -c $< -o $@

$(BUILD)/lib/pair_kernels.o $(BUILD)/pic/lib/pair_kernels.o: ALL_CFLAGS += $(KERNEL_FLAGS)
$(BUILD)/lib/slit_kernels.o $(BUILD)/pic/lib/slit_kernels.o: ALL_CFLAGS += $(KERNEL_FLAGS)

# lib/slit_kernels.c (the rpy-slit pass's loops) per instruction set, as pair_kernels.
$(BUILD)/lib/slit_kernels_%.o: lib/slit_kernels.c $(BUILD)/flags
	@mkdir -p $(dir $@)
	$(CC) $(ALL_CPPFLAGS) $(ALL_CFLAGS) $(KERNEL_FLAGS) $(ISA_FLAGS_$*) -MMD -MP -c $< -o $@

$(BUILD)/pic/lib/slit_kernels_%.o: lib/slit_kernels.c $(BUILD)/flags
	@mkdir -p $(dir $@)
	$(CC) $(ALL_CPPFLAGS) $(ALL_CFLAGS) $(KERNEL_FLAGS) $(ISA_FLAGS_$*) -fPIC -MMD -MP -c $< -o $@

$(BUILD)/lib/pair_kernels_%.o: lib/pair_kernels.c $(BUILD)/flags
	@mkdir -p $(dir $@)
	$(CC) $(ALL_CPPFLAGS) $(ALL_CFLAGS) $(KERNEL_FLAGS) $(ISA_FLAGS_$*) -MMD -MP -c $< -o $@

$(BUILD)/pic/lib/pair_kernels_%.o: lib/pair_kernels.c $(BUILD)/flags
	@mkdir -p $(dir $@)
	$(CC) $(ALL_CPPFLAGS) $(ALL_CFLAGS) $(KERNEL_FLAGS) $(ISA_FLAGS_$*) -fPIC -MMD -MP -c $< -o $@

# The archive is rebuilt from scratch: `ar r` keeps members of objects that no
# longer exist, and members are named by basename.
$(STATIC): $(LIB_OBJ)
	rm -f $@
	$(AR) rcs $@ $^

$(SHARED): $(PIC_OBJ)
	$(CC) -shared -Wl,-soname,libfibflow.so.$(SOMAJOR) $(ALL_LDFLAGS) -o $@ $^ $(PKG_LIBS) -lm
	ln -sf libfibflow.so.$(VERSION) $(BUILD)/libfibflow.so.$(SOMAJOR)
	ln -sf libfibflow.so.$(SOMAJOR) $(BUILD)/libfibflow.so

$(FIBFLOW): $(BUILD)/driver/fibflow.o $(DRV_OBJ) $(STATIC)
	$(CC) $(ALL_LDFLAGS) -o $@ $^ $(PKG_LIBS) -lm

$(BUILD)/tests/%: $(BUILD)/tests/%.o $(STATIC)
	$(CC) $(ALL_LDFLAGS) -o $@ $^ $(PKG_LIBS_TEST) -lm

# The sweep program: MPI lives only here (mpi.h comes with hdf5-openmpi's cflags).
SWEEP_OBJ := $(BUILD)/driver/sweep.o
# The program's own files (driver/fibflow_sweep.c says which holds what).
SWEEP_PROG_OBJ := $(patsubst %.c,$(BUILD)/%.o,driver/fibflow_sweep.c driver/sweep_cli.c \
  driver/sweep_agree.c driver/sweep_wire.c driver/sweep_farm.c driver/sweep_file.c driver/sweep_dry.c)
$(FIBFLOW_SWEEP): $(SWEEP_PROG_OBJ) $(SWEEP_OBJ) $(DRV_OBJ) $(STATIC)
	$(CC) $(ALL_LDFLAGS) -o $@ $^ $(PKG_LIBS) $(shell pkg-config --libs ompi-c) -lm

# The sweep-expansion test links the MPI-free sweep module and the INI reader.
$(BUILD)/tests/check_sweep: $(BUILD)/tests/check_sweep.o $(SWEEP_OBJ) $(DRV_OBJ) $(STATIC)
	$(CC) $(ALL_LDFLAGS) -o $@ $^ $(PKG_LIBS_TEST) -lm

$(UTILS): $(BUILD)/tests/util_%: $(BUILD)/tests/util_%.o $(STATIC)
	$(CC) $(ALL_LDFLAGS) -o $@ $^ $(PKG_LIBS) -lm

tests: $(TESTS) $(UTILS) $(FIBFLOW) $(FIBFLOW_SWEEP) $(SHARED)

# Benchmarks (measurements, not tests): results under out/bench/.
$(BUILD)/bench/%: $(BUILD)/tests/%.o $(STATIC)
	@mkdir -p $(dir $@)
	$(CC) $(ALL_LDFLAGS) -o $@ $^ $(PKG_LIBS) -lm

bench:
	@$(MAKE) --no-print-directory deps
	@$(MAKE) --no-print-directory $(BENCHES) $(FIBFLOW)
	@mkdir -p out/bench
	@echo "machine: $$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $$(nproc) cores"
	OPENBLAS_NUM_THREADS=1 $(BUILD)/bench/bench_velocity | tee out/bench/velocity.csv
	@# Flops per evaluation counted under callgrind (a few minutes), then the rate.
	$(PYTHON) scripts/bench_flops.py out/bench/velocity.csv --bench $(BUILD)/bench/bench_velocity
	@# The pair kernels: pairs per second per rung, ISA variant and thread count,
	@# and this machine's FMA peak (the README's performance table).
	$(BUILD)/bench/bench_peak | tee out/bench/peak.csv
	$(PYTHON) scripts/bench_pairs.py $(BUILD)/bench/bench_pairs --out out/bench/pairs.md
	@# Run cost against N, explicit against implicit steppers (several fibers).
	$(PYTHON) scripts/bench_growth.py --fibflow $(FIBFLOW) --out out/bench/growth.md
	@# The speed/accuracy trade: its scenes are independent, so two processes
	@# (one per core; each times its own CPU), then one merged table.
	OPENBLAS_NUM_THREADS=1 $(BUILD)/bench/bench_trade --scenes=default --out=out/bench/trade-1.csv & p=$$!; \
	OPENBLAS_NUM_THREADS=1 $(BUILD)/bench/bench_trade --scenes=near-wall,stiff --out=out/bench/trade-2.csv; b=$$?; \
	wait $$p; a=$$?; test $$a = 0 && test $$b = 0
	$(PYTHON) scripts/bench_trade.py out/bench/trade-1.csv out/bench/trade-2.csv --out-dir out/bench
	@# The ladder: every rung on three scenes, model errors against lub (two runs at a time).
	OPENBLAS_NUM_THREADS=1 $(PYTHON) scripts/bench_ladder.py --fibflow $(FIBFLOW) --out-dir out/bench
	@# The multipole rung per order on the seed fiber in unbounded shear, against HYDROLIB (~12 min).
	OPENBLAS_NUM_THREADS=1 $(PYTHON) scripts/bench_multipole.py --fibflow $(FIBFLOW) --out-dir out/bench

# check: install what is missing first, then build and run every suite.
check:
	@$(MAKE) --no-print-directory deps
	@$(MAKE) --no-print-directory check-run

# Under SANITIZE=1 the long physics cases (tag "long") are skipped; the plain run skips nothing.
check-run: tests
	@FIBFLOW=$(FIBFLOW) FIBFLOW_SWEEP=$(FIBFLOW_SWEEP) BUILD=$(BUILD) SANITIZE=$(SANITIZE) PYTHON=$(PYTHON) \
	  sh tests/run-suites $(TESTS)

# The fault-injection cases alone (kill -9, full disks, concurrent writers,
# odd paths: tests/fault-inject.sh with tests/cli-output.sh and mpi-output.sh).
check-faults: tests
	@FIBFLOW=$(FIBFLOW) FIBFLOW_SWEEP=$(FIBFLOW_SWEEP) SANITIZE=$(SANITIZE) PYTHON=$(PYTHON) FAULT_ALL=1 \
	  sh tests/fault-inject.sh

demo:
	@$(MAKE) --no-print-directory deps
	@$(MAKE) --no-print-directory all
	@mkdir -p out
	$(FIBFLOW) -o out/demo.h5
	$(PYTHON) scripts/fibflow_vtk.py out/demo.h5 --force

deps:
	@sh .ci/deps

valgrind: tests
	@set -e; for t in $(TESTS); do \
	  echo "valgrind $$t"; \
	  CK_FORK=no CK_EXCLUDE_TAGS="long fork" CK_TIMEOUT_MULTIPLIER=50 \
	    valgrind -q --error-exitcode=1 --leak-check=full --errors-for-leak-kinds=definite \
	    $$t; \
	done

# Programs linked against a PREFIX install find the shared library without
# LD_LIBRARY_PATH: the .pc's Libs carry -Wl,-rpath,LIBDIR, except for PREFIX=/usr
# (the dynamic linker's own directories).  RPATH=0 leaves it out.
RPATH ?= $(if $(filter /usr,$(prefix)),0,1)
comma := ,
PC_RPATH_FLAG := $(if $(filter 1,$(RPATH)), -Wl$(comma)-rpath$(comma)$${libdir})

$(BUILD)/fibflow.pc: Makefile
	@mkdir -p $(BUILD)
	printf '%s\n' 'prefix=$(prefix)' 'libdir=$(LIBDIR)' 'includedir=$(INCDIR)' '' \
	  'Name: fibflow' 'Description: Flexible fibers in Stokes flow between walls' \
	  'Version: $(VERSION)' 'Requires: gsl hdf5-openmpi' 'Requires.private: lapacke openblas inih' \
	  'Libs: -L$${libdir}$(PC_RPATH_FLAG) -lfibflow' 'Libs.private: -lgomp -lm' 'Cflags: -I$${includedir}' > $@

# The .pc is generated at install time so it records the install PREFIX.
install: all
	@rm -f $(BUILD)/fibflow.pc
	@$(MAKE) --no-print-directory $(BUILD)/fibflow.pc
	install -d $(DESTDIR)$(LIBDIR) $(DESTDIR)$(INCDIR) $(DESTDIR)$(BINDIR) $(DESTDIR)$(PKGCONFIGDIR)
	install -m 644 $(STATIC) $(DESTDIR)$(LIBDIR)/
	install -m 755 $(SHARED) $(DESTDIR)$(LIBDIR)/
	ln -sf libfibflow.so.$(VERSION) $(DESTDIR)$(LIBDIR)/libfibflow.so.$(SOMAJOR)
	ln -sf libfibflow.so.$(SOMAJOR) $(DESTDIR)$(LIBDIR)/libfibflow.so
	install -m 644 include/fib*.h $(DESTDIR)$(INCDIR)/
	install -m 644 $(BUILD)/fibflow.pc $(DESTDIR)$(PKGCONFIGDIR)/
	install -m 755 $(FIBFLOW) $(DESTDIR)$(BINDIR)/
	install -m 755 $(FIBFLOW_SWEEP) $(DESTDIR)$(BINDIR)/
	install -d $(DESTDIR)$(MANDIR)/man1 $(DESTDIR)$(DOCDIR)/doc
	install -m 644 $(MANPAGES) $(DESTDIR)$(MANDIR)/man1/
	install -m 644 README.md $(DESTDIR)$(DOCDIR)/
	install -m 644 $(DOCS) $(DESTDIR)$(DOCDIR)/doc/

uninstall:
	rm -f $(DESTDIR)$(LIBDIR)/libfibflow.a $(DESTDIR)$(LIBDIR)/libfibflow.so \
	  $(DESTDIR)$(LIBDIR)/libfibflow.so.$(SOMAJOR) $(DESTDIR)$(LIBDIR)/libfibflow.so.$(VERSION) \
	  $(DESTDIR)$(PKGCONFIGDIR)/fibflow.pc $(DESTDIR)$(BINDIR)/fibflow \
	  $(DESTDIR)$(BINDIR)/fibflow-sweep
	rm -f $(addprefix $(DESTDIR)$(MANDIR)/man1/,$(notdir $(MANPAGES)))
	rm -f $(DESTDIR)$(DOCDIR)/README.md $(addprefix $(DESTDIR)$(DOCDIR)/doc/,$(notdir $(DOCS)))
	-rmdir $(DESTDIR)$(DOCDIR)/doc $(DESTDIR)$(DOCDIR) 2>/dev/null
	rm -f $(addprefix $(DESTDIR)$(INCDIR)/,$(notdir $(wildcard include/fib*.h)))

clean:
	rm -rf build out

-include $(LIB_OBJ:.o=.d) $(PIC_OBJ:.o=.d) $(DRV_OBJ:.o=.d) $(BUILD)/driver/fibflow.d \
  $(TESTS:=.d) $(SWEEP_PROG_OBJ:.o=.d) $(SWEEP_OBJ:.o=.d)

# The seed study's figures: `make paper` (full series) and `make paper-quick`
# (fewer, shorter runs through the same pipeline).  RUNG selects the rung,
# PAPER_NP the number of MPI ranks.
RUNG     ?= rpy-wall2
PAPER_NP ?= 2
.PHONY: paper paper-quick
paper paper-quick:
	@$(MAKE) --no-print-directory deps
	@$(MAKE) --no-print-directory all
	@sh scripts/paper.sh $(if $(filter paper-quick,$@),quick,full) $(RUNG) $(PAPER_NP) $(BUILD)/fibflow-sweep
