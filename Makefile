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
	./$(BUILD)/psmc paper --out out/paper

bench: build
	./$(BUILD)/bench/psmc_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true

clean:
	rm -rf $(BUILD) out
