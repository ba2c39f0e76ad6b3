# arpr: POSIX-make build. Outputs go to build/.
#   make              everything, warnings as errors
#   make run          render the shipped atrium scene to build/atrium.png
#   make test         the whole test suite (several builds), prints "N passed, N failed"
#   make bench        the paper's tables on ../shared/scenes (bench-quick: shipped scene)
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

EXAMPLES = $(BUILD)/minimal $(BUILD)/pathtrace $(BUILD)/pathtrace_stats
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

# the same path tracer with the traversal counters compiled in (for --stats)
$(BUILD)/pathtrace_stats: examples/pathtrace.c arpr.h $(EXAMPLE_HEADERS) | $(BUILD)
	$(CC) $(ALL_CFLAGS) -DARPR_STATS -o $@ examples/pathtrace.c $(LDLIBS)

# ---- scenes ---------------------------------------------------------------
$(BUILD)/gen_scenes: scenes/gen_scenes.c | $(BUILD)
	$(CC) $(ALL_CFLAGS) -o $@ scenes/gen_scenes.c $(LDLIBS)

# regenerates the shipped scenes (they are committed; this is how they were made)
scenes: $(BUILD)/gen_scenes
	$(BUILD)/gen_scenes scenes

run: $(BUILD)/pathtrace
	$(BUILD)/pathtrace scenes/atrium.obj --out $(BUILD)/atrium.png --res 640x480 --spp 4 --workload diffuse --bounces 2 --threads 2
	@echo "wrote $(BUILD)/atrium.png"

# ---- tests ----------------------------------------------------------------
test:
	sh tests/run.sh

# ---- bench ----------------------------------------------------------------
SCENES_DIR ?= $(shell if [ -d ../shared/scenes ]; then echo ../shared/scenes; else echo scenes; fi)

$(BUILD)/bench: bench/bench.c arpr.h $(EXAMPLE_HEADERS) | $(BUILD)
	$(CC) $(ALL_CFLAGS) -O3 -DARPR_STATS_BUILD -o $@ bench/bench.c $(LDLIBS)

bench: $(BUILD)/bench
	$(BUILD)/bench --scenes-dir $(SCENES_DIR)

bench-quick: $(BUILD)/bench
	$(BUILD)/bench --quick

clean:
	rm -rf $(BUILD)

.PHONY: all run test bench bench-quick clean scenes
