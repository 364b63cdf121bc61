# psmc — the two commands a new user needs: `make paper` and `make test`.
BUILD ?= build
JOBS ?= 2
CMAKE_FLAGS ?=

.PHONY: deps configure build test paper bench clean

deps:
	@bash scripts/install-deps.sh

$(BUILD)/CMakeCache.txt:
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS)

configure: deps $(BUILD)/CMakeCache.txt

build: configure
	cmake --build $(BUILD) -j$(JOBS)

# the tests need the checked library, the test binary and the CLI (not the benchmarks)
test: configure
	cmake --build $(BUILD) -j$(JOBS) --target psmc_tests psmc_cli
	cd $(BUILD) && ctest --output-on-failure -j$(JOBS) --timeout 600

paper: configure
	cmake --build $(BUILD) -j$(JOBS) --target psmc_cli
	./$(BUILD)/psmc paper --out out/paper --force

bench: build
	./$(BUILD)/bench/psmc_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true

clean:
	rm -rf $(BUILD) out

# --- hardening (issue 6) -------------------------------------------------------------------
# AddressSanitizer + UndefinedBehaviorSanitizer build of the library and the whole test suite
# (clang, its own build directory; any report fails the run), plus the libFuzzer harnesses.
SAN_BUILD ?= build-sanitize
FUZZ_SECONDS ?= 10

$(SAN_BUILD)/CMakeCache.txt:
	CC=clang CXX=clang++ cmake -S . -B $(SAN_BUILD) -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	  -DPSMC_SANITIZE=ON -DPSMC_CHECKED=ON -DPSMC_FUZZ=ON -DPSMC_BUILD_BENCH=OFF

.PHONY: test-sanitize fuzz fuzz-build
test-sanitize: deps $(SAN_BUILD)/CMakeCache.txt
	cmake --build $(SAN_BUILD) -j$(JOBS) --target psmc_tests psmc_cli
	cd $(SAN_BUILD) && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
	  ctest --output-on-failure -j$(JOBS) --timeout 900

fuzz-build: deps $(SAN_BUILD)/CMakeCache.txt
	cmake --build $(SAN_BUILD) -j$(JOBS) --target fuzz_urdf fuzz_actuators fuzz_params fuzz_scenario fuzz_set fuzz_csv

# each harness for FUZZ_SECONDS on a working corpus seeded from fuzz/regressions (new finds go
# to $(SAN_BUILD)/fuzz/corpus-NAME; crashes to $(SAN_BUILD)/fuzz/crash-*)
fuzz: fuzz-build
	@for h in urdf actuators params scenario set csv; do \
	  mkdir -p $(SAN_BUILD)/fuzz/corpus-$$h; \
	  echo "fuzz_$$h: $(FUZZ_SECONDS) s"; \
	  ./$(SAN_BUILD)/fuzz/fuzz_$$h -max_total_time=$(FUZZ_SECONDS) -timeout=10 -rss_limit_mb=2048 \
	    -artifact_prefix=$(SAN_BUILD)/fuzz/ -print_final_stats=1 \
	    $(SAN_BUILD)/fuzz/corpus-$$h fuzz/regressions/$$h 2>&1 | grep -E "^(stat::number_of_executed_units|==|SUMMARY|Done)" || exit 1; \
	done
