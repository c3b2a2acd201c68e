# ARM64 (AArch64: the Raspberry Pi 4/5, the Jetsons), cross-built and run under QEMU.
#
#   make test-arm64        cross-build the library, the CLI and the C++ tests for aarch64
#                          (Debian's g++-aarch64-linux-gnu, cmake/aarch64-linux-gnu.cmake)
#                          into build-arm64/ and run the whole ctest suite under qemu-aarch64
#                          (user mode); the batch tests run the NEON and the baseline kernel
#   make bench-instr-arm64 instructions per control step and per robot-period of the batch
#                          kernel on aarch64 and, beside them, x86-64, both counted by one
#                          QEMU TCG plugin (bench/qemu_insn_count.c, bench/instr_qemu.py)
#                          -> out/bench/instructions-arm64.json
#
# Not part of make test or CI (cold, 2 cores: docs/development.md has its time). The Python
# extension is not cross-built, so the pytest suite does not run here (make test runs it on
# the host). The arm64 libraries come from Debian multiarch (the packages with :arm64):
# tools/install-deps.sh adds the architecture when such a package is missing.

ARM64_BUILD ?= build-arm64
ARM64_BENCH_BUILD ?= build-arm64-bench
ARM64_JOBS ?= $(JOBS)
# Co-installable beside the host's amd64 packages (Multi-Arch: same). libyaml-cpp-dev is not:
# installing its :arm64 package removes the host's libyaml-cpp-dev (and with it make test's
# build), so its files are unpacked from the downloaded package into $(ARM64_YAML_ROOT) instead,
# where cmake/aarch64-linux-gnu.cmake finds them; its shared library (libyaml-cpp0.7) comes too.
ARM64_PACKAGES := g++-aarch64-linux-gnu qemu-user libgtest-dev:arm64 python3
ARM64_UNPACKED := libyaml-cpp-dev:arm64 libyaml-cpp0.7:arm64
ARM64_YAML_ROOT := .arm64-sysroot
ARM64_TOOLCHAIN := cmake/aarch64-linux-gnu.cmake
ARM64_PLUGIN := $(ARM64_BENCH_BUILD)/libqemu_insn_count.so

.PHONY: arm64-deps test-arm64 test-arm64-build bench-instr-arm64

arm64-deps: deps $(ARM64_YAML_ROOT)/.unpacked
	@./tools/install-deps.sh $(ARM64_PACKAGES)

# apt-get download needs the arm64 package lists: install-deps.sh (libgtest-dev:arm64) adds them.
$(ARM64_YAML_ROOT)/.unpacked: | deps
	@./tools/install-deps.sh $(ARM64_PACKAGES)
	@rm -rf $(ARM64_YAML_ROOT) && mkdir -p $(ARM64_YAML_ROOT)/debs
	cd $(ARM64_YAML_ROOT)/debs && apt-get download -qq -o APT::Sandbox::User=root $(ARM64_UNPACKED)
	for deb in $(ARM64_YAML_ROOT)/debs/*.deb; do dpkg-deb -x "$$deb" $(ARM64_YAML_ROOT); done
	@touch $@

test-arm64-build: arm64-deps docs-deps
	cmake -S . -B $(ARM64_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_TOOLCHAIN_FILE=$(ARM64_TOOLCHAIN) \
	  -DBACKSTEP_WERROR=$(WERROR) $(CMAKE_FLAGS)
	cmake --build $(ARM64_BUILD) -j $(ARM64_JOBS)

test-arm64: test-arm64-build
	@echo "test-arm64: the pytest suite needs the Python extension, which is not cross-built: not run here (make test)"
	ctest --test-dir $(ARM64_BUILD) --output-on-failure -j $(ARM64_JOBS)

# The plugin is a host shared object (QEMU loads it); the drivers (bench/qemu/CMakeLists.txt)
# are built twice, for aarch64 and for the host, and counted under the same plugin.
$(ARM64_PLUGIN): bench/qemu_insn_count.c | arm64-deps
	@mkdir -p $(ARM64_BENCH_BUILD)
	gcc -O2 -shared -fPIC -Wall -Wextra -o $@ $<

bench-instr-arm64: arm64-deps $(ARM64_PLUGIN)
	cmake -S bench/qemu -B $(ARM64_BENCH_BUILD)/aarch64-build -G Ninja -DCMAKE_BUILD_TYPE=Release \
	  -DCMAKE_TOOLCHAIN_FILE=$(CURDIR)/$(ARM64_TOOLCHAIN) -DCMAKE_RUNTIME_OUTPUT_DIRECTORY=$(CURDIR)/$(ARM64_BENCH_BUILD)/aarch64 \
	  -DBACKSTEP_WERROR=$(WERROR) >/dev/null
	cmake --build $(ARM64_BENCH_BUILD)/aarch64-build -j $(ARM64_JOBS) --target backstep_instr backstep_batch_instr
	cmake -S bench/qemu -B $(ARM64_BENCH_BUILD)/x86-64-build -G Ninja -DCMAKE_BUILD_TYPE=Release \
	  -DCMAKE_RUNTIME_OUTPUT_DIRECTORY=$(CURDIR)/$(ARM64_BENCH_BUILD)/x86-64 -DBACKSTEP_WERROR=$(WERROR) >/dev/null
	cmake --build $(ARM64_BENCH_BUILD)/x86-64-build -j $(ARM64_JOBS) --target backstep_instr backstep_batch_instr
	@mkdir -p $(BENCH_OUT)
	python3 bench/instr_qemu.py --build $(ARM64_BENCH_BUILD) --plugin $(ARM64_PLUGIN) --jobs $(ARM64_JOBS) \
	  --out $(BENCH_OUT)/instructions-arm64.json
