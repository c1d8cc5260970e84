# The two commands of the quick start, and a few more. Every target installs what is
# missing first (scripts/install-deps: Debian packages, as root or through sudo).
#
#   make run     build, and run the default simulated robot (boards/sim.toml); plot in build/run.png
#   make test    build, and run every test
#
# Others: make build, make deps, make package, make package-check-clean, make test-arm64, make package-arm64, make bench, make bench-kernel, make asan, make tsan, make clean,
# make help.

PRESET ?= default
BUILD_DIR := $(if $(filter default,$(PRESET)),build,build-$(PRESET))
# CI (CI=true) turns warnings into errors.
WERROR := $(if $(CI),ON,OFF)
JOBS ?= $(shell nproc 2>/dev/null || echo 2)

.PHONY: all deps configure build run test package package-check-clean arm64-configure test-arm64 package-arm64 bench bench-kernel asan tsan clean help

all: build

help:
	@sed -n '1,9p' Makefile | sed 's/^# \{0,1\}//'

deps:
	@scripts/install-deps

configure: deps
	@cmake --preset $(PRESET) -DTOUCHLINE_WERROR=$(WERROR) >/dev/null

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

asan:
	@$(MAKE) --no-print-directory test PRESET=asan

tsan:
	@$(MAKE) --no-print-directory test PRESET=tsan

clean:
	rm -rf build build-debug build-asan build-tsan build-arm64
