#!/usr/bin/env bash
# Build the firmware example (see firmware.cpp):
#   1. cross-compile for a Cortex-M4F with arm-none-eabi-g++ (newlib-nano,
#      no exceptions, no RTTI, no heap), fail if malloc/_sbrk got linked,
#      report flash/RAM (arm-none-eabi-size) and the worst stack of control_step
#      and of the SysTick ISR; also link the deliberately broken image (FPU
#      off) that `make firmware-run` must see fail;
#   2. build the same source for the host (-fno-exceptions -fno-rtti) and run it.
# -ffp-contract=off on both: no fused multiply-adds, so the two builds round alike.
# Usage: examples/firmware/build.sh [OUT_DIR]   (default build-firmware)
set -euo pipefail
HERE="$(cd "$(dirname "$0")" && pwd)"
ROOT="$(cd "$HERE/../.." && pwd)"
OUT="${1:-build-firmware}"
mkdir -p "$OUT/arm" "$OUT/host"
OUT="$(cd "$OUT" && pwd)"
EIGEN_INC="${EIGEN_INC:-/usr/include/eigen3}"

COMMON=(-std=c++17 -DNDEBUG -DEIGEN_NO_DEBUG -DEIGEN_NO_IO -I"$ROOT/include" -I"$HERE" -isystem "$EIGEN_INC"
        -fno-exceptions -fno-rtti -fno-threadsafe-statics -fno-use-cxa-atexit -fno-math-errno -ffp-contract=off
        -Wall -Wextra -Wshadow -Wdouble-promotion -Werror)
ARCH=(-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16)
CXX_ARM="${CXX_ARM:-arm-none-eabi-g++}"

echo "firmware: cross-compiling for Cortex-M4F"
for src in firmware firmware_report startup target_main; do
  (cd "$OUT/arm" && "$CXX_ARM" "${ARCH[@]}" "${COMMON[@]}" -Os -ffunction-sections -fdata-sections \
     -fstack-usage -fcallgraph-info=su -c "$HERE/$src.cpp" -o "$src.o")
done
# The deliberately broken image of `make firmware-run`: the FPU left disabled.
"$CXX_ARM" "${ARCH[@]}" "${COMMON[@]}" -Os -ffunction-sections -fdata-sections -DFIRMWARE_BROKEN_NO_FPU \
  -c "$HERE/startup.cpp" -o "$OUT/arm/startup_nofpu.o"
link() {  # link OUTPUT.elf STARTUP.o
  "$CXX_ARM" "${ARCH[@]}" -Os --specs=nano.specs -nostartfiles -T "$HERE/cortex_m4.ld" \
    -Wl,--gc-sections -Wl,-Map="${1%.elf}.map" -Wl,--cref -Wl,--no-warn-rwx-segments \
    -o "$1" "$OUT/arm/firmware.o" "$OUT/arm/firmware_report.o" "$OUT/arm/target_main.o" "$2" -lm
}
link "$OUT/arm/firmware.elf" "$OUT/arm/startup.o"
link "$OUT/arm/firmware_nofpu.elf" "$OUT/arm/startup_nofpu.o"

# No heap: none of the allocator's symbols may be in the image or the map.
heap_re='\b(malloc|_malloc_r|calloc|_calloc_r|realloc|_realloc_r|free|_free_r|_sbrk|_sbrk_r)\b'
if grep -Eq "$heap_re" "$OUT/arm/firmware.map" || arm-none-eabi-nm "$OUT/arm/firmware.elf" | grep -Eq " $heap_re\$"; then
  echo "firmware: FAIL: the heap is linked in:" >&2
  grep -En "$heap_re" "$OUT/arm/firmware.map" | head -20 >&2
  exit 1
fi
echo "firmware: no malloc/free/_sbrk in the map file or the image"
arm-none-eabi-size -A "$OUT/arm/firmware.elf" | tee "$OUT/arm/size.txt" |
  grep -E '^\.(isr_vector|text|ARM|init_array|data|bss|stack|probe)|section' || true
# Flash: everything loaded at 0x08000000 (and .data's initial values); RAM:
# 0x20000000-0x2000ffff (.data, .bss, the stack); .probe is the cost
# measurement's, outside the firmware's RAM.
awk '$3 ~ /^[0-9]+$/ && $3 >= 134217728 && $3 < 134479872 { flash += $2 }
     $1 == ".data" { flash += $2 }
     $3 ~ /^[0-9]+$/ && $3 >= 536870912 && $3 < 536936448 { ram += $2 }
     $1 == ".probe" { probe = $2 }
     END { printf "firmware: flash %d B of 262144, RAM %d B of 65536 (the 8192 B stack included); probe buffers %d B (cost measurement only)\n", flash, ram, probe }' \
  "$OUT/arm/size.txt"
python3 "$HERE/stack_report.py" control_step "$OUT"/arm/*.ci | tee "$OUT/arm/stack.txt"
python3 "$HERE/stack_report.py" SysTick_Handler "$OUT"/arm/*.ci | tee "$OUT/arm/stack_isr.txt"

echo "firmware: host build (-fno-exceptions -fno-rtti) and run"
# EIGEN_DONT_VECTORIZE: the M4 has no SIMD, so Eigen's float code on the
# host takes the same scalar paths (firmware_run.py compares the two runs).
"${CXX_HOST:-g++}" "${COMMON[@]}" -DEIGEN_DONT_VECTORIZE -O2 -o "$OUT/host/firmware_host" \
  "$HERE/firmware.cpp" "$HERE/firmware_report.cpp" "$HERE/host_main.cpp"
"$OUT/host/firmware_host" | tee "$OUT/host/run.txt"
