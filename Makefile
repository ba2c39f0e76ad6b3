# arpr: POSIX-make build. Outputs go to build/.
#   make              everything, warnings as errors
#   make run          render the shipped atrium scene to build/atrium.png
#   make run-instances  instances, refit and a cut-out filter: build/instances_NN.png
#   make test         the whole test suite (several builds), prints "N passed, N failed"
#   make bench        the paper's tables on ../shared/scenes (bench-quick: shipped scene)
#   make bench-one-ray  SINGLE's one-ray core against Embree's rtcIntersect1/rtcOccluded1
#   make bench-instances  two-level scenes against the merged mesh (bench/INSTANCES.md)
#   make bench-refit    arpr_scene_refit against a rebuild, moving objects (bench/REFIT.md)
#   make clean
# CC, CFLAGS and the SIMD back end are selectable:
#   make CC=clang SIMD=-DARPR_NO_SIMD CFLAGS="-O3 -g"

CC      ?= cc
CFLAGS  ?= -std=c99 -O2 -g
WARN    = -Wall -Wextra -Wpedantic -Werror
SIMD    ?= -msse2
INC     = -I. -Iexamples
LDLIBS  = -lm -lpthread
BUILD   = build
ALL_CFLAGS = $(CFLAGS) $(WARN) $(SIMD) $(INC)

EXAMPLES = $(BUILD)/minimal $(BUILD)/pathtrace $(BUILD)/pathtrace_stats $(BUILD)/instances
TOOLS    = $(BUILD)/gen_scenes
EXAMPLE_HEADERS = examples/obj.h examples/png.h examples/workloads.h

all: $(EXAMPLES) $(TOOLS) $(BUILD)/bench

$(BUILD):
	mkdir -p $(BUILD)

# ---- examples -------------------------------------------------------------
$(BUILD)/minimal: examples/minimal.c arpr.h | $(BUILD)
	$(CC) $(ALL_CFLAGS) -o $@ examples/minimal.c $(LDLIBS)

$(BUILD)/pathtrace: examples/pathtrace.c arpr.h $(EXAMPLE_HEADERS) | $(BUILD)
	$(CC) $(ALL_CFLAGS) -o $@ examples/pathtrace.c $(LDLIBS)

$(BUILD)/instances: examples/instances.c arpr.h examples/obj.h examples/png.h | $(BUILD)
	$(CC) $(ALL_CFLAGS) -o $@ examples/instances.c $(LDLIBS)

# the same path tracer with the traversal counters compiled in (for --stats)
$(BUILD)/pathtrace_stats: examples/pathtrace.c arpr.h $(EXAMPLE_HEADERS) | $(BUILD)
	$(CC) $(ALL_CFLAGS) -DARPR_STATS -o $@ examples/pathtrace.c $(LDLIBS)

# ---- scenes ---------------------------------------------------------------
$(BUILD)/gen_scenes: scenes/gen_scenes.c | $(BUILD)
	$(CC) $(ALL_CFLAGS) -o $@ scenes/gen_scenes.c $(LDLIBS)

# regenerates the shipped scenes (they are committed; this is how they were made)
scenes: $(BUILD)/gen_scenes
	$(BUILD)/gen_scenes scenes

run: $(BUILD)/pathtrace $(BUILD)/pathtrace_stats
	$(BUILD)/pathtrace scenes/atrium.obj --out $(BUILD)/atrium.png --res 640x480 --spp 4 --workload diffuse --bounces 2 --threads 2
	@echo "wrote $(BUILD)/atrium.png"

# instances of the shipped meshes, a moving ball (refit), cut-out leaves (filter)
run-instances: $(BUILD)/instances
	$(BUILD)/instances --frames 4 --out $(BUILD)/instances

# ---- tests ----------------------------------------------------------------
test:
	sh tests/run.sh

# mutation testing (not part of "make test" or CI): the one-line mutants of
# tests/mutate/mutants.txt, each on a copy of arpr.h; prints the kill rate
# and the survivors with the reason each is equivalent
mutate:
	sh tests/mutate/mutate.sh

# ---- bench ----------------------------------------------------------------
SCENES_DIR ?= $(shell if [ -d ../shared/scenes ]; then echo ../shared/scenes; else echo scenes; fi)

# build/bench times with the plain build of arpr.h; bench_stats.o is a private
# copy with the counters (-DARPR_STATS, Table 4 and figures, never timed) and
# bench_big.o one with ARPR_PACKET_MAX=4096 (packet sizes).
BENCH_CFLAGS = $(ALL_CFLAGS) -O3 -Ibench
BENCH_HEADERS = bench/bench.h bench/capture.h bench/timing.h bench/svg.h arpr.h $(EXAMPLE_HEADERS)
BENCH_RUN = --branching 2 --scenes-dir $(SCENES_DIR) --res 384x384 --bar-res 512x512 --repeats 3 --single-repeats 2 --render-repeats 1 --study-repeats 2
EMBREE_FOUND = $$(sh bench/embree-flags.sh found $(CC))

$(BUILD)/bench_stats.o: bench/bench_stats.c bench/bench.h arpr.h | $(BUILD)
	$(CC) $(BENCH_CFLAGS) -DARPR_STATS -c -o $@ bench/bench_stats.c

$(BUILD)/bench_big.o: bench/bench_big.c bench/bench.h arpr.h | $(BUILD)
	$(CC) $(BENCH_CFLAGS) -DARPR_PACKET_MAX=4096 -c -o $@ bench/bench_big.c

$(BUILD)/bench: bench/bench.c $(BENCH_HEADERS) $(BUILD)/bench_stats.o $(BUILD)/bench_big.o | $(BUILD)
	$(CC) $(BENCH_CFLAGS) -DBENCH_FLAGS='"$(CC) $(CFLAGS) $(WARN) $(SIMD) -O3"' \
	  -DBENCH_GIT="\"$$(git rev-parse --short HEAD 2>/dev/null)$$(git diff --quiet HEAD -- arpr.h 2>/dev/null || echo ' + uncommitted arpr.h changes')\"" -o $@ bench/bench.c \
	  $(BUILD)/bench_stats.o $(BUILD)/bench_big.o $(LDLIBS)

# the full bench (about 20 minutes here): writes bench/RESULTS.md and bench/figures/*.svg;
# runs bench-embree first when Embree is installed (nothing needs it)
bench: $(BUILD)/bench
	@if [ -n "$(EMBREE_FOUND)" ]; then $(MAKE) --no-print-directory bench-embree && \
	  $(BUILD)/bench $(BENCH_RUN) --out-md bench/RESULTS.md --svg-dir bench/figures --embree-md bench/EMBREE.md; \
	else echo "bench: Embree not installed: skipping bench-embree"; \
	  $(BUILD)/bench $(BENCH_RUN) --out-md bench/RESULTS.md --svg-dir bench/figures; fi

# the same bench with the widest back end of this machine (-march=native:
# AVX-512 here), built in build-native/: bench/RESULTS-avx512.md (+ EMBREE-avx512.md)
bench-wide:
	$(MAKE) --no-print-directory BUILD=build-native SIMD=-march=native build-native/bench
	@if [ -n "$(EMBREE_FOUND)" ]; then $(MAKE) --no-print-directory BUILD=build-native SIMD=-march=native build-native/bench_embree && \
	  build-native/bench_embree --scenes-dir $(SCENES_DIR) --res 512x512 --repeats 2 --out-md bench/EMBREE-avx512.md && \
	  build-native/bench $(BENCH_RUN) --out-md bench/RESULTS-avx512.md --svg-dir build-native/figures --embree-md bench/EMBREE-avx512.md; \
	else build-native/bench $(BENCH_RUN) --out-md bench/RESULTS-avx512.md --svg-dir build-native/figures; fi

# the shipped atrium at low resolution (under 2 minutes); output in build/
bench-quick: $(BUILD)/bench
	$(BUILD)/bench --quick --out-md $(BUILD)/RESULTS-quick.md --svg-dir $(BUILD)/figures-quick

# Embree 3 (or 4) on the same captured rays: built only when Embree is installed
# (pkg-config embree3/embree4, else the header <embree3/rtcore.h>: see bench/embree-flags.sh)
$(BUILD)/bench_embree: bench/bench_embree.c bench/embree-flags.sh $(BENCH_HEADERS) | $(BUILD)
	@if [ -z "$(EMBREE_FOUND)" ]; then echo "bench-embree: Embree is not installed (apt-get install libembree-dev)"; exit 1; fi
	$(CC) $(BENCH_CFLAGS) -DBENCH_FLAGS='"$(CC) $(CFLAGS) $(WARN) $(SIMD) -O3"' \
	  -DBENCH_EMBREE_VERSION=$$(sh bench/embree-flags.sh version $(CC)) $$(sh bench/embree-flags.sh cflags $(CC)) \
	  -o $@ bench/bench_embree.c $$(sh bench/embree-flags.sh libs $(CC)) $(LDLIBS)

bench-embree:
	@if [ -z "$(EMBREE_FOUND)" ]; then \
	  echo "bench-embree: Embree is not installed (no pkg-config embree3/embree4, no <embree3/rtcore.h>): nothing to do; apt-get install libembree-dev"; \
	else echo "bench-embree: using $(EMBREE_FOUND)"; $(MAKE) --no-print-directory $(BUILD)/bench_embree && \
	  $(BUILD)/bench_embree --scenes-dir $(SCENES_DIR) --res 512x512 --repeats 2 --out-md bench/EMBREE.md; fi

# SINGLE's one-ray core against Embree's per-ray calls, side by side per workload
# (bench_embree --one-ray): the default SSE build against Embree restricted to
# SSE4.2, then the -march=native build (AVX-512 here) against Embree's default;
# writes bench/EMBREE-one-ray.md and bench/EMBREE-one-ray-native.md
ONE_RAY_RUN = --one-ray --scenes-dir $(SCENES_DIR) --scenes conference,sponza --res 512x512 --repeats 3
bench-one-ray:
	@if [ -z "$(EMBREE_FOUND)" ]; then echo "bench-one-ray: Embree is not installed (apt-get install libembree-dev)"; exit 1; fi
	$(MAKE) --no-print-directory $(BUILD)/bench_embree
	$(BUILD)/bench_embree $(ONE_RAY_RUN) --isa sse4.2 --out-md bench/EMBREE-one-ray.md
	$(MAKE) --no-print-directory BUILD=build-native SIMD=-march=native build-native/bench_embree
	build-native/bench_embree $(ONE_RAY_RUN) --out-md bench/EMBREE-one-ray-native.md

.PHONY: bench-one-ray

# build times against Embree's, interleaved rounds in one process (bench_embree
# --builds): Conference, Sponza, Sibenik; writes bench/BUILD.md
bench-build:
	@if [ -z "$(EMBREE_FOUND)" ]; then echo "bench-build: Embree is not installed (apt-get install libembree-dev)"; exit 1; fi
	$(MAKE) --no-print-directory $(BUILD)/bench_embree
	$(BUILD)/bench_embree --builds 7 --scenes-dir $(SCENES_DIR) --scenes conference,sponza,sibenik --out-md bench/BUILD.md

.PHONY: bench-build

# two-level scenes against the same copies merged (bench/INSTANCES.md)
$(BUILD)/bench_instances: bench/instances.c arpr.h examples/obj.h | $(BUILD)
	$(CC) $(BENCH_CFLAGS) -o $@ bench/instances.c $(LDLIBS)

bench-instances: $(BUILD)/bench_instances
	$(BUILD)/bench_instances --scenes-dir $(SCENES_DIR) --res 256 --repeats 3

.PHONY: bench-instances

# moving objects: arpr_scene_refit against a rebuild (seconds) and the trace
# speed of refitted against rebuilt trees (bench/REFIT.md holds a run)
$(BUILD)/bench_refit: bench/bench_refit.c arpr.h examples/obj.h | $(BUILD)
	$(CC) $(BENCH_CFLAGS) -o $@ bench/bench_refit.c $(LDLIBS)

bench-refit: $(BUILD)/bench_refit
	$(BUILD)/bench_refit --scenes-dir $(SCENES_DIR) --scenes sponza,conference --res 512x512 --repeats 3

.PHONY: bench-refit

# ---- accuracy ----------------------------------------------------------------
# make bench-accuracy: speed against accuracy per knob (markdown on stdout,
# bench/figures/accuracy.svg); bench-accuracy-quick: shipped scenes, small;
# bench-big: the optional 10M-triangle build (time and memory), BIG_TRIS=N
BIG_TRIS ?= 10000000
$(BUILD)/bench_accuracy: bench/accuracy.c arpr.h $(EXAMPLE_HEADERS) | $(BUILD)
	$(CC) $(ALL_CFLAGS) -O3 -o $@ bench/accuracy.c $(LDLIBS)

bench-accuracy: $(BUILD)/bench_accuracy
	mkdir -p bench/figures
	$(BUILD)/bench_accuracy --scenes-dir $(SCENES_DIR) --reps 5 --svg bench/figures/accuracy.svg

bench-accuracy-quick: $(BUILD)/bench_accuracy
	$(BUILD)/bench_accuracy --quick --svg $(BUILD)/accuracy-quick.svg

$(BUILD)/big_scene: bench/big_scene.c arpr.h | $(BUILD)
	$(CC) $(ALL_CFLAGS) -O3 -o $@ bench/big_scene.c $(LDLIBS)

bench-big: $(BUILD)/big_scene
	$(BUILD)/big_scene $(BIG_TRIS)

# make bench-tbound: the price of the triangle test's |t| > dt rule, against
# the release before it (2affcc1's arpr.h, taken from git into build/)
$(BUILD)/arpr_prev.h: | $(BUILD)
	git show 2affcc1:arpr.h > $@

$(BUILD)/bench_tbound: bench/tbound.c bench/tbound_prev.c $(BUILD)/arpr_prev.h arpr.h $(EXAMPLE_HEADERS) | $(BUILD)
	$(CC) $(CFLAGS) -Wall -Wextra $(SIMD) -O3 -I$(BUILD) -c -o $(BUILD)/tbound_prev.o bench/tbound_prev.c
	$(CC) $(ALL_CFLAGS) -O3 -o $@ bench/tbound.c $(BUILD)/tbound_prev.o $(LDLIBS)

bench-tbound: $(BUILD)/bench_tbound
	$(BUILD)/bench_tbound $(SCENES_DIR)/conference/conference.obj $(SCENES_DIR)/sponza/sponza.obj --reps 5 --res 256

.PHONY: bench-accuracy bench-accuracy-quick bench-big bench-tbound

# ---- fuzz --------------------------------------------------------------------
# make fuzz: libFuzzer (clang) on the OBJ loader and on scene creation +
# tracing, FUZZ_SECONDS each; corpora in build/fuzz/, crashes written there
# (copy each to tests/fuzz/regressions/ as obj-NAME or scene-NAME: the test
# test_accuracy_fuzz_regressions replays them). Known arpr.h bugs are
# skipped by -DFZ_SKIP_KNOWN_BUGS (see tests/fuzz/fuzz_targets.h).
FUZZ_SECONDS ?= 60
FUZZ_CC ?= clang
FUZZ_CFLAGS = -std=c99 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all \
  -DFZ_SKIP_KNOWN_BUGS $(WARN) -I. -Iexamples
FUZZ_RUN = -max_total_time=$(FUZZ_SECONDS) -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix=$(BUILD)/fuzz/

$(BUILD)/fuzz_obj: tests/fuzz/fuzz_obj.c tests/fuzz/fuzz_targets.h arpr.h examples/obj.h | $(BUILD)
	$(FUZZ_CC) $(FUZZ_CFLAGS) -o $@ tests/fuzz/fuzz_obj.c $(LDLIBS)

$(BUILD)/fuzz_scene: tests/fuzz/fuzz_scene.c tests/fuzz/fuzz_targets.h arpr.h examples/obj.h | $(BUILD)
	$(FUZZ_CC) $(FUZZ_CFLAGS) -o $@ tests/fuzz/fuzz_scene.c $(LDLIBS)

fuzz: $(BUILD)/fuzz_obj $(BUILD)/fuzz_scene
	mkdir -p $(BUILD)/fuzz/obj $(BUILD)/fuzz/scene
	$(BUILD)/fuzz_obj $(FUZZ_RUN) $(BUILD)/fuzz/obj tests/fuzz/corpus/obj
	$(BUILD)/fuzz_scene $(FUZZ_RUN) $(BUILD)/fuzz/scene tests/fuzz/corpus/scene tests/fuzz/regressions

.PHONY: fuzz

clean:
	rm -rf $(BUILD)

.PHONY: all run run-instances test mutate bench bench-wide bench-quick bench-embree clean scenes
