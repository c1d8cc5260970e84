# The two commands of the quick start, and a few more. Every target installs what is
# missing first (scripts/install-deps: Debian packages, as root or through sudo).
#
#   make run     build, and run the default simulated robot (boards/sim.toml); plot in build/run.png
#   make test    build, and run every test
#
# Others: make build, make deps, make package, make package-check-clean, make bench, make bench-kernel, make asan, make tsan, make clean,
# make help.

PRESET ?= default
BUILD_DIR := $(if $(filter default,$(PRESET)),build,build-$(PRESET))
# CI (CI=true) turns warnings into errors.
WERROR := $(if $(CI),ON,OFF)
JOBS ?= $(shell nproc 2>/dev/null || echo 2)

.PHONY: all deps configure build run test package package-check-clean bench bench-kernel asan tsan clean help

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
	rm -rf build build-debug build-asan build-tsan
