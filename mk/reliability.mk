# Reliability: sanitizers, fuzzing, the firmware build and the soak run.
#
#   make test-sanitize   the whole ctest suite under ASan + UBSan (build-sanitize/, Clang)
#   make firmware        cross-compile examples/firmware for a Cortex-M4F, check
#                        that no heap is linked, report flash/RAM and stack; and
#                        run the host build of the same source (-fno-exceptions -fno-rtti)
#   make firmware-run    run that image in QEMU (an STM32F405, Cortex-M4F): the
#                        scenario with all five controllers against the host build,
#                        instructions per control step, stack high-water mark, the
#                        1 kHz budget; and an image without the FPU enabled must fail
#   make fuzz            libFuzzer (clang 14): controller steps and the YAML loader,
#                        FUZZ_SECONDS each (default 60), from tests/fuzz/corpus/
#   make soak            10^7 control periods of adaptive-nn on circular_mismatch
#                        (SOAK_PERIODS=... for a quick run)
#
# None of these is part of `make test`. Each installs what it needs with
# tools/install-deps.sh.

SAN_BUILD ?= build-sanitize
FUZZ_BUILD ?= build-fuzz
FW_BUILD ?= build-firmware
SOAK_BUILD ?= build-soak
FUZZ_SECONDS ?= 60
SOAK_PERIODS ?= 10000000

# -O1 -g1: the sanitizers' recommended optimisation, and line tables for their
# reports. With Clang, -O2 built the tree in the same time (441 s against
# ~450 s) and its tests took no less (583 CPU-s of tests at -O1, 623 at -O2):
# the instrumentation (stack-use-after-return's fake frames above all), not
# the optimisation, is their cost. (With GCC, -O2 -g took 2.3x as long to
# build, and -finline-functions 1.5x.)
SAN_OPT ?= -O1 -g1 -DNDEBUG

SAN_ENV := ASAN_OPTIONS=halt_on_error=1:detect_leaks=1:abort_on_error=0:strict_string_checks=1:detect_stack_use_after_return=1 \
           UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1

SAN_PACKAGES := clang libclang-rt-14-dev
FW_PACKAGES := gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-dev libstdc++-arm-none-eabi-newlib python3
FW_SOURCES := $(wildcard examples/firmware/*) $(wildcard include/backstep/*.hpp)

.PHONY: sanitize-deps test-sanitize-build test-sanitize firmware firmware-run fuzz fuzz-build soak

# Clang, not the GCC of build/: its front end instantiates the network tests'
# templates 3.5x as fast (test_sigmoid_net_realtime.cpp: 19 CPU-s of
# -fsyntax-only against GCC's 68), so the instrumented tree builds in half the
# time (cold, 2 cores: ~450 s against ~890 s), and the suite is compiled by a
# second compiler. test-sanitize-build alone: CI starts it beside make test.
sanitize-deps: deps
	@./tools/install-deps.sh $(SAN_PACKAGES)

test-sanitize-build: sanitize-deps
	cmake -S . -B $(SAN_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DBACKSTEP_SANITIZE=ON \
	  -DCMAKE_CXX_COMPILER=$$(command -v clang++-14 || command -v clang++) \
	  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="$(SAN_OPT)" \
	  -DBACKSTEP_WERROR=$(WERROR) $(CMAKE_FLAGS)
	$(SAN_ENV) cmake --build $(SAN_BUILD) -j $(JOBS)

test-sanitize: test-sanitize-build
	$(SAN_ENV) ctest --test-dir $(SAN_BUILD) --output-on-failure -j $(JOBS)

firmware: deps
	@./tools/install-deps.sh $(FW_PACKAGES)
	./examples/firmware/build.sh $(FW_BUILD)

# After `make firmware` (as CI runs them) the image is current and not rebuilt.
$(FW_BUILD)/arm/firmware.elf: $(FW_SOURCES) | deps
	@./tools/install-deps.sh $(FW_PACKAGES)
	./examples/firmware/build.sh $(FW_BUILD)

firmware-run: $(FW_BUILD)/arm/firmware.elf
	@./tools/install-deps.sh qemu-system-arm
	python3 examples/firmware/firmware_run.py $(FW_BUILD)

fuzz-build: deps
	@./tools/install-deps.sh $(SAN_PACKAGES)
	cmake -S tests/fuzz -B $(FUZZ_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	  -DCMAKE_CXX_COMPILER=$$(command -v clang++-14 || command -v clang++)
	cmake --build $(FUZZ_BUILD) -j $(JOBS)

fuzz: fuzz-build
	./tests/fuzz/run.sh $(FUZZ_BUILD) $(FUZZ_SECONDS)

soak: deps
	cmake -S examples -B $(SOAK_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release
	cmake --build $(SOAK_BUILD) -j $(JOBS) --target backstep_soak
	./$(SOAK_BUILD)/backstep_soak $(SOAK_PERIODS)
