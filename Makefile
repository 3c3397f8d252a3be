# The two set-up commands of the README: `make demo` and `make test`. Everything else is a step of those.
BUILD ?= build
JOBS ?= $(shell nproc)
XVFB := xvfb-run -a -s "-screen 0 1280x1024x24"
# ccache, where installed, lets several build folders of one checkout share compiled objects.
LAUNCHER := $(shell command -v ccache >/dev/null 2>&1 && echo -DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
DEMO ?= demo

.PHONY: deps configure build test demo bench clean

deps:
	scripts/install-deps.sh

# Benchmarks are built by `make bench` (they measure, they do not test), so `make test` stays lean.
configure: deps
	cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release -DTWINLABEL_BUILD_BENCH=OFF $(LAUNCHER)

build: configure
	cmake --build $(BUILD) -j $(JOBS)

test: build
	cd $(BUILD) && $(XVFB) ctest --output-on-failure -j $(JOBS)

demo: build
	$(BUILD)/app/twinlabel synth --out $(DEMO) --preset smooth --frames 300 --keyframe-every 100
	$(BUILD)/app/twinlabel info $(DEMO)/project.twinlabel
	$(BUILD)/app/twinlabel gui $(DEMO)/project.twinlabel

bench: deps
	cmake -S . -B $(BUILD)-bench -G Ninja -DCMAKE_BUILD_TYPE=Release -DTWINLABEL_BUILD_BENCH=ON $(LAUNCHER)
	cmake --build $(BUILD)-bench -j $(JOBS)
	@echo "benchmarks built in $(BUILD)-bench/bench/ (run bench_ui under xvfb-run)"

clean:
	rm -rf $(BUILD)
