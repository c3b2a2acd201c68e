#!/usr/bin/env bash
# make test's runner: ctest, then pytest, each whatever the other gave. It fails when either
# failed or ran no test, and ends with one line of the counts of both.
#   tools/run-tests.sh BUILD_DIR JOBS PYTEST_COMMAND...
set -uo pipefail
build=$1 jobs=$2
shift 2
log=$(mktemp)
trap 'rm -f "$log"' EXIT

ctest --test-dir "$build" --output-on-failure --no-tests=error -j "$jobs" 2>&1 | tee "$log"
ctest_rc=${PIPESTATUS[0]}
# "100% tests passed, 0 tests failed out of 438"
read -r c_failed c_total < <(sed -nE 's/.* ([0-9]+) tests failed out of ([0-9]+).*/\1 \2/p' "$log" | tail -1)
c_failed=${c_failed:-0} c_total=${c_total:-0}

env "$@" 2>&1 | tee "$log"
py_rc=${PIPESTATUS[0]}
# pytest -q's last line: "3 failed, 470 passed, 2 skipped in 312.4s"
summary=$(grep -E '^(=+ )?[0-9]+ (passed|failed|error|errors|skipped|deselected)' "$log" | tail -1)
count() { grep -oE "[0-9]+ $1" <<<"$summary" | grep -oE '^[0-9]+' | head -1; }
p_passed=$(count passed) p_failed=$(count failed) p_errors=$(count 'errors?')
p_passed=${p_passed:-0} p_failed=$(( ${p_failed:-0} + ${p_errors:-0} ))

status=0
if [ "$ctest_rc" -ne 0 ]; then echo "make test: ctest failed (exit $ctest_rc)"; status=1; fi
if [ "$c_total" -eq 0 ]; then echo "make test: ctest ran no test"; status=1; fi
if [ "$py_rc" -ne 0 ]; then echo "make test: pytest failed (exit $py_rc${summary:+: $summary})"; status=1; fi
if [ $((p_passed + p_failed)) -eq 0 ]; then echo "make test: pytest ran no test"; status=1; fi
echo "make test: ctest $((c_total - c_failed)) of $c_total passed; pytest ${summary:-no summary line}"
echo "tests: $((c_total - c_failed + p_passed)) passed, $((c_failed + p_failed)) failed"
exit $status
