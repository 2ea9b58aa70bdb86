# Thin wrapper over CMake. `make` builds Release into build/, `make test` builds and
# runs every test, `make demo` fills a generated corpus (or DATA=dir of BVH files).
BUILD ?= build
JOBS ?= 2
# Unity builds (batches of 8 sources) compile the Eigen/JSON/doctest-heavy tree in well
# under half the time; the asan preset does the same.
CMAKE_FLAGS ?= -DCMAKE_UNITY_BUILD=ON -DCMAKE_UNITY_BUILD_BATCH_SIZE=8

BIN = $(BUILD)/stylefill
# make demo DATA=dir imports real BVH files instead of the procedural corpus.
DATA ?=
TEMPLATE ?= dataset-1_{action}_{style}_{take}.bvh
NEUTRAL ?= normal

.PHONY: all deps deps-clang build test demo eval clean asan tsan screenshot install package

all: build

# Debian packages (apt-get, idempotent: a quick check when everything is present).
deps:
	@bash scripts/install-deps.sh

# Plus clang, libFuzzer, LLVM libomp and Archer (make tsan, scripts/fuzz.sh).
deps-clang:
	@bash scripts/install-deps.sh --clang

$(BUILD)/CMakeCache.txt: | deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS)

build: deps $(BUILD)/CMakeCache.txt
	cmake --build $(BUILD) -j $(JOBS)

test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

# The binary, library, headers, CMake and pkg-config files, schemas, man page and bash
# completion under PREFIX (README, Install).
PREFIX ?= /usr/local
install: build
	cmake --install $(BUILD) --prefix $(PREFIX)

# $(BUILD)/stylefill_VERSION_amd64.deb (CPack), the same files under /usr.
package: build
	cd $(BUILD) && cpack -G DEB

demo: build
	rm -rf demo && mkdir -p demo
ifeq ($(DATA),)
	$(BIN) synth demo/bvh
	$(BIN) import demo/corpus.db demo/bvh --name-template '{action}_{style}_{take}.bvh'
else
	$(BIN) import demo/corpus.db $(DATA) --name-template '$(TEMPLATE)' --neutral $(NEUTRAL)
endif
	@echo "== coverage before"
	$(BIN) coverage demo/corpus.db
	$(BIN) plan demo/corpus.db
	$(BIN) enhance demo/corpus.db
	@echo "== coverage after"
	$(BIN) coverage demo/corpus.db
	$(BIN) export demo/corpus.db demo/export --force
	$(BIN) report demo/corpus.db -o demo/report.html
	@echo "== open demo/report.html in a browser"

# The held-out evaluation on the Bandai-Namco data under every protocol; rewrites
# docs/EVALUATION.md. identity is the unchanged input, copy the copy control,
# core+sel=power+ac=eq5 the paper's core, `core` the shipped default; every other entry
# is a variant. docs/EVALUATION-variants.md applies the default-selection rule
# (scripts/eval/select-default.py) to the dev split. Then a few methods with disjoint
# judges into docs/EVALUATION-disjoint.md.
EVAL_DATA ?= ../shared/data/bandai-namco-1/bvh
EVAL_METHODS ?= identity,copy,core+sel=power+ac=eq5,core,core+bw=1.5,core+sr=0+bf=4,core+bw=0.75,core+ac=ratio+bw=0.75,core+ac=ratio+bw=0.75+rp=0,core+sel=power+ac=ratio,core+ac=eq5_then_ratio+bw=0.75+rp=0,core+bw=0.5,core+bw=1.0,core+nofoot,core+nolift,core+sel=power+ac=eq5+dc=magnitude,segmented,windowed+win=paper,generalized+win=paper,windowed+wsel=nearest+win=paper,generalized+wsel=nearest+win=paper,windowed+wsel=nearest+ds=0+win=paper,generalized+wsel=nearest+ds=0+win=paper,windowed,windowed+nolift,generalized,core+bw=2.0,windowed+wbw=0.5+win=paper,windowed+wbw=0.75+win=paper,windowed+wbw=1.0+win=paper,windowed+wbw=2.0+win=paper,windowed+wbw=3.0+win=paper,windowed+win=1.0,windowed+wsel=nearest,windowed+wsel=nearest+ds=0,generalized+wsel=nearest,generalized+wsel=nearest+ds=0
EVAL_PROTOCOLS ?= cell,action,family
# Disjoint judges (styles from one half of the actions, judges trained on the other).
EVAL_DISJOINT_METHODS ?= identity,copy,core+sel=power+ac=eq5,core,core+bw=1.5,windowed,generalized,segmented
# The heterogeneous benchmark (two actions joined, each segment scored), appended to
# docs/EVALUATION.md.
EVAL_HETERO_METHODS ?= identity,core+sel=power+ac=eq5,core,segmented,segmented+segfix=1.0,windowed+win=paper,generalized+win=paper,windowed+wbw=0.75+win=paper,windowed+win=1.0,windowed,generalized,windowed+wsel=nearest+win=paper,generalized+wsel=nearest+win=paper,windowed+wsel=nearest+ds=0+win=paper,windowed+wsel=nearest
# docs/EVALUATION.md names the commit the binary was built from; from a tree that
# differs from it (stamp "-dirty") it would name code that did not run, so make eval
# refuses unless FORCE=1.
FORCE ?=
eval: build
	@v="$$($(BIN) --version)"; case "$$v" in *-dirty*|*unknown*) \
	  if [ "$(FORCE)" != 1 ]; then \
	    echo "make eval: $(BIN) is $$v, built from a tree that differs from its commit;" \
	         "docs/EVALUATION.md would name code that did not run. Commit first, or FORCE=1." >&2; exit 1; \
	  fi; echo "make eval: FORCE=1, writing docs/EVALUATION.md from $$v" >&2;; esac
	rm -rf $(BUILD)/eval && mkdir -p $(BUILD)/eval docs/eval
	$(BIN) import $(BUILD)/eval/corpus.db $(EVAL_DATA) --name-template '$(TEMPLATE)' --neutral $(NEUTRAL)
	$(BIN) eval $(BUILD)/eval/corpus.db --report $(BUILD)/eval/report --methods $(EVAL_METHODS) --protocol $(EVAL_PROTOCOLS)
	cp $(BUILD)/eval/report/index.md docs/EVALUATION.md
	cp $(BUILD)/eval/report/recognition.svg docs/eval/  # eval.json (2 MB) stays in $(BUILD)/eval/report
	sed -i 's|(recognition.svg)|(eval/recognition.svg)|' docs/EVALUATION.md
	{ echo "# Variants on the dev split, and the default rule"; echo; \
	  echo "Generated by \`make eval\` from $$($(BIN) --version) with \`scripts/eval/select-default.py\` (its docstring states the rule). Scores are mean recognition (%) over the action and family protocols and the four judges; test is printed beside and used for nothing."; echo; \
	  python3 scripts/eval/select-default.py $(BUILD)/eval/report/eval.json --markdown; } > docs/EVALUATION-variants.md
	$(BIN) eval $(BUILD)/eval/corpus.db --report $(BUILD)/eval/disjoint --methods $(EVAL_DISJOINT_METHODS) --protocol action,family --disjoint-judges
	cp $(BUILD)/eval/disjoint/index.md docs/EVALUATION-disjoint.md
	cp $(BUILD)/eval/disjoint/recognition.svg docs/eval/recognition-disjoint.svg
	sed -i 's|(recognition.svg)|(eval/recognition-disjoint.svg)|' docs/EVALUATION-disjoint.md
	$(BIN) eval $(BUILD)/eval/corpus.db --report $(BUILD)/eval/downstream --downstream --protocol family
	cp $(BUILD)/eval/downstream/downstream.svg docs/eval/
	{ echo; sed 's|^#|##|; s|(downstream.svg)|(eval/downstream.svg)|' $(BUILD)/eval/downstream/downstream.md; } >> docs/EVALUATION.md
	$(BIN) eval $(BUILD)/eval/corpus.db --report $(BUILD)/eval/heterogeneous --heterogeneous --segment-reference --methods $(EVAL_HETERO_METHODS)
	{ echo; sed 's|^#|##|' $(BUILD)/eval/heterogeneous/heterogeneous.md; } >> docs/EVALUATION.md

# The README's picture: the filled Bandai-Namco corpus's report in headless Chromium.
screenshot: build
	python3 tests/browser/report_e2e.py --stylefill $(BIN) --workdir $(BUILD)/screenshot \
	  --bvh-dir $(EVAL_DATA) --cell kick:angry --screenshot docs/report.png

# ASan + UBSan (GCC) build in build-asan/ (CMakePresets.json: -O1, assertions on, no benchmarks);
# runs the tests, or those ASAN_CTEST selects (.ci/run runs a subset, see docs/TESTING.md).
ASAN_CTEST ?=
SAN_ENV = ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1
asan: deps
	cmake --preset asan
	cmake --build build-asan -j $(JOBS)
	cd build-asan && $(SAN_ENV) ctest --output-on-failure -j $(JOBS) $(ASAN_CTEST)

# ThreadSanitizer (clang, LLVM libomp with Archer for OpenMP barriers) in build-tsan/ (preset tsan);
# runs the tests TSAN_TESTS selects (the enhance runner's and the shards' by default).
TSAN_TESTS ?= enhance|shard
ARCHER ?= $(firstword $(wildcard /usr/lib/llvm-*/lib/libarcher.so))
# The file-size-limit test is left out: LLVM's libomp maps a /dev/shm file at start-up,
# and under RLIMIT_FSIZE that mapping faults (SIGBUS) before any stylefill code runs.
tsan: deps-clang
	cmake --preset tsan
	cmake --build build-tsan -j $(JOBS)
	cd build-tsan && OMP_TOOL_LIBRARIES=$(ARCHER) TSAN_OPTIONS="ignore_noninstrumented_modules=1 halt_on_error=1 second_deadlock_stack=1" \
	  ctest --output-on-failure -j $(JOBS) -R '$(TSAN_TESTS)' -E 'RLIMIT_FSIZE'

clean:
	rm -rf $(BUILD)
