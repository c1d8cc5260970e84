# The two commands of the quick start, and a few more. Every target installs what is
# missing first (scripts/install-deps: Debian packages, as root or through sudo).
#
#   make run     build, and run the default simulated robot (boards/sim.toml); plot in build/run.png
#   make test    build, and run every test
#
#   make sanitize  the sanitizer builds' tests and a short run of every fuzzer (CI runs it after make test)
#
# Others: make build, make deps, make package, make package-check-clean, make test-arm64, make package-arm64,
# make bench, make bench-kernel, make asan, make tsan, make fuzz-smoke, make fuzz, make soak, make clean, make help.

PRESET ?= default
BUILD_DIR := $(if $(filter default,$(PRESET)),build,build-$(PRESET))
# CI (CI=true) turns warnings into errors, and builds the default tree without debug
# information: the same -O2 code, a third less build time.
WERROR := $(if $(CI),ON,OFF)
CI_FLAGS := $(if $(and $(CI),$(filter default,$(PRESET))),-DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -DNDEBUG",)
JOBS ?= $(shell nproc 2>/dev/null || echo 2)

.PHONY: all deps configure build run test package package-check-clean arm64-configure test-arm64 package-arm64 bench bench-kernel sanitize asan-build asan tsan fuzz-smoke fuzz soak clean help

all: build

help:
	@sed -n '1,11p' Makefile | sed 's/^# \{0,1\}//'

deps:
	@scripts/install-deps

configure: deps
	@cmake --preset $(PRESET) -DTOUCHLINE_WERROR=$(WERROR) $(CI_FLAGS) >/dev/null

build: configure
	@cmake --build $(BUILD_DIR) -j $(JOBS)

run: build
	$(BUILD_DIR)/apps/touchline run --board boards/sim.toml --summary $(BUILD_DIR)/summary.json --plot $(BUILD_DIR)/run.png

test: build
	ctest --test-dir $(BUILD_DIR) --output-on-failure -j $(JOBS)

# Debian packages (CPack) in build/packages: touchline and libtouchline-dev, then checked
# unpacked (scripts/check-packages). docs/deploy.md.
package: build
	@cd $(BUILD_DIR) && cpack -G DEB
	@scripts/check-packages $(BUILD_DIR)

# ... and installed with apt into a fresh Debian 12 (mmdebstrap; two minutes, 60 MB
# fetched from Debian's archive), where it runs sim.toml.
package-check-clean: package
	@scripts/install-deps --package-check
	@scripts/check-packages $(BUILD_DIR) --clean-system

# arm64 (docs/deploy.md): the cross build of preset arm64 (crossbuild-essential-arm64,
# against a sysroot of Debian's arm64 -dev packages that scripts/arm64-sysroot unpacks into
# build-arm64/sysroot once), and the unit tests of the libraries under qemu-aarch64. Not in
# make test, nor in CI: a cross build of the libraries takes tens of minutes on 2 cores.
ARM64_TESTS := hal_test dxl_control_table_test dxl_protocol_test dxl_bus_test dxl_emulator_test image_test ppm_test \
  executive_test debounce_test quadrature_test velocity_pid_test wheel_controller_test control_test behaviour_test \
  mocks_test qr_render_test vision_basics_test head_history_test undistort_table_test localization_test \
  localization_ekf_test odometry_steps_test robot_localizer_test
arm64-configure:
	@scripts/install-deps --arm64
	@scripts/arm64-sysroot build-arm64/sysroot
	@cmake --preset arm64 -DTOUCHLINE_WERROR=$(WERROR) >/dev/null

test-arm64: arm64-configure
	@cmake --build build-arm64 -j $(JOBS) --target $(ARM64_TESTS)
	ctest --test-dir build-arm64 --output-on-failure -j $(JOBS) -LE kernel -E '^Package\.|_NOT_BUILT$$'

# The arm64 packages (the whole program, cross-built) into build-arm64/packages.
package-arm64: arm64-configure
	@cmake --build build-arm64 -j $(JOBS) --target touchline
	@cd build-arm64 && cpack -G DEB

# Every benchmark, 10 repetitions, medians in build/bench/NAME.json; then the pairs compared.
BENCHMARKS := executive_bench render_bench dxl_bench qr_bench vision_bench localization_bench
bench: build
	@mkdir -p $(BUILD_DIR)/bench
	@for b in $(BENCHMARKS); do \
	  echo "== $$b"; \
	  $(BUILD_DIR)/tests/$$b --benchmark_repetitions=10 --benchmark_report_aggregates_only=true \
	    --benchmark_out=$(BUILD_DIR)/bench/$$b.json --benchmark_out_format=json || exit 1; \
	done
	@$(BUILD_DIR)/tests/bench-compare $(BUILD_DIR)/bench/*.json
	@$(MAKE) --no-print-directory bench-kernel

# The V4L2 backend against OpenCV's capture on vivid, inside the kernel bench's guest
# (docs/camera.md). Installs OpenCV's videoio first; emulated time: read the ratio only.
bench-kernel:
	@scripts/install-deps --bench-kernel
	@$(MAKE) --no-print-directory build
	@cmake --build $(BUILD_DIR) --target v4l2_bench
	@tests/kernel/kbench run --name v4l2_bench --cache $(BUILD_DIR)/kernel-bench --timeout 900 \
	  --test $(BUILD_DIR)/tests/kernel/v4l2_bench --module vivid --module-args "vivid n_devs=1 node_types=0x101" \
	  --env BENCHMARK_COLOR=false
	@grep -E "V4l2Frame/(touchline|baseline).*_median" $(BUILD_DIR)/kernel-bench/tests/v4l2_bench/console.log | \
	  awk '{ cpu[$$1 ~ /touchline/ ? "t" : "b"] = $$4 } END { printf "CPU per frame, touchline / OpenCV: %.2f\n", cpu["t"] / cpu["b"] }'
	@grep -E "V4l2Frame/(touchline|baseline).*_median" $(BUILD_DIR)/kernel-bench/tests/v4l2_bench/console.log

# The sanitizer trees (docs/reliability.md), both clang 14 at -O1. build-asan: the asan
# suite (every test program but the real-clock and CLI-process ones) under the address and
# undefined-behaviour sanitizers, and the fuzzers. build-tsan: the tsan suite (the
# executive's and the drivers' threaded tests) under the thread sanitizer. Any report fails
# the target. CI runs `make sanitize` after `make test`.
FUZZ_SMOKE_S ?= 30
FUZZ_S ?= 600
SANITIZER_ENV := ASAN_OPTIONS=detect_leaks=1 \
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 TSAN_OPTIONS=halt_on_error=1:second_deadlock_stack=1
sanitize: asan fuzz-smoke tsan

asan-build: deps
	@cmake --preset asan -DTOUCHLINE_WERROR=$(WERROR) >/dev/null
	@cmake --build build-asan -j $(JOBS) --target asan_suite fuzzers

# Whole matches that take 15 s to two minutes each under ASan (measured), left out to keep
# CI near its 30 minutes: the shorter Run, Recorded and SteadyState tests play the same
# code, SimFaults the devices' faults, the qr_landmark and sanbot tests the codes' checks.
# The fault matrix, the kidnapping and the untrusted codes are whole matches too (20 to
# 40 s each under ASan).
ASAN_SKIP := ^(BallBlaster/FaultMatrix\..*|FaultMatrix\..*|Sanbot/UntrustedCode\..*|UntrustedCodes\..*|OmniLCorners\.TheBoardsCalibrationSamples.*|Recorded\.SanbotSauroAndTheBallBlaster.*|SteadyState\.ARouteWithStops.*|Run\.(TheSauroBoardLocates.*|TheSameSeedGivesTheSameTraceHash|DifferentSeedsGiveDifferentTraceHashes|BallHeldComesOnly.*|TheBallBlasterScoresAGoalAMinuteOnTheFusedPose|AgainstAStandingOpponent.*|TheSanbotRobotReads.*|TheErsowRobotsStaticFixes.*|AfterAKidnapping.*|ThePotentialFieldPlannerScoresToo|TheAvbslsBoardFuses.*|AStallAgainstARobot.*|TheFusedFilterBeatsOdometry.*)|RunPlot\.EverySampleBoardDrawsItsTruth|Avbsls\.OnRenderedFramesOfTheKidSizeField.*)$$
asan: asan-build
	$(SANITIZER_ENV) ctest --test-dir build-asan -L asan -E '$(ASAN_SKIP)' --output-on-failure -j $(JOBS)

tsan: deps
	@cmake --preset tsan -DTOUCHLINE_WERROR=$(WERROR) >/dev/null
	@cmake --build build-tsan -j $(JOBS) --target tsan_suite
	$(SANITIZER_ENV) ctest --test-dir build-tsan -L tsan --output-on-failure -j $(JOBS)

# The soak (docs/reliability.md#the-soak): an hour of the Ball Blaster's match in virtual
# time with random faults (about 5 minutes here); make test runs three minutes of it.
SOAK_S ?= 3600
soak: build
	TOUCHLINE_SOAK_S=$(SOAK_S) $(BUILD_DIR)/tests/soak_test

# Every fuzzer from its seed corpus (fuzz/corpus), FUZZ_SMOKE_S seconds each in CI,
# FUZZ_S (10 minutes) each for make fuzz.
fuzz-smoke: asan-build
	@scripts/fuzz $(FUZZ_SMOKE_S)

fuzz: asan-build
	@scripts/fuzz $(FUZZ_S)

clean:
	rm -rf build build-debug build-asan build-tsan build-arm64
