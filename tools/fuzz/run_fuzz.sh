#!/usr/bin/env bash
# Fuzzes every particle-file reader (readParticleFile: H5Part, PySPH, BGEO, VTK) with libFuzzer,
# AddressSanitizer and UndefinedBehaviorSanitizer, for a bounded time per format.
#
#   tools/fuzz/run_fuzz.sh [SECONDS_PER_FORMAT=60] [--hdf5-lib SECONDS]
#
# Builds fuzz/fuzz_read_particles.cc with clang in build-fuzz/ (its own folder; needs
# `apt-get install clang libclang-rt-14-dev`), writes seed corpora (fuzz/make_seeds.py: small
# valid files of each format), then runs the target once per format from its seeds. Crash inputs
# land in build-fuzz/artifacts/; copy each into tests/hardcases/regressions/ (the test
# HardRegressions.FilesFoundByFuzzingNeverCrash reads every file there) once it is fixed.
# --hdf5-lib S also fuzzes the HDF5 formats in-process (ANISO_READ_ISOLATION=0) for S seconds
# each: that finds crashes inside the HDF5 library itself, which the production path (a child
# process) turns into InputError; keep those as regressions/hdf5lib-*.
# Exit code: 0 when the production path never crashed, 1 otherwise. Not run in CI (too slow):
# measured: build 12 s (ccache-free, 3 modules), then SECONDS_PER_FORMAT x 4, plus 2 x S with
# --hdf5-lib S: `run_fuzz.sh 45 --hdf5-lib 20` took 284 s; the default 60 s per format ~4.5 min.
set -euo pipefail
here="$(cd "$(dirname "$0")/../.." && pwd)"
seconds="${1:-60}"
hdf5lib=0
if [[ "${2:-}" == "--hdf5-lib" ]]; then hdf5lib="${3:-60}"; fi
build="$here/build-fuzz"
start=$(date +%s)

command -v clang++ >/dev/null || { echo "run_fuzz.sh: clang++ not found (apt-get install clang libclang-rt-14-dev)" >&2; exit 2; }
flags="-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g -O1"
cmake -S "$here" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Debug \
  -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_C_FLAGS="$flags" -DCMAKE_CXX_FLAGS="$flags" \
  -DANISO_MODULES="core;cache;formats" -DANISO_TOOLS="fuzz" \
  -DANISO_BUILD_TESTS=OFF -DANISO_BUILD_BENCH=OFF >"$build.configure.log" 2>&1 \
  || { cat "$build.configure.log"; exit 2; }
ninja -C "$build" -j2 fuzz_read_particles
target="$build/tools/fuzz/fuzz_read_particles"
built=$(date +%s)
echo "run_fuzz.sh: built in $((built - start)) s"

seeds="$build/seeds"
rm -rf "$seeds" && python3 "$here/fuzz/make_seeds.py" "$seeds"
mkdir -p "$build/artifacts"
export ASAN_OPTIONS="detect_leaks=0:allocator_may_return_null=1:${ASAN_OPTIONS:-}"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:${UBSAN_OPTIONS:-}"

crashed=0
run() {  # run NAME SECONDS [env...]
  local name="$1" secs="$2"; shift 2
  local corpus="$build/corpus/$name"
  mkdir -p "$corpus"
  local fmt="${name%-inproc}"
  cp -n "$seeds/$fmt"/* "$corpus"/ 2>/dev/null || true
  echo "run_fuzz.sh: fuzzing $name for $secs s"
  local log="$build/fuzz-$name.log"
  if env "$@" "$target" -max_total_time="$secs" -timeout=30 -rss_limit_mb=4096 -max_len=65536 \
        -print_final_stats=1 -artifact_prefix="$build/artifacts/$name-" "$corpus" >"$log" 2>&1; then
    echo "run_fuzz.sh: $name: no crash ($(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo '?') runs)"
    return 0
  fi
  echo "run_fuzz.sh: $name: CRASH (log $log):"
  grep -E "ERROR|SUMMARY|Test unit written" "$log" | head -5
  return 1
}
for fmt in h5part pysph bgeo vtk; do
  run "$fmt" "$seconds" ANISO_READ_ISOLATION=1 || crashed=1
done
if [[ "$hdf5lib" != 0 ]]; then
  for fmt in h5part pysph; do
    run "$fmt-inproc" "$hdf5lib" ANISO_READ_ISOLATION=0 || echo "run_fuzz.sh: (in-process HDF5 crashes are expected: keep them as regressions/hdf5lib-*)"
  done
fi
echo "run_fuzz.sh: total $(( $(date +%s) - start )) s; artifacts in $build/artifacts"
exit $crashed
