# Build, test and benchmark the SBVH builder and its OpenMP variants (README "Quick start").
#   make deps        install everything (Debian 12, as root; idempotent)
#   make             build every variant with gcc and clang
#   make test        build, generate the small scenes, run every test and check
#   make fuzz        the fuzz targets for FUZZ_SECONDS each (fuzz/), the loader's line coverage
#   make reproduce   the timing and render sweeps, figures and results/REPORT.md
#   make bench, make bench-variants, make noise   other presets of the same sweep
# The variants come from the registry, patches/series.* (`python3 scripts/variants.py list`).
SHELL := /bin/bash
JOBS ?= $(shell nproc)
COMPILERS ?= gcc clang
CXX_gcc := g++
CXX_clang := clang++
BUILD ?= build
SHARED_SCENES ?= $(abspath ../shared/scenes)
PYTHON ?= python3
VARIANTS_PY := $(PYTHON) scripts/variants.py

DEBIAN_PACKAGES := build-essential cmake pkg-config git clang libomp-dev libomp-14-dev quilt patch \
	libtinygltf-dev libglm-dev nlohmann-json3-dev libcli11-dev libgtest-dev googletest \
	libopenimageio-dev openimageio-tools pocl-opencl-icd ocl-icd-opencl-dev opencl-headers \
	opencl-clhpp-headers clinfo libembree-dev libclang-rt-14-dev llvm-14 python3 python3-pip python3-matplotlib python3-numpy python3-scipy \
	python3-tqdm python3-pytest python3-pytest-xdist valgrind linux-perf

SCALE ?= default
MACHINE ?=
SWEEP_ARGS ?=
BUNDLE ?= $(BUILD)/bundle
.PHONY: all deps variants configure build scenes beyond target test lint test-python check-variants check-patches race-check \
	bench bench-variants noise reproduce figures fetch-scenes clean portable portable-check bundle predict ceiling \
	memory-check fuzz fuzz-smoke large \
	instructions profile

all: build

deps:
	@missing=$$(for p in $(DEBIAN_PACKAGES); do dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "install ok installed" || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	  echo "installing:" $$missing; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $$missing; \
	else echo "all Debian packages present"; fi
	@($(PYTHON) -c "import matplotlib, numpy, scipy, tqdm, pytest, xdist, hypothesis" && $(PYTHON) -m ruff --version) >/dev/null 2>&1 || \
	  $(PYTHON) -m pip install -q -r scripts/requirements.txt

# CMake prepares the patched copies of base/sbvh itself (scripts/variants.py cmake) and
# prepares them again whenever base/sbvh or patches/ change.
# The serial base's test suites are compiled with gcc here and with clang under the
# sanitizers (build/asan, `make memory-check`), not a third time (tests/CMakeLists.txt).
SERIAL_TESTS_clang := -DSBVH_SERIAL_TESTS=OFF
$(BUILD)/%/CMakeCache.txt:
	cmake -S . -B $(BUILD)/$* -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER=$(CXX_$*) $(SERIAL_TESTS_$*) \
	  -DSBVH_SHARED_SCENES=$(SHARED_SCENES) -DSBVH_VARIANT_ROOT=$(abspath $(BUILD))/variants

# The portable flavour (README "Carrying the binaries"): no OpenImageIO, no tests, and an rpath
# to the bundle's lib/ as scripts/bundle.py lays it out. DT_RPATH rather than RUNPATH, since
# only DT_RPATH also serves the libraries' own dependencies (libtinygltf's libstb).
PORTABLE_CMAKE := -DCMAKE_BUILD_TYPE=Release -DSBVH_WITH_IMAGES=OFF -DSBVH_BUILD_TESTS=OFF \
	-DCMAKE_BUILD_WITH_INSTALL_RPATH=ON -DCMAKE_INSTALL_RPATH='$$ORIGIN/../../../lib' \
	-DCMAKE_EXE_LINKER_FLAGS=-Wl,--disable-new-dtags
$(BUILD)/portable-%/CMakeCache.txt:
	cmake -S . -B $(BUILD)/portable-$* -DCMAKE_CXX_COMPILER=$(CXX_$*) $(PORTABLE_CMAKE)
# Two variants of it with clang (the faster compiler here), which tests/test_portable.py
# compares with the normal build.
$(BUILD)/portable-check/CMakeCache.txt:
	cmake -S . -B $(BUILD)/portable-check -DCMAKE_CXX_COMPILER=clang++ $(PORTABLE_CMAKE) \
	  -DSBVH_VARIANTS="NoOpenMP;TaskingOnly" > /dev/null

# Only the sbvh binaries: nothing else is carried.
portable: $(foreach c,$(COMPILERS),$(BUILD)/portable-$(c)/CMakeCache.txt)
	@for c in $(COMPILERS); do cmake --build $(BUILD)/portable-$$c -j $(JOBS) \
	  --target $(addprefix sbvh-,$(shell $(VARIANTS_PY) list --names)) || exit 1; done

portable-check: $(BUILD)/portable-check/CMakeCache.txt
	cmake --build $(BUILD)/portable-check -j $(JOBS) --target sbvh-NoOpenMP sbvh-TaskingOnly

# The portable binaries, their shared libraries, the sweep and its scenes in $(BUNDLE), to carry
# to a many-core machine where nothing can be installed and run there with $(BUNDLE)/run.sh.
bundle: portable
	$(PYTHON) scripts/bundle.py --build $(BUILD) --compilers $(COMPILERS) --out $(BUNDLE)

# The patched copies alone, to read or diff: build/variants/<V>/base/sbvh.
variants:
	$(VARIANTS_PY) prepare --out $(BUILD)/variants

configure: $(foreach c,$(COMPILERS),$(BUILD)/$(c)/CMakeCache.txt)

build: configure
	@for c in $(COMPILERS); do cmake --build $(BUILD)/$$c -j $(JOBS) || exit 1; done

scenes: build
	$(PYTHON) scripts/scenes.py generate --sbvh $(BUILD)/gcc/base/sbvh-NoOpenMP

check-patches:
	$(VARIANTS_PY) check

# Every test and check, each stage timed (scripts/timed_stage.sh; the times are printed at the
# end, and where a stage fails); docs/testing.md says what each finds and how long it takes.
TEST_TIMES = $(BUILD)/test-times.tsv
STAGE = scripts/timed_stage.sh $(TEST_TIMES)
SUBMAKE = $(MAKE) --no-print-directory

test:
	@mkdir -p $(BUILD) && : > $(TEST_TIMES)
	@$(STAGE) lint $(SUBMAKE) lint
	@$(STAGE) check-patches $(SUBMAKE) check-patches
	@$(STAGE) "build (both compilers)" $(SUBMAKE) build
	@$(STAGE) scenes $(SUBMAKE) scenes
	@$(STAGE) portable-check $(SUBMAKE) portable-check
	@for c in $(COMPILERS); do echo "== ctest ($$c)"; \
	  $(STAGE) "ctest ($$c)" ctest --test-dir $(BUILD)/$$c --output-on-failure -j $(JOBS) || exit 1; done
	@$(STAGE) pytest $(SUBMAKE) test-python
	@$(STAGE) check-variants $(SUBMAKE) check-variants
	@$(STAGE) race-check $(SUBMAKE) race-check
	@$(STAGE) "memory check (ASan + UBSan)" $(SUBMAKE) memory-check
	@$(STAGE) "fuzz smoke" $(SUBMAKE) fuzz-smoke
	@$(STAGE) "smoke sweep" $(PYTHON) scripts/sweep.py --preset smoke --force --build $(BUILD) \
	  --results $(BUILD)/smoke-results --no-progress
	@$(STAGE) "figures and report (smoke)" sh -c '$(PYTHON) scripts/figures.py --results $(BUILD)/smoke-results && \
	  $(PYTHON) scripts/report.py --results $(BUILD)/smoke-results'
	@scripts/timed_stage.sh --summary $(TEST_TIMES)

# The Python's style and unused or undefined names (pyproject.toml says which rules).
lint:
	$(PYTHON) -m ruff check scripts tests

# pytest with one worker per CPU (pytest-xdist): its suites are independent processes' work.
test-python:
	SBVH_BUILD=$(abspath $(BUILD)) $(PYTHON) -m pytest -q -n $(JOBS) --durations=12 tests

# Every variant x compiler x thread count builds a verified tree, the same tree, in the node
# order its group allows, and renders the same image (scripts/check_variants.py).
check-variants: scenes
	$(PYTHON) scripts/check_variants.py --build $(BUILD) --compilers $(COMPILERS)

# AddressSanitizer + UndefinedBehaviorSanitizer (clang) over the serial builder, the loader with
# tinygltf compiled in, the renderer and the C++ tests, on small scenes; in the same build, the
# fuzz targets (fuzz/), which `make test` runs for a few seconds each and `make fuzz` for
# FUZZ_SECONDS each, with the loader's line coverage from a coverage build.
FUZZ_SECONDS ?= 60
FUZZ_TARGETS := fuzz_scene_loader fuzz_builder fuzz_framing
CLANG_SERIAL_CMAKE := -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER=clang++ -DSBVH_VARIANTS=NoOpenMP \
	-DSBVH_WITH_EMBREE=OFF -DSBVH_SHARED_SCENES=$(SHARED_SCENES) -DSBVH_VARIANT_ROOT=$(abspath $(BUILD))/variants
$(BUILD)/asan/CMakeCache.txt:
	cmake -S . -B $(BUILD)/asan $(CLANG_SERIAL_CMAKE) -DSBVH_SANITIZE_ADDRESS=ON -DSBVH_FUZZ=ON > /dev/null
$(BUILD)/fuzz-coverage/CMakeCache.txt:
	cmake -S . -B $(BUILD)/fuzz-coverage $(CLANG_SERIAL_CMAKE) -DSBVH_FUZZ=ON -DSBVH_COVERAGE=ON \
	  -DSBVH_BUILD_TESTS=OFF > /dev/null

memory-check: $(BUILD)/asan/CMakeCache.txt scenes
	cmake --build $(BUILD)/asan -j $(JOBS)
	$(PYTHON) scripts/memory_check.py --build $(BUILD)/asan

fuzz-smoke: $(BUILD)/asan/CMakeCache.txt
	cmake --build $(BUILD)/asan -j $(JOBS) --target $(FUZZ_TARGETS)
	$(PYTHON) scripts/fuzz.py --build $(BUILD)/asan --smoke --seconds 5

fuzz: $(BUILD)/asan/CMakeCache.txt $(BUILD)/fuzz-coverage/CMakeCache.txt
	cmake --build $(BUILD)/asan -j $(JOBS) --target $(FUZZ_TARGETS)
	cmake --build $(BUILD)/fuzz-coverage -j $(JOBS) --target fuzz_scene_loader
	$(PYTHON) scripts/fuzz.py --build $(BUILD)/asan --seconds $(FUZZ_SECONDS) --coverage-build $(BUILD)/fuzz-coverage

# ThreadSanitizer + Archer over every OpenMP variant (clang/libomp), plus a racy canary.
race-check:
	cmake -S . -B $(BUILD)/tsan -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER=clang++ \
	  -DSBVH_SANITIZE_THREAD=ON -DSBVH_DCHECKS=ON -DSBVH_BUILD_TESTS=OFF \
	  -DSBVH_VARIANTS="$$($(VARIANTS_PY) list --openmp --names | tr ' ' ';')" \
	  -DSBVH_EXTRA_SERIES=RaceCanary=$(abspath tests/race-canary.series) \
	  -DSBVH_VARIANT_ROOT=$(abspath $(BUILD))/variants > /dev/null
	cmake --build $(BUILD)/tsan -j $(JOBS)
	$(PYTHON) scripts/race_check.py --build $(BUILD)/tsan

# Every timing is a preset of the one measurement engine, scripts/sweep.py (README "Measuring").
SWEEP := $(PYTHON) scripts/sweep.py --build $(BUILD) $(if $(MACHINE),--machine $(MACHINE))

# The serial builder on bunny and dragon, 1 thread; every variant at 1 and 2 threads.
bench: build
	$(SWEEP) --preset bench $(SWEEP_ARGS)
	$(PYTHON) scripts/figures.py --preset bench --out results/figures/bench

bench-variants: build scenes
	$(SWEEP) --preset bench-variants $(SWEEP_ARGS)
	$(PYTHON) scripts/figures.py --preset bench-variants --out results/figures/bench-variants

# The variants beyond the paper (issue 12, README "Beyond the paper"): against the best paper
# variants at 1 and 2 threads, then the task cut-off swept; figures and report.
beyond: build scenes
	$(PYTHON) scripts/ceiling.py --scene dragon $(if $(MACHINE),--machine $(MACHINE))
	$(SWEEP) --preset beyond $(SWEEP_ARGS)
	$(SWEEP) --preset cutoff $(SWEEP_ARGS)
	$(PYTHON) scripts/figures.py
	$(PYTHON) scripts/report.py

# Issue 12's targets (1.9x over NoOpenMP at 2 threads; faster than Embree) on dragon, hairball-200k
# and interior-100k, sampled to +/-2% with only the cells they compare (sweep preset `target`,
# about 25 minutes); report.
target: build scenes
	$(SWEEP) --preset target $(SWEEP_ARGS)
	$(PYTHON) scripts/report.py

# The machine's throughput ceiling (scripts/ceiling.py): one 1-thread build alone against one
# per core at once, the speedup a perfectly parallel build could expect here; `make beyond`
# measures it on dragon first, since its 1.9x target is read against it.
ceiling: build scenes
	$(PYTHON) scripts/ceiling.py $(if $(MACHINE),--machine $(MACHINE)) $(CEILING_ARGS)

# Instructions per build under callgrind (scripts/instructions.py), beside the CPU time of the
# same cells in the target set: more work, or the same work slower? Counts ignore the host's
# load, so this runs on a busy host too.
INSTRUCTIONS_SCENE ?= interior-100k
instructions: build scenes
	$(PYTHON) scripts/instructions.py --scene $(INSTRUCTIONS_SCENE) --build $(BUILD) \
	  $(if $(MACHINE),--machine $(MACHINE)) $(INSTRUCTIONS_ARGS)
	$(PYTHON) scripts/report.py

# Where the serial builder's time and instructions go, phase by phase (scripts/build_profile.py):
# callgrind and perf's cpu-clock samples on a -g copy of the base, with each compiler, on dragon
# and hairball-200k; writes results/<machine>/profile/ and docs/profile.md. Run it alone: the
# time samples are taken one process at a time, and other work would slow them.
profile: build scenes
	$(PYTHON) scripts/build_profile.py --build $(BUILD) $(if $(MACHINE),--machine $(MACHINE)) $(PROFILE_ARGS)

# The paper's largest scene size: interior-12.8m (12.8M triangles, generated here on demand)
# built, verified and rendered (sweep preset `large`, docs/reproducing.md); not in make test.
large: build
	$(PYTHON) scripts/scenes.py generate --sbvh $(BUILD)/gcc/base/sbvh-NoOpenMP --only interior-12.8m
	$(SWEEP) --preset large $(SWEEP_ARGS)
	$(PYTHON) scripts/report.py

# The machine's noise floor: one binary as two identical arms, interleaved.
noise: build scenes
	$(SWEEP) --preset noise $(SWEEP_ARGS)
	$(PYTHON) scripts/report.py --preset noise --noise-only

# Sweeps, figures and results/REPORT.md (README "Reproducing the paper").
reproduce: build scenes
	$(SWEEP) --preset $(SCALE) $(SWEEP_ARGS)
	$(PYTHON) scripts/predict.py --remeasure --build $(BUILD) $(if $(MACHINE),--machine $(MACHINE))
	$(PYTHON) scripts/figures.py
	$(PYTHON) scripts/report.py

# The scaling model (README "Predicting many cores"): calibrate on interior-100k, then trace and
# simulate every OpenMP variant on the default scenes; results/<machine>/model/, then figures.
predict: build scenes
	$(PYTHON) scripts/predict.py --all --build $(BUILD) $(if $(MACHINE),--machine $(MACHINE)) $(PREDICT_ARGS)
	$(PYTHON) scripts/figures.py
	$(PYTHON) scripts/report.py

# From the stored results alone.
figures:
	$(PYTHON) scripts/figures.py
	$(PYTHON) scripts/report.py

fetch-scenes:
	$(PYTHON) scripts/fetch_scenes.py $(if $(DOWNLOADS),--downloads $(DOWNLOADS))

clean:
	rm -rf $(BUILD)
