# psmc — the two commands a new user needs: `make paper` and `make test`.
BUILD ?= build
JOBS ?= 2
CMAKE_FLAGS ?=

.PHONY: deps configure build test paper bench clean python

deps:
	@bash scripts/install-deps.sh

$(BUILD)/CMakeCache.txt:
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS)

configure: deps $(BUILD)/CMakeCache.txt

build: configure
	cmake --build $(BUILD) -j$(JOBS)

# the tests need the checked library, the test binaries and the CLI (not the benchmarks)
test: configure
	cmake --build $(BUILD) -j$(JOBS) --target psmc_tests psmc_render_tests psmc_design_tests psmc_cli python
	cd $(BUILD) && ctest --output-on-failure -j$(JOBS) --timeout 600

# the Python package in $(BUILD)/python/psmc (PYTHONPATH=$(BUILD)/python /usr/bin/python3 -c "import psmc")
python: configure
	cmake --build $(BUILD) -j$(JOBS) --target python

paper: configure
	cmake --build $(BUILD) -j$(JOBS) --target psmc_cli
	./$(BUILD)/psmc paper --out out/paper --force

bench: build
	./$(BUILD)/bench/psmc_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true

clean:
	rm -rf $(BUILD) out

# --- hardening (docs/hardening.md) -------------------------------------------------------------------
# AddressSanitizer + UndefinedBehaviorSanitizer build of the library and the whole test suite
# (clang, its own build directory; any report fails the run), plus the libFuzzer harnesses,
# which reuse the same build. Kept lean for CI: -O1 and line tables only (enough for
# file:line in sanitizer stack traces), no benchmarks. The configure step always runs, so the
# flags below are what an existing build-sanitize/ is built with too.
SAN_BUILD ?= build-sanitize
SAN_FLAGS ?= -O1 -gline-tables-only -DNDEBUG
# PSMC_FFMPEG names no program: psmc paper in the sanitized suite skips its videos before any GL
# (llvmpipe under ASan, see SAN_EXCLUDE) and takes the "videos skipped" path of report.md
SAN_ENV = ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:check_initialization_order=1:strict_init_order=1 \
  UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 PSMC_FFMPEG=/nonexistent/ffmpeg
FUZZ_SECONDS ?= 10
# per-input limit, wall clock: raise it when the machine is loaded or the fuzzer runs niced
FUZZ_TIMEOUT ?= 10
FUZZ_HARNESSES = urdf actuators params scenario set csv
# seed directories besides fuzz/regressions/<harness>/ (the files the tool ships)
FUZZ_SEEDS_urdf = models
FUZZ_SEEDS_actuators = models
FUZZ_SEEDS_params = scenarios
FUZZ_SEEDS_scenario = scenarios
FUZZ_SEEDS_set =
FUZZ_SEEDS_csv = scenarios
# dictionaries (fuzz/dicts/): the keys, values and syntax each reader knows
FUZZ_DICT_urdf = fuzz/dicts/urdf.dict
FUZZ_DICT_actuators = fuzz/dicts/yaml.dict
FUZZ_DICT_params = fuzz/dicts/yaml.dict
FUZZ_DICT_scenario = fuzz/dicts/yaml.dict
FUZZ_DICT_set = fuzz/dicts/yaml.dict
FUZZ_DICT_csv = fuzz/dicts/csv.dict
# extra libFuzzer flags, e.g. FUZZ_FLAGS=-runs=100000 or -jobs=2
FUZZ_FLAGS ?=
rparen := )

.PHONY: san-configure test-sanitize fuzz fuzz-build
san-configure: deps
	@mkdir -p $(SAN_BUILD) && CC=clang CXX=clang++ cmake -S . -B $(SAN_BUILD) -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	  "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=$(SAN_FLAGS)" -DPSMC_SANITIZE=ON -DPSMC_CHECKED=ON -DPSMC_FUZZ=ON \
	  -DPSMC_BUILD_BENCH=OFF -DPSMC_PYTHON=OFF > $(SAN_BUILD)/configure.log 2>&1 || { cat $(SAN_BUILD)/configure.log; exit 1; }

# The gain-design acceptance runs of the two big arms and the sub-step bounds on the perturbed
# shipped arms are numerics over code the other tests already drive (4 and 6 min of the sanitized
# suite; the bounds' random chains stay in it): they run in the Release suite only.
# The renders of psmc render (Render.*) draw with Mesa's llvmpipe: uninstrumented CPU rendering,
# slow under ASan, and Mesa keeps driver allocations to exit, which LeakSanitizer may report: Release only (the
# log reader, RenderLog.*, runs in both).
SAN_EXCLUDE ?= ^GainDesignArms\.(PandaLike|Ur5Like)|^ScaledSubsteps\.TheSameCountAsAutoSubstepsOnPerturbedShippedArms|^Render(Paper)?\.
test-sanitize: san-configure
	cmake --build $(SAN_BUILD) -j$(JOBS) --target psmc_tests psmc_render_tests psmc_cli
	cd $(SAN_BUILD) && $(SAN_ENV) ctest --output-on-failure -j$(JOBS) --timeout 900 -E '$(SAN_EXCLUDE)'

fuzz-build: san-configure
	cmake --build $(SAN_BUILD) -j$(JOBS) --target $(addprefix fuzz_,$(FUZZ_HARNESSES))

# Each harness for FUZZ_SECONDS on its working corpus $(SAN_BUILD)/fuzz/corpus-NAME (new finds
# go there), seeded from fuzz/regressions/NAME/ and FUZZ_SEEDS_NAME; the full log is
# $(SAN_BUILD)/fuzz/NAME.log, crashes are written to $(SAN_BUILD)/fuzz/NAME-crash-*.
# Executions: libFuzzer's final stats, or in fork mode (FUZZ_FLAGS=-fork=N) its last "#N: cov" line.
# The fuzzer's own exit status decides: any crash, leak, sanitizer report, timeout or OOM fails
# (after every harness has run), and its log is shown.
fuzz: fuzz-build
	@fail=""; for h in $(FUZZ_HARNESSES); do \
	  dir=$(SAN_BUILD)/fuzz; log=$$dir/$$h.log; mkdir -p $$dir/corpus-$$h; \
	  case $$h in $(foreach g,$(FUZZ_HARNESSES),$(g)$(rparen) seeds="$(FUZZ_SEEDS_$(g))"; dict="$(FUZZ_DICT_$(g))";;) esac; \
	  if $(SAN_ENV) ./$$dir/fuzz_$$h -max_total_time=$(FUZZ_SECONDS) -timeout=$(FUZZ_TIMEOUT) -rss_limit_mb=2048 \
	      -artifact_prefix=$$dir/$$h- -print_final_stats=1 $${dict:+-dict=$$dict} $(FUZZ_FLAGS) \
	      $$dir/corpus-$$h fuzz/regressions/$$h $$seeds > $$log 2>&1; then \
	    n=$$(awk '/^stat::number_of_executed_units/ {s += $$2; st = 1} /^#[0-9]+: cov/ {f = substr($$1, 2) + 0} \
	      END {print st ? s : f + 0}' $$log); \
	    echo "fuzz_$$h: ok, $$n executions in $(FUZZ_SECONDS) s ($$((n / $(FUZZ_SECONDS))) exec/s)"; \
	  else \
	    echo "fuzz_$$h: FAILED (exit $$?), log $$log:"; tail -n 80 $$log; fail="$$fail $$h"; \
	  fi; \
	done; \
	if [ -n "$$fail" ]; then echo "fuzz: findings in:$$fail (inputs: $(SAN_BUILD)/fuzz/<harness>-crash-*, -leak-*, -timeout-*, -oom-*)"; exit 1; fi
