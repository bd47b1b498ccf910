# Entry points: `make demo` (install, build, run the main job), `make test`, `make bench`,
# `make install PREFIX=...`.
BUILD_DIR ?= build
CMAKE_FLAGS ?= -DCMAKE_BUILD_TYPE=Release
JOBS ?= $(shell nproc)
PREFIX ?= /usr/local

.PHONY: deps configure build test demo clean sanitize fuzz install

deps:
	@bash scripts/install-deps.sh

# Configures when the build directory has no cache yet, when CMAKE_FLAGS is given on the command
# line, or when it differs from the flags of the last configure ($(BUILD_DIR)/.cmake-flags): a
# cache rule alone configured once and ignored later flags. Reconfiguring keeps the build
# incremental. The cache keeps earlier -D values the new flags do not set (`make clean` forgets
# them). The flags reach the shell through the environment, so quotes in them compare as written.
configure: export GRANITE_CMAKE_FLAGS = $(CMAKE_FLAGS)
configure: export GRANITE_FLAGS_GIVEN = $(filter command line,$(origin CMAKE_FLAGS))
configure: deps
	@if [ -n "$$GRANITE_FLAGS_GIVEN" ] || [ ! -f $(BUILD_DIR)/CMakeCache.txt ] || \
	    [ "$$(cat $(BUILD_DIR)/.cmake-flags 2>/dev/null)" != "$$GRANITE_CMAKE_FLAGS" ]; then \
	  echo "cmake -S . -B $(BUILD_DIR) $$GRANITE_CMAKE_FLAGS"; \
	  cmake -S . -B $(BUILD_DIR) $(CMAKE_FLAGS) && printf '%s\n' "$$GRANITE_CMAKE_FLAGS" > $(BUILD_DIR)/.cmake-flags; \
	fi

build: deps configure
	@cmake --build $(BUILD_DIR) -j $(JOBS)

# bin/granite, lib/libgranite.a, include/granite/, share/granite/ and lib/cmake/granite/ (README, Install).
install: build
	cmake --install $(BUILD_DIR) --prefix $(PREFIX)

test: build
	ctest --test-dir $(BUILD_DIR) --output-on-failure -j $(JOBS)

demo: build
	@bash scripts/demo.sh $(BUILD_DIR)

# The whole test suite under AddressSanitizer + UndefinedBehaviorSanitizer (any report fails it).
SANITIZE_DIR ?= build-sanitize
sanitize: deps
	@[ -f $(SANITIZE_DIR)/CMakeCache.txt ] || cmake -S . -B $(SANITIZE_DIR) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DGRANITE_SANITIZE=ON -DGRANITE_BENCH=OFF
	@cmake --build $(SANITIZE_DIR) -j $(JOBS)
	ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
	  ctest --test-dir $(SANITIZE_DIR) --output-on-failure -j $(JOBS)

# libFuzzer on the case-file reader and the unit parser, FUZZ_SECONDS each (default 60), from
# the examples, the malformed corpus and unit seeds; findings go to build-fuzz/ as crash-* files.
FUZZ_DIR ?= build-fuzz
FUZZ_SECONDS ?= 60
fuzz: deps
	@[ -f $(FUZZ_DIR)/CMakeCache.txt ] || CXX=clang++ cmake -S . -B $(FUZZ_DIR) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DGRANITE_FUZZ=ON -DGRANITE_TESTS=OFF -DGRANITE_BENCH=OFF
	@cmake --build $(FUZZ_DIR) -j $(JOBS) --target fuzz_case_file fuzz_units
	@mkdir -p $(FUZZ_DIR)/corpus-case $(FUZZ_DIR)/corpus-units
	cd $(FUZZ_DIR) && ./fuzz/fuzz_case_file -max_total_time=$(FUZZ_SECONDS) -timeout=10 -rss_limit_mb=4096 corpus-case ../examples ../tests/data/malformed
	cd $(FUZZ_DIR) && ./fuzz/fuzz_units -max_total_time=$(FUZZ_SECONDS) -timeout=10 corpus-units ../fuzz/units-seeds

clean:
	rm -rf $(BUILD_DIR)

# The B1 (FCC lattice) and B2 (random dense packing) benchmarks at 32,000 spheres with hertz-mindlin
# and mindlin-deresiewicz (bench/README.md); bench/peers/compare.sh runs LIGGGHTS beside them.
.PHONY: bench
bench: build
	$(BUILD_DIR)/bench/granite_bench B1 --particles 32000 --law hertz-mindlin
	$(BUILD_DIR)/bench/granite_bench B1 --particles 32000 --law mindlin-deresiewicz
	$(BUILD_DIR)/bench/granite_bench B2 --particles 32000 --law hertz-mindlin
	$(BUILD_DIR)/bench/granite_bench B2 --particles 32000 --law mindlin-deresiewicz
