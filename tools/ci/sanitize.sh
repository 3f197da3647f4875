#!/usr/bin/env bash
# AddressSanitizer + UndefinedBehaviorSanitizer build of the modules without OpenVDB
# (core, cache, formats, surface) and their tests, plus the hard-case tests that need no
# OpenVDB (tests/hardcases: test_hardcases). Any sanitizer report fails the run.
#
#   tools/ci/sanitize.sh [BUILD_DIR=build-asan]
#
# Prints the time of the build and of the tests at the end. Measured here (2 cores shared with
# other builds, load ~7): build 379 s + tests 27 s (101 tests) = 406 s; a quiet CI machine is faster.
# The lead decides whether .ci/run calls it.
set -euo pipefail
here="$(cd "$(dirname "$0")/../.." && pwd)"
build="${1:-$here/build-asan}"
jobs="${ANISO_JOBS:-2}"
start=$(date +%s)
cmake -S "$here" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DANISO_SANITIZE=ON \
  -DANISO_MODULES="core;cache;formats;surface" -DANISO_TOOLS="" -DANISO_BUILD_BENCH=OFF
ninja -C "$build" -j"$jobs"
built=$(date +%s)
# halt_on_error: a UBSan report is a failure, not a warning. Leaks: HDF5 and TBB keep
# process-lifetime allocations that LeakSanitizer would report; leaks are not checked here.
export ASAN_OPTIONS="detect_leaks=0:abort_on_error=1:strict_string_checks=1:${ASAN_OPTIONS:-}"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:${UBSAN_OPTIONS:-}"
status=0
ctest --test-dir "$build" -j"$jobs" --output-on-failure || status=$?
end=$(date +%s)
echo "sanitize.sh: build $((built - start)) s, tests $((end - built)) s, total $((end - start)) s (exit $status)"
exit $status
