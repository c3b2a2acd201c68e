#!/usr/bin/env bash
# Run each fuzzer for SECONDS from its seed corpus (tests/fuzz/corpus/NAME/,
# read-only) into a working corpus in BUILD/corpus-NAME. Findings
# (crash-*, timeout-*) land in BUILD/findings-NAME/; the script fails if any.
# Usage: tests/fuzz/run.sh BUILD SECONDS
set -euo pipefail
HERE="$(cd "$(dirname "$0")" && pwd)"
BUILD="$(cd "$1" && pwd)"
SECONDS_EACH="${2:-60}"
export ASAN_OPTIONS="halt_on_error=1:detect_leaks=1"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
status=0
for name in controller config; do
  work="$BUILD/corpus-$name"
  findings="$BUILD/findings-$name"
  mkdir -p "$work" "$findings"
  echo "fuzz: $name for ${SECONDS_EACH}s"
  if ! "$BUILD/fuzz_$name" -max_total_time="$SECONDS_EACH" -print_final_stats=1 -timeout=25 -rss_limit_mb=2048 \
       -max_len=4096 -artifact_prefix="$findings/" "$work" "$HERE/corpus/$name" 2>"$BUILD/fuzz_$name.log"; then
    status=1
  fi
  grep -E "stat::number_of_executed_units|stat::peak_rss_mb|^#[0-9]+ +DONE" "$BUILD/fuzz_$name.log" || true
  grep -E "ERROR|runtime error|fuzz_(config|controller):|SUMMARY" "$BUILD/fuzz_$name.log" | head -20 || true
  ls "$findings" | sed 's/^/  finding: /' || true
done
exit $status
