#!/usr/bin/env bash
# Build the firmware example (see firmware.cpp):
#   1. cross-compile for a Cortex-M4F with arm-none-eabi-g++ (newlib-nano,
#      no exceptions, no RTTI, no heap), fail if malloc/_sbrk got linked,
#      report flash/RAM (arm-none-eabi-size) and the worst stack of control_step;
#   2. build the same source for the host (-fno-exceptions -fno-rtti) and run it.
# Usage: examples/firmware/build.sh [OUT_DIR]   (default build-firmware)
set -euo pipefail
HERE="$(cd "$(dirname "$0")" && pwd)"
ROOT="$(cd "$HERE/../.." && pwd)"
OUT="${1:-build-firmware}"
mkdir -p "$OUT/arm" "$OUT/host"
OUT="$(cd "$OUT" && pwd)"
EIGEN_INC="${EIGEN_INC:-/usr/include/eigen3}"

COMMON=(-std=c++17 -DNDEBUG -DEIGEN_NO_DEBUG -DEIGEN_NO_IO -I"$ROOT/include" -I"$HERE" -isystem "$EIGEN_INC"
        -fno-exceptions -fno-rtti -fno-threadsafe-statics -fno-use-cxa-atexit -fno-math-errno
        -Wall -Wextra -Wshadow -Wdouble-promotion -Werror)
ARCH=(-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16)
CXX_ARM="${CXX_ARM:-arm-none-eabi-g++}"

echo "firmware: cross-compiling for Cortex-M4F"
for src in firmware startup; do
  (cd "$OUT/arm" && "$CXX_ARM" "${ARCH[@]}" "${COMMON[@]}" -Os -ffunction-sections -fdata-sections \
     -fstack-usage -fcallgraph-info=su -c "$HERE/$src.cpp" -o "$src.o")
done
"$CXX_ARM" "${ARCH[@]}" -Os --specs=nano.specs -nostartfiles -T "$HERE/cortex_m4.ld" \
  -Wl,--gc-sections -Wl,-Map="$OUT/arm/firmware.map" -Wl,--cref -Wl,--no-warn-rwx-segments \
  -o "$OUT/arm/firmware.elf" "$OUT/arm/firmware.o" "$OUT/arm/startup.o" -lm

# No heap: none of the allocator's symbols may be in the image or the map.
heap_re='\b(malloc|_malloc_r|calloc|_calloc_r|realloc|_realloc_r|free|_free_r|_sbrk|_sbrk_r)\b'
if grep -Eq "$heap_re" "$OUT/arm/firmware.map" || arm-none-eabi-nm "$OUT/arm/firmware.elf" | grep -Eq " $heap_re\$"; then
  echo "firmware: FAIL: the heap is linked in:" >&2
  grep -En "$heap_re" "$OUT/arm/firmware.map" | head -20 >&2
  exit 1
fi
echo "firmware: no malloc/free/_sbrk in the map file or the image"
arm-none-eabi-size -A "$OUT/arm/firmware.elf" | grep -E '^\.(isr_vector|text|ARM|init_array|data|bss|stack)|section' || true
arm-none-eabi-size -B "$OUT/arm/firmware.elf" | tee "$OUT/arm/size.txt"
read -r text data bss _ < <(tail -1 "$OUT/arm/size.txt")
echo "firmware: flash $((text + data)) B of 262144, RAM $((data + bss)) B of 65536 (bss includes the 8192 B stack)"
python3 "$HERE/stack_report.py" control_step "$OUT"/arm/*.ci | tee "$OUT/arm/stack.txt"

echo "firmware: host build (-fno-exceptions -fno-rtti) and run"
"${CXX_HOST:-g++}" "${COMMON[@]}" -O2 -o "$OUT/host/firmware_host" "$HERE/firmware.cpp" "$HERE/host_main.cpp"
"$OUT/host/firmware_host"
