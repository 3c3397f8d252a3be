# The two set-up commands of the README: `make demo` and `make test`. Everything else is a step of those.
BUILD ?= build
JOBS ?= $(shell nproc)
XVFB := xvfb-run -a -s "-screen 0 1280x1024x24"
# ccache, where installed, lets several build folders of one checkout share compiled objects.
LAUNCHER := $(shell command -v ccache >/dev/null 2>&1 && echo -DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
DEMO ?= demo

.PHONY: deps train-deps configure build test demo bench clean sanitize-configure test-sanitize fuzz-smoke

deps:
	scripts/install-deps.sh

# Only what the trainer (tools/train, `twinlabel train`) needs, for /usr/bin/python3 (Debian's python3-torch).
train-deps:
	scripts/install-deps.sh --train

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

# One clang folder serves both the AddressSanitizer + UndefinedBehaviorSanitizer unit suite and the libFuzzer
# targets (issue 12), so the libraries are compiled once. -O1 and line tables keep the instrumented build short
# and its reports readable. No GUI: ui/ is covered by `make test`.
SAN_BUILD ?= build-fuzz
SAN_CTEST_ARGS ?=
# Left out under the sanitizers, too slow there (docs/reliability.md): the three SynthKidneyTracking end-to-end
# accuracy tests take 45-120 s in Release and did not finish within ctest's 10 minutes under ASan on the shared
# 2-core machine (one, run alone, used over 4 CPU minutes). `make test` runs them; their code (propagation,
# fusion, the track job) runs instrumented in the Propagation.* and TrackJobTest.* tests. Also left out:
# RegisterSnapCli.StereoProjects..., whose `synth --preset stereo` renders two videos (over 4 CPU minutes under ASan);
# the stereo code runs instrumented in SequenceStereo.* and RegisterSnapCli.RegisterStereoOnARowInterlacedVideo.
# Also the cluster-script tests (they test shell scripts and daemons, not instrumented code: the same commands run
# instrumented in Batch.* and ShardMerge.*) and the batch kill -9 test (50 s under ASan; its code runs in Batch.*).
SAN_CTEST_EXCLUDE ?= ^SynthKidneyTracking\.|^RegisterSnapCli\.StereoProjectsHoldTheRightViewAndSnapWithBothViews$$|^twinlabel_(parallel|slurm)_scripts$$|^Batch\.KillNineMidBatchThenRerunLosesAndRedoesNothing$$
SAN_ENV := ASAN_OPTIONS=detect_leaks=0:allocator_may_return_null=1 UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
sanitize-configure: deps
	CC=clang CXX=clang++ cmake -S . -B $(SAN_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	  "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -gline-tables-only -DNDEBUG" "-DCMAKE_C_FLAGS_RELWITHDEBINFO=-O1 -gline-tables-only -DNDEBUG" \
	  -DTWINLABEL_SANITIZE=ON -DTWINLABEL_FUZZ=ON -DTWINLABEL_BUILD_TESTS=ON -DTWINLABEL_BUILD_GUI=OFF \
	  -DTWINLABEL_BUILD_BENCH=OFF $(LAUNCHER)

test-sanitize: sanitize-configure
	$(SAN_ENV) cmake --build $(SAN_BUILD) -j $(JOBS)
	cd $(SAN_BUILD) && $(SAN_ENV) TWINLABEL_SANITIZED=1 ctest --output-on-failure -j $(JOBS) -E '$(SAN_CTEST_EXCLUDE)' $(SAN_CTEST_ARGS)

# A short run of each fuzz target in the same folder (FUZZ_SECONDS each).
FUZZ_SECONDS ?= 20
fuzz-smoke: sanitize-configure
	FUZZ_BUILD=$(SAN_BUILD) scripts/fuzz.sh $(FUZZ_SECONDS)

clean:
	rm -rf $(BUILD)
