# The two commands of the README:  make demo  and  make test.
BUILD ?= build
JOBS ?= 2
CMAKE_FLAGS ?=

.PHONY: setup build demo test tables sweep format check-format fuzz clean

setup:
	scripts/setup.sh

build: setup
	cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS)
	cmake --build $(BUILD) -j$(JOBS)

demo: build
	$(BUILD)/tubemesh demo -o tubemesh-demo

test: build
	ctest --test-dir $(BUILD) -j$(JOBS) --output-on-failure

# Our Tables 1 and 2 (every real model and the synthetic examples, default options): build/tables.md.
tables: build
	$(BUILD)/bench/tubemesh_tables | tee $(BUILD)/tables.md

# The robustness sweep (issue 8): 200 random trees with 3- to 5-way splits, loops and aneurysms through
# the whole pipeline: build/sweep.md; the failures' folders and a table of every tree (sweep.tsv) in
# /tmp/sweep-fail.  A part, or in parallel: make sweep SWEEP_FLAGS="--first 1 --count 20 --jobs 2".
SWEEP_FLAGS ?=
sweep: build
	$(BUILD)/bench/tubemesh_sweep $(SWEEP_FLAGS) | tee $(BUILD)/sweep.md

format:
	clang-format -i $$(git ls-files '*.cpp' '*.h')

check-format: setup
	clang-format --dry-run --Werror $$(git ls-files '*.cpp' '*.h')

fuzz:
	scripts/setup.sh --fuzz
	cmake -S . -B build-fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	  -DTUBEMESH_BUILD_FUZZ=ON -DTUBEMESH_BUILD_TESTS=OFF -DTUBEMESH_BUILD_BENCH=OFF
	cmake --build build-fuzz -j$(JOBS)

clean:
	rm -rf $(BUILD) build-fuzz tubemesh-demo
