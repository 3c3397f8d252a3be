# The two set-up commands of the README: `make demo` and `make test`. Everything else is a step of those.
BUILD ?= build
JOBS ?= $(shell nproc)
XVFB := xvfb-run -a -s "-screen 0 1280x1024x24"
DEMO ?= demo

.PHONY: deps configure build test demo clean

deps:
	scripts/install-deps.sh

configure: deps
	cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release

build: configure
	cmake --build $(BUILD) -j $(JOBS)

test: build
	cd $(BUILD) && $(XVFB) ctest --output-on-failure -j $(JOBS)

demo: build
	$(BUILD)/app/twinlabel synth --out $(DEMO) --preset smooth --frames 300 --keyframe-every 100
	$(BUILD)/app/twinlabel info $(DEMO)/project.twinlabel
	$(BUILD)/app/twinlabel gui $(DEMO)/project.twinlabel

clean:
	rm -rf $(BUILD)
