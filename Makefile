# The README's two commands (`make run`, `make test`), the report, the benchmarks, the fuzzers and the
# sanitizer build; the build itself is CMake's.
BUILD_DIR  ?= build
BUILD_TYPE ?= Release
JOBS       ?= $(shell nproc)

# lavapipe and the Vulkan loader want a private runtime folder; without one they print noise.
export XDG_RUNTIME_DIR ?= $(CURDIR)/$(BUILD_DIR)/xdg-runtime

.PHONY: all setup configure build run report test clean fuzz test-asan

all: build

setup:
	@./deps/install.sh

configure: setup
	@cmake -S . -B $(BUILD_DIR) -G Ninja -DCMAKE_BUILD_TYPE=$(BUILD_TYPE) > /dev/null

build: configure
	@cmake --build $(BUILD_DIR) -j $(JOBS)
	@mkdir -p $(XDG_RUNTIME_DIR) && chmod 700 $(XDG_RUNTIME_DIR)

# The main job: the default scene, then the default benchmark matrix, VTK's mappers on the same scenes, and
# the report (out/report/index.html). A finished matrix is not re-run: delete out/bench to start afresh.
run: build
	@mkdir -p out
	./$(BUILD_DIR)/strata render configs/default.toml -o out/default
	./$(BUILD_DIR)/strata bench configs/bench/default.toml -o out/bench
	xvfb-run -a /usr/bin/python3 bench/vtk_peer.py out/bench
	/usr/bin/python3 bench/report.py out/bench out/report
	@echo "report: out/report/index.html (and index.md)"

# Charts and report again, from the results files alone (RESULTS=bench/results/default-matrix for the
# committed ones: charts and tables, without the pictures that stay in out/).
RESULTS ?= out/bench
report:
	/usr/bin/python3 bench/report.py $(RESULTS) out/report

test: build
	cd $(BUILD_DIR) && ctest --output-on-failure -j $(JOBS)

clean:
	rm -rf $(BUILD_DIR) out

# The mesh readers and the scene parser under libFuzzer (clang, ASan + UBSan), each target for
# SECONDS_PER_TARGET seconds; results in bench/results/fuzz.md, corpus in tests/fuzz/corpus/.
fuzz: build
	@./deps/install.sh deps/debian-packages-fuzz.txt
	./tests/fuzz/run.sh

# The test suite built with ASan + UBSan (GCC): every test but the viewer (a window under Xvfb), MPI
# (mpirun's own processes) and memory (an address-space limit, which ASan's shadow memory cannot live
# under); leaks are checked in strata's code, not in the Vulkan driver's (tests/keep_validation_layer.cpp
# keeps the validation layer mapped, so that its leaks are named and suppressed).
ASAN_DIR ?= build-asan
test-asan: setup
	@cmake -S . -B $(ASAN_DIR) -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	  -DCMAKE_CXX_FLAGS="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer" > /dev/null
	@cmake --build $(ASAN_DIR) -j $(JOBS)
	@mkdir -p $(ASAN_DIR)/xdg-runtime && chmod 700 $(ASAN_DIR)/xdg-runtime
	cd $(ASAN_DIR) && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 LSAN_OPTIONS=suppressions=$(CURDIR)/tests/lsan.supp \
	  UBSAN_OPTIONS=print_stacktrace=1 ctest --output-on-failure -j $(JOBS) -E '^(viewer|mpi|memory)\.'

# Benchmarks (not part of the tests): Google Benchmark JSON under bench/results/, summarised in Markdown.
BENCH_TAG ?= $(shell XDG_RUNTIME_DIR=$(XDG_RUNTIME_DIR) ./$(BUILD_DIR)/strata devices 2>/dev/null | head -1 | sed -E 's/^0: ([A-Za-z0-9]+).*/\1/' | tr A-Z a-z)
.PHONY: bench-sorters
bench-sorters: build
	./$(BUILD_DIR)/bench/sorter_benchmark --benchmark_out=bench/results/sorters-$(BENCH_TAG).json --benchmark_out_format=json
	/usr/bin/python3 bench/summarize_sorters.py bench/results/sorters-$(BENCH_TAG).json > bench/results/sorters-$(BENCH_TAG).md

.PHONY: bench-list-sort
bench-list-sort: build
	./$(BUILD_DIR)/bench/list_sort_benchmark --benchmark_out=bench/results/list-sort.json --benchmark_out_format=json
	/usr/bin/python3 bench/summarize_list_sort.py bench/results/list-sort.json > bench/results/list-sort.md

.PHONY: bench-exact-list
bench-exact-list: build
	./$(BUILD_DIR)/bench/exact_list_benchmark --benchmark_enable_random_interleaving=true \
	  --benchmark_out=bench/results/exact-list.json --benchmark_out_format=json
	/usr/bin/python3 bench/summarize_exact_list.py bench/results/exact-list.json > bench/results/exact-list.md

.PHONY: bench-compositors
bench-compositors: build
	./$(BUILD_DIR)/bench/compositor_benchmark --benchmark_out=bench/results/compositors-$(BENCH_TAG).json --benchmark_out_format=json
	/usr/bin/python3 bench/summarize_compositors.py bench/results/compositors-$(BENCH_TAG).json > bench/results/compositors-$(BENCH_TAG).md

.PHONY: bench-projectors
bench-projectors: build
	./$(BUILD_DIR)/bench/projector_benchmark --benchmark_enable_random_interleaving=true \
	  --benchmark_out=bench/results/projectors-cpu.json --benchmark_out_format=json
	/usr/bin/python3 bench/summarize_projectors.py bench/results/projectors-cpu.json > bench/results/projectors-cpu.md
