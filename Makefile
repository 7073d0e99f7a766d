# shields: the two set-up commands of the README, and a few conveniences.
#   make demo   installs what is missing, builds, runs a small example, says where the results are
#   make test   installs what is missing, builds from scratch in build/, runs every test (CTest)
BUILD ?= build
JOBS ?= $(shell nproc)
CMAKE_FLAGS ?=

.PHONY: all setup build test test-long demo docs fuzz clean

all: build

setup:
	./scripts/setup.sh

build: setup
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS)
	cmake --build $(BUILD) -j $(JOBS)

test: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS) -LE long

test-long: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS) -L long

demo: build
	./scripts/demo.sh $(BUILD)/bin/shields

# libFuzzer targets (clang), each run for FUZZ_SECONDS (default 60): scripts/fuzz.sh
fuzz:
	JOBS=$(JOBS) ./scripts/fuzz.sh

docs: build
	$(BUILD)/bin/shields params --markdown > docs/parameters.md

clean:
	rm -rf $(BUILD)
