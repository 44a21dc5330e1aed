#!/usr/bin/env bash
# CI's sanitizer stage: builds exshade and its tests with GCC's AddressSanitizer +
# UndefinedBehaviorSanitizer into build-asan/ and runs the whole test suite there; then builds
# the libFuzzer harnesses with clang (build-fuzz/) and runs each one on its seed corpus for a
# short fixed time (scripts/fuzz.sh). Any sanitizer report, test failure or fuzzer finding fails.
# EXSHADE_FUZZ_SECONDS sets the time per harness (default 30). docs/FUZZING.md has the details.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/setup.sh --fuzz
JOBS=${EXSHADE_JOBS:-2}
if [[ ! -f build-asan/build.ninja ]]; then
  cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DEXSHADE_SANITIZE=ON >/dev/null
fi
t=$SECONDS
cmake --build build-asan -j "$JOBS"
echo "sanitize: the ASan build took $((SECONDS - t)) s" >&2
# detect_leaks=0: OpenVDB's and TBB's process-lifetime singletons are not leaks worth failing on
export ASAN_OPTIONS=detect_leaks=0:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=0
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
t=$SECONDS
(cd build-asan && ctest --output-on-failure -j 2 --timeout 1800)
echo "sanitize: the ASan tests took $((SECONDS - t)) s" >&2
t=$SECONDS
bash scripts/fuzz.sh --ci
echo "sanitize: the fuzz stage (its build and runs) took $((SECONDS - t)) s" >&2
