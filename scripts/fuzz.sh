#!/usr/bin/env bash
# Fuzzes the mesh loader (test/fuzz/fuzz_load_mesh.cpp) with libFuzzer + ASan for a bounded time.
# Usage: scripts/fuzz.sh [SECONDS]        fuzz for SECONDS (default 60)
#        scripts/fuzz.sh --replay         run every file of test/fuzz/corpus once (regressions)
# Builds with clang++-14 into ./build-fuzz. Seeds: test/fuzz/corpus/ (read only; new coverage
# goes to build-fuzz/corpus). Crash/timeout/OOM reproducers are copied into test/fuzz/corpus/ and
# listed at the end; the first byte of an input selects the extension (.obj .off .ply .stl).
set -euo pipefail
cd "$(dirname "$0")/.."
build=build-fuzz
cxx="${CXX_FUZZ:-clang++-14}"
command -v "$cxx" >/dev/null || { echo "fuzz.sh: $cxx not found (apt-get install clang-14 libclang-rt-14-dev)" >&2; exit 2; }
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER="$cxx" \
      -DCUTFLOW_BUILD_FUZZERS=ON -DCUTFLOW_BUILD_TESTS=OFF -DCUTFLOW_BUILD_CLI=OFF \
      -DCUTFLOW_BUILD_EXAMPLES=OFF -DCUTFLOW_BUILD_BENCHMARKS=OFF
cmake --build "$build" -j"${JOBS:-2}" --target fuzz_load_mesh
fuzzer="$build/fuzz_load_mesh"
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1}"

if [ "${1:-}" = "--replay" ]; then
  # libFuzzer runs the given files once each and exits nonzero on the first failure.
  exec "$fuzzer" -timeout=5 -rss_limit_mb=2048 test/fuzz/corpus/*
fi

seconds="${1:-60}"
mkdir -p "$build/corpus" "$build/artifacts"
# Fork mode with -ignore_*: keep going after a finding so one run collects several reproducers.
set +e
"$fuzzer" "$build/corpus" test/fuzz/corpus -max_len=4096 -timeout=5 -rss_limit_mb=2048 \
  -max_total_time="$seconds" -fork=1 -ignore_crashes=1 -ignore_timeouts=1 -ignore_ooms=1 \
  -artifact_prefix="$build/artifacts/" -print_final_stats=1
rc=$?
set -e
found=0
for a in "$build"/artifacts/crash-* "$build"/artifacts/timeout-* "$build"/artifacts/oom-* \
         "$build"/artifacts/leak-*; do
  [ -e "$a" ] || continue
  found=1
  cp -n "$a" test/fuzz/corpus/
  echo "fuzz.sh: reproducer test/fuzz/corpus/$(basename "$a")"
done
[ "$found" = 0 ] && echo "fuzz.sh: no crash, timeout, leak or OOM found (libFuzzer exit $rc)"
exit $(( found ? 1 : 0 ))
