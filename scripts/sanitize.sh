#!/usr/bin/env bash
# Builds the test suite (library, CLI, tests) with AddressSanitizer + UndefinedBehaviorSanitizer
# into ./build-asan and runs it. Tests marked doctest::skip() (benchmark-length runs) are skipped.
# Usage: scripts/sanitize.sh [extra doctest arguments, e.g. -ts=cli]
# Env: JOBS (default 2), CXX (compiler, default the system c++), BUILD_TYPE (default RelWithDebInfo).
set -euo pipefail
cd "$(dirname "$0")/.."
build=build-asan
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE="${BUILD_TYPE:-RelWithDebInfo}" -DCUTFLOW_SANITIZE=ON \
      -DCUTFLOW_BUILD_EXAMPLES=OFF -DCUTFLOW_BUILD_BENCHMARKS=OFF
cmake --build "$build" -j"${JOBS:-2}" --target cutflow_tests cutflow_cli
# halt_on_error: the first report fails the run; the CLI subprocesses inherit these options.
export ASAN_OPTIONS="${ASAN_OPTIONS:-halt_on_error=1:abort_on_error=0:detect_leaks=1:strict_string_checks=1:check_initialization_order=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
"$build/cutflow_tests" "$@"
